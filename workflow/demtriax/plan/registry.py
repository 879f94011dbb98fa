"""The stress paths and contact laws of a study, each declared once.

Everything that depends on which path or law a run uses reads it from here:
the run table (run ids, what a run reads from the config), the LAMMPS
arguments of fix triax and pair triax/contact, gather (the methods and
contacts a study file may hold), the critical-state line (which paths lie on
the reference line), the critical-state test (whether the void ratio moves),
the figures (labels, colours, markers, line styles) and the cost model.  The
config schema's enums list the same names (a unit test checks them).

Adding a stress path: its keywords in fix triax (lammps_styles/fix_triax.cpp),
an entry here, its runs section in the schema if it has one, and a test.
Adding a contact law: the law (lammps_styles/contact_law.h and its C entry
point), its pair_style keyword, an entry here, its config section in the
schema, and a test.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable


def _words(*pairs) -> list[str]:
    """LAMMPS keyword/value words; floats at full precision."""
    out = []
    for key, value in pairs:
        out += [key, repr(float(value)) if isinstance(value, float) else str(value)]
    return out


@dataclass(frozen=True)
class StressPath:
    name: str              # the method's name in configs, run files and study.nc
    prefix: str            # run-id prefix: cv-smooth-G2.9e10, drained-s3_1.5e5
    fix_path: str          # the `path` keyword of fix triax
    runs_section: str      # where a config lists its runs: runs.undrained.methods or runs.<name>
    label: str             # in figures and tables
    colormap: str          # figure colours of the family (darker = larger G)
    marker: str
    volume_changes: bool   # the void ratio moves while shearing (critical state then checks it)
    reference_line: bool   # its critical states lie on the study's reference e-log p' line
    target_key: str | None = None    # runs.<section>.<key>: the list of stress targets [Pa]
    target_tag: str = ""             # run-id tag before the target: drained-s3_1.5e5
    target_label: str = ""           # a run's label is "<target_label>=<its target>"
    reads: tuple = ()                # config sections its runs read besides the common ones
    keywords: Callable[[dict, dict, dict], list] | None = None   # extra fix triax words


def bm_fix_values(cfg: dict, run: dict) -> dict:
    """fix triax's bm keywords of a BM run (demtriax.physics.bm): a monotonic run's to its
    final strain, a cyclic run's with its S_r and dilatancy bound."""
    from demtriax.physics import bm  # noqa: PLC0415

    cyc = run.get("cyclic")
    if cyc is None:
        return bm.fix_values(cfg["bm"], cfg["material"], run["shear_modulus"],
                             cfg["shear"]["final_strain"])
    return bm.cyclic_fix_values(cfg["bm"], cfg["material"], run["shear_modulus"],
                                cyc["saturation"], cyc["dilatancy"])


def _bm_keywords(cfg: dict, run: dict, scene: dict) -> list[str]:
    return _words(*bm_fix_values(cfg, run).items())


def cyclic_words(run: dict) -> list[str]:
    """fix triax's cyclic keywords of a cyclic run (runs.cyclic): its amplitude, waveform
    and liquefaction thresholds; [] for a monotonic run."""
    cyc = run.get("cyclic")
    if cyc is None:
        return []
    wave = ["waveform", "triangle"] if cyc["waveform"] == "triangle" else [
        "waveform", "sine", repr(float(cyc["period"]))]
    return [*_words(("cyclic", float(cyc["q_cyc"]))), *wave, "liquefaction",
            repr(float(cyc["double_amplitude_strain"])), repr(float(cyc["pore_pressure_ratio"]))]


def _target_keywords(cfg: dict, run: dict, scene: dict) -> list[str]:
    return _words(("target", float(run["target"])))


PATHS: dict[str, StressPath] = {p.name: p for p in (
    StressPath("CV", "cv", "cv", "undrained", "CV", "Blues", "o",
               volume_changes=False, reference_line=True),
    StressPath("BM", "bm", "bm", "undrained", "BM", "Oranges", "s",
               volume_changes=True, reference_line=False, reads=("bm",),
               keywords=_bm_keywords),
    StressPath("drained", "drained", "drained", "drained", "drained", "Greens", "^",
               volume_changes=True, reference_line=True, target_key="sigma3", target_tag="s3_",
               target_label="drained σ'3", keywords=_target_keywords),
    StressPath("constant_p", "constp", "constp", "constant_p", "constant p'", "Purples", "D",
               volume_changes=True, reference_line=True, target_key="p", target_tag="p",
               target_label="constant p'", keywords=_target_keywords),
)}


@dataclass(frozen=True)
class ContactLaw:
    name: str               # in configs, run files and study.nc
    label: str
    linestyle: str          # in figures (crushing runs are dash-dotted whatever the law)
    cost_per_particle_step: float   # CPU s per particle-step, one rank (demtriax.plan.cost)
    reads: tuple = ()       # config sections it reads
    pair_words: Callable[[dict], list] | None = None   # pair_style words after "G nu mu"


def _smooth_words(cfg: dict) -> list[str]:
    return ["0.0", "affine", "yes"]


def _rough_words(cfg: dict) -> list[str]:
    return [repr(float(cfg["rough"]["Sq"])), "sigma", cfg["rough"]["sigma"], "affine", "yes"]


# CPU seconds per particle-step, one rank, of a whole workflow run (consolidation, fix
# triax, damping, contact statistics and output at the output interval, the critical-state
# checks) on the 2-core reference machine: 2.53e-7 for pair triax/contact, least squares
# through the origin over the 14 runs of the smoke study on an idle machine (smooth and
# rough, BM, CV, drained, constant p', crushing; model/measured 0.80-1.22 with 2.5e-7),
# checked against the 38 runs of the accuracy benchmark (N 600-2000, 8-100 /s, f 0.1-0.7;
# 35 within 30 %).  The bare force loop costs less (demtriax/bench/contact.py).
CONTACTS: dict[str, ContactLaw] = {c.name: c for c in (
    ContactLaw("smooth", "smooth", "-", 2.5e-7, pair_words=_smooth_words),
    ContactLaw("rough", "rough", "--", 2.5e-7, reads=("rough",), pair_words=_rough_words),
)}


def path(name: str) -> StressPath:
    try:
        return PATHS[name]
    except KeyError:
        raise KeyError(f"unknown stress path {name!r}; known: {', '.join(PATHS)}") from None


def contact(name: str) -> ContactLaw:
    try:
        return CONTACTS[name]
    except KeyError:
        raise KeyError(f"unknown contact law {name!r}; known: {', '.join(CONTACTS)}") from None


def undrained_paths() -> list[str]:
    return [p.name for p in PATHS.values() if p.runs_section == "undrained"]


def targeted_paths() -> list[StressPath]:
    return [p for p in PATHS.values() if p.target_key]


def triax_words(run: dict, cfg: dict, scene: dict) -> list[str]:
    """The arguments of `fix triax` for a run's shear stage (after `fix triax all triax`).

    `scene` holds the stage's strain_rate [1/s], timestep [s] and r_min [m].
    """
    p = path(run["method"])
    sh = cfg["shear"]
    rate = scene["strain_rate"]
    from demtriax.physics.timestep import rate_limits  # noqa: PLC0415

    lo, hi = rate_limits(sh)
    words = ["path", p.fix_path]
    if sh["inertial_number"] is None:
        words += _words(("erate", float(rate)))
    else:
        words += ["inertial", *(repr(float(v)) for v in (
            sh["inertial_number"], scene["d50"], cfg["material"]["density"], lo, hi,
            sh["rate_change"]))]
    words += _words(("alpha", float(sh["gain"])), ("maxrate", float(sh["max_rate"] or 10.0 * hi)),
                    ("overlap_limit", float(sh["overlap_limit"])))
    if sh["timestep"] == "stiffness":
        words += ["dt_stiffness", *(repr(float(v)) for v in (
            sh["timestep_safety"], scene["timestep_max"], sh["timestep_growth"]))]
    words += ["stiffness", repr(float(run["shear_modulus"])),
              repr(float(cfg["material"]["poisson_ratio"]))]
    return words + cyclic_words(run) + (p.keywords(cfg, run, scene) if p.keywords else [])


def pair_words(law: str, cfg: dict) -> list[str]:
    """The words of `pair_style triax/contact G nu mu ...` after mu, for a contact law."""
    return contact(law).pair_words(cfg)


# material.rolling.stiffness_of -> the pair style's rolling_stiffness
ROLLING_STIFFNESS = {"tangential": "kt", "absolute": "absolute"}


def rolling_words(settings: dict) -> list[str]:
    """The pair style's rolling-resistance words of a shear run (its settings: the run's
    rolling_friction and material.rolling are there only when mu_roll > 0, see
    demtriax.plan.stages.shear_settings): `rolling off`, or `rolling_stiffness kt|absolute
    rolling k gamma mu_roll` (lammps_styles/pair_triax_contact.h)."""
    mr = settings["run"].get("rolling_friction", 0.0)
    if not mr > 0:
        return ["rolling", "off"]
    roll = settings["material"]["rolling"]
    return ["rolling_stiffness", ROLLING_STIFFNESS[roll["stiffness_of"]], "rolling",
            repr(float(roll["stiffness"])), repr(float(roll["damping"])), repr(float(mr))]
