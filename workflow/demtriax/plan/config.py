"""A study's configuration file: reading, defaults, validation, and its canonical form.

The schema (workflow/schemas/config.schema.yaml) is the one place defaults live:
`complete(raw)` fills every default the schema gives, then validates the result.
`demtriax.plan.study.load_config` adds the checks a schema cannot express.

`canonical(values)` and `digest(values)` turn any JSON-like value into a text
and a hash that do not depend on the order of dictionary keys: a config with its
keys reordered is the same config.  Dotted keys (`shear.strain_rate`) name a
field for overrides (benchmarks) and for messages.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import json
import re
from pathlib import Path

import yaml

from demtriax.core.paths import SCHEMA


class ConfigError(ValueError):
    """A configuration value is missing or not valid; the message names the field."""


_SCI = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+$")


def coerce_numbers(obj):
    """Numbers in scientific notation as floats.

    YAML 1.1 (PyYAML, and so Snakemake's config loader) reads `1.5e5` as a string;
    every user means a number by it.
    """
    if isinstance(obj, dict):
        return {k: coerce_numbers(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [coerce_numbers(v) for v in obj]
    if isinstance(obj, str) and _SCI.match(obj.strip()):
        return float(obj)
    return obj


def read_yaml(path: str | Path) -> dict:
    """A YAML file as a dict; a clear error if it is missing or not YAML."""
    path = Path(path)
    try:
        return yaml.safe_load(path.read_text())
    except FileNotFoundError as exc:
        raise ConfigError(f"config file {path} does not exist") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"config file {path} is not valid YAML: {exc}") from exc


@functools.lru_cache(maxsize=1)
def _schema_cached() -> str:
    return json.dumps(coerce_numbers(yaml.safe_load(SCHEMA.read_text())))


def schema() -> dict:
    """The config schema (a fresh copy; read from disk once per process)."""
    return json.loads(_schema_cached())


def _object_form(node: dict, root: dict) -> dict:
    """A field's schema as an object with properties where it has one: a field that is one
    object or a list of them (a oneOf of `$ref`s to $defs) is read as the object, so that
    its fields have dotted names (runs.undrained.methods)."""
    for alt in node.get("oneOf", ()):
        ref = alt.get("$ref") or (alt.get("items") or {}).get("$ref")
        if ref and ref.startswith("#/$defs/"):
            target = root["$defs"][ref.split("/")[-1]]
            if target.get("properties"):
                return target
    return node


def field_schema(dotted: str) -> dict:
    """The schema of a field by its dotted name; KeyError if the schema has none."""
    root = node = schema()
    for part in dotted.split("."):
        props = _object_form(node, root).get("properties", {})
        if part not in props:
            raise KeyError(f"the config schema has no field {dotted!r}")
        node = props[part]
    return node


def schema_default(dotted: str):
    """The schema's default of a field, e.g. schema_default("bm.S_r") -> 0.95."""
    node = field_schema(dotted)
    if "default" not in node:
        raise KeyError(f"the config schema gives no default for {dotted!r}")
    return copy.deepcopy(node["default"])


def fill_defaults(instance, node: dict):
    """Fill the schema's defaults into `instance` (in place) where fields are missing.

    An absent object field with a default (often `{}`) is created and then filled
    itself.  Parts of the instance that are not of the schema's shape are left
    alone: validation reports them.
    """
    if not isinstance(instance, dict):
        return instance
    for key, sub in node.get("properties", {}).items():
        if key not in instance and "default" in sub:
            instance[key] = copy.deepcopy(sub["default"])
        if key in instance and isinstance(instance[key], dict):
            fill_defaults(instance[key], sub)
    return instance


# The schema's own keyword `quantity` (stress, modulus or strain) marks a number given in
# SI units that a unit slip would put far off: a stress in kPa or MPa, a modulus in GPa, a
# strain in per cent.  Such a value is refused with the unit it was probably meant in.
PLAUSIBLE = {
    "stress": (1.0e3, None, "Pa"),
    "modulus": (1.0e6, 1.0e12, "Pa"),
    "strain": (None, 1.0, "a fraction (1 = 100 %)"),
}


def plausibility_error(quantity: str, value) -> str | None:
    """Why `value` is no plausible `quantity` (stress, modulus, strain) in SI units, with
    the unit it was probably meant in; None when it is plausible (or not a number)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value <= 0:
        return None
    low, high, unit = PLAUSIBLE[quantity]
    if quantity == "stress" and value < low:
        return (f"{value:g} Pa is below 1 kPa: stresses are in Pa here "
                f"(did you mean {value:g} kPa = {value * 1e3:.4g}?)")
    if quantity == "modulus" and value < low:
        return (f"{value:g} Pa is outside 1 MPa to 1 TPa: moduli are in Pa here "
                f"(did you mean {value:g} GPa = {value * 1e9:.4g}?)")
    if quantity == "modulus" and value > high:
        return f"{value:g} Pa is outside 1 MPa to 1 TPa: moduli are in Pa here"
    if quantity == "strain" and value > high:
        return (f"{value:g} is above 1: strains are {unit} here "
                f"(did you mean {value:g} % = {value / 100:g}?)")
    return None


def _quantity(validator, quantity, instance, schema):
    """jsonschema keyword `quantity`: the value, or each number of an array, plausible."""
    import jsonschema  # noqa: PLC0415

    values = instance if isinstance(instance, list) else [instance]
    for v in values:
        why = plausibility_error(quantity, v)
        if why:
            yield jsonschema.ValidationError(why)


def _unexpected(error) -> str:
    """'Additional properties are not allowed', with the field each unknown key was
    probably meant to be, or the fields there are."""
    import difflib  # noqa: PLC0415

    known = list(error.schema.get("properties", {}))
    hints, lost = [], False
    for key in (k for k in error.instance if k not in known):
        close = difflib.get_close_matches(str(key), known, n=1, cutoff=0.6)
        if close:
            hints.append(f"did you mean {close[0]!r} for {key!r}?")
        lost = lost or not close
    if lost:
        hints.append(f"the fields here are {', '.join(known)}")
    return f"{error.message}: {'; '.join(hints)}"


def _message(error) -> str:
    """The validator's message; for a value that fits none of a field's alternatives
    (oneOf), what the field accepts, from its description; for an unknown key, the field
    it was probably meant to be."""
    if error.validator == "oneOf" and error.schema.get("description"):
        return f"{error.message}: it must be {' '.join(error.schema['description'].split())}"
    if error.validator == "additionalProperties" and isinstance(error.instance, dict):
        return _unexpected(error)
    return error.message


def _meant(error) -> list:
    """The errors to report for one validation error.  A value that fits none of a
    field's alternatives (oneOf) but has the type of exactly one of them was meant as
    that one: its own errors name the field at fault (runs.undrained.methods.0, not
    runs.undrained)."""
    if error.validator != "oneOf" or not error.context:
        return [error]
    branches: dict = {}
    for sub in error.context:
        branches.setdefault(sub.relative_schema_path[0], []).append(sub)
    meant = [subs for subs in branches.values()
             if not any(s.validator == "type" and not s.relative_path for s in subs)]
    if len(meant) != 1:
        return [error]
    return [f for sub in meant[0] for f in _meant(sub)]


def _path_of(error) -> str:
    return ".".join(str(p) for p in error.absolute_path) or "(top level)"


def validate(cfg: dict) -> None:
    """Check cfg against the schema; raise ConfigError naming every field at fault."""
    import jsonschema  # noqa: PLC0415  (its import costs 0.1 s: only when validating)

    checker = jsonschema.validators.extend(jsonschema.Draft202012Validator,
                                           {"quantity": _quantity})
    validator = checker(schema())
    errors = sorted((f for e in validator.iter_errors(cfg) for f in _meant(e)),
                    key=lambda e: list(e.absolute_path))
    if errors:
        lines = [f"{_path_of(e)}: {_message(e)}" for e in errors]
        raise ConfigError("config is not valid:\n  " + "\n  ".join(lines))


def complete(raw) -> dict:
    """The raw config with every schema default filled in, validated."""
    if not isinstance(raw, dict):
        raise ConfigError("config: the top level must be a mapping of fields")
    cfg = fill_defaults(copy.deepcopy(coerce_numbers(raw)), schema())
    validate(cfg)
    return cfg


# ----------------------------------------------------------------- dotted keys
def get_dotted(cfg: dict, key: str):
    """The value at a dotted key; KeyError if any part is absent."""
    node = cfg
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            raise KeyError(key)
        node = node[part]
    return node


def set_dotted(cfg: dict, key: str, value, where: str = "override") -> None:
    """Set a dotted key of a (raw) config in place; sections on the way are created.

    A part of the path that exists but is not a section is an error naming `where`.
    """
    parts = key.split(".")
    node = cfg
    for i, part in enumerate(parts[:-1]):
        nxt = node.setdefault(part, {})
        if nxt is None:
            nxt = node[part] = {}
        if not isinstance(nxt, dict):
            raise ConfigError(f"{where}: {'.'.join(parts[:i + 1])} is not a section of the "
                              f"config, so {key} cannot be set")
        node = nxt
    node[parts[-1]] = copy.deepcopy(value)


def apply_overrides(raw: dict, overrides: dict | None, where: str) -> dict:
    """A copy of `raw` with the dotted-key overrides applied (benchmark cases)."""
    out = copy.deepcopy(raw)
    for key, value in (overrides or {}).items():
        set_dotted(out, key, coerce_numbers(value), where)
    return out


def leaf_keys(node: dict | None = None, prefix: str = "") -> list[str]:
    """The dotted names of every leaf field of the schema (objects with properties recurse;
    an object that may be null is a field itself as well)."""
    root = schema()
    node = root if node is None else node
    out = []
    for key, sub in node.get("properties", {}).items():
        name = f"{prefix}{key}"
        sub = _object_form(sub, root)
        if sub.get("properties"):
            if "null" in (sub.get("type") or []):
                out.append(name)
            out += leaf_keys(sub, name + ".")
        else:
            out.append(name)
    return out


# ----------------------------------------------------------------- canonical form
def canonical(values) -> str:
    """A text for JSON-like values that is the same whatever the order of dict keys."""
    return json.dumps(values, sort_keys=True, separators=(",", ":"), default=_plain)


def _plain(x):
    if hasattr(x, "item"):            # numpy scalars
        return x.item()
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"not a JSON value: {x!r}")


def digest(values, length: int = 16) -> str:
    """A short sha256 of `canonical(values)`."""
    return hashlib.sha256(canonical(values).encode()).hexdigest()[:length]


def fmt_value(x: float) -> str:
    """A compact, deterministic spelling of a number for run ids: 2.9e10, 1.5e5, 4.7e7."""
    if x == 0:
        return "0"
    mant, exp = f"{x:.4e}".split("e")
    mant = mant.rstrip("0").rstrip(".")
    return f"{mant}e{int(exp)}"
