"""A benchmark case: dotted-key overrides of what it runs with.

Both benchmarks describe a case the same way, as dotted keys and values
(`{"shear.strain_rate": 8.0}`) set on a deep copy of what they change
(config.apply_overrides, config.set_dotted):

- an accuracy case overrides the study's config (benchmark.accuracy in its YAML), and
  its stages run with the settings of that config (demtriax.plan.stages);
- a stability knob overrides a run's shear settings (stages.shear_settings) directly.

A case's identity is what it runs with: its jobs' params are the settings after the
overrides (their digest names a shared sample), so a new case or sweep value reruns
no other case.
"""

from __future__ import annotations

from demtriax.plan.config import ConfigError, apply_overrides, get_dotted


def apply(base: dict, overrides: dict | None, where: str, fixed: tuple = (),
          known: bool = False) -> dict:
    """A copy of `base` with the dotted-key overrides applied; `base` is left as it was.

    A key whose first part is in `fixed` is an error naming `where`; with `known`,
    so is a key `base` does not have (settings are complete: a field they lack is
    one their stage does not read).
    """
    for key in overrides or {}:
        parts = str(key).split(".")
        if not key or not all(parts):
            raise ConfigError(f"{where}: '{key}' is not a dotted key such as shear.strain_rate")
        if parts[0] in fixed:
            raise ConfigError(f"{where}.{key}: a case cannot change '{parts[0]}' "
                              f"(fixed for the whole benchmark: {', '.join(fixed)})")
        if known:
            try:
                get_dotted(base, key)
            except KeyError:
                raise ConfigError(f"{where}: {key} is not among the settings it overrides "
                                  "(their stage does not read it)") from None
    return apply_overrides(base, overrides, where)
