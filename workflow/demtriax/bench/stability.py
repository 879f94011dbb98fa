"""The stability stress test (configs/bench-stability.yaml).

Runs of the study's run table are sheared, from their preparation of the first
replicate (the run's contact law and G), with one
knob moved away from its default at a time.  A case is (run, knob, value); a knob
is a set of dotted-key overrides of the run's shear settings
(demtriax.plan.stages.shear_settings: the config restricted to what the shear stage
reads, plus `run`), applied by demtriax.bench.cases:

=====================  ===========================  ===================================  =======
knob                   list in benchmark.stability  what it sets (shear settings)        worse
=====================  ===========================  ===================================  =======
timestep_fraction      timestep_fractions           shear.timestep_fraction (f dt_R)     larger
gain                   gains                        shear.gain (alpha of fix triax)      larger
bm_dilatancy           bm_dilatancy_rates           bm.max_dilatancy_rate (BM runs)      larger
strain_rate            strain_rates                 shear.strain_rate (inertial number)  larger
timestep_safety        timestep_safeties            shear.timestep_safety (stiffness     larger
                                                    step, cap 2 dt_R)
timestep_growth        timestep_growths             shear.timestep_growth (stiffness     larger
                                                    step)
timestep_max_fraction  timestep_max_fractions       shear.timestep_max_fraction          larger
                                                    (stiffness step at safety 2)
inertial_number        inertial_numbers             shear.inertial_number (1-1e5 /s)     larger
rate_change            rate_changes                 shear.rate_change (at I = 9e-4)      larger
shear_modulus          shear_moduli                 run.shear_modulus (the particles' G) smaller
confining_stress       confining_stresses           run.consolidation_stress and         larger
                                                    run.confining_stress (and run.target
                                                    where the run has a target)
=====================  ===========================  ===================================  =======

Each list shears every run of the study (every BM run for bm_dilatancy_rates) unless
`benchmark.stability.runs.<list>` names the runs.  A case whose settings are the
run's own is the run's baseline: it is computed once (job `<run>-default`) and
shared by every sweep of that run.  A job's params are its settings, so a new
sweep value reruns no other case.  Each job runs in its own process,
`python -m demtriax.bench.stability case ...` (main), as a Snakemake shell job.

A run that fix triax or LAMMPS stops (an overlap above shear.overlap_limit of the
smaller radius, kinetic energy above p' sum(d^3), a servo that cannot hold its target,
a non-finite stress, lost atoms, an isotropic stage that does not become stationary) is
recorded as unstable with the cause it named: that is the measurement, not a
failure of the workflow.  The report gives, per sweep and run, the largest
stable value, the first unstable value with its cause, and the margin of the
default: first_unstable / default where larger is less stable,
default / first_unstable where smaller is.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import shutil
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from demtriax.bench import cases as case_mod
from demtriax.core.files import atomic_output, write_json
from demtriax.data import series
from demtriax.data.measures import run_measures
from demtriax.physics import bm as bm_mod
from demtriax.physics.timestep import inertial_number
from demtriax.plan import stages
from demtriax.plan.config import ConfigError, fmt_value, get_dotted
from demtriax.run import runner

REQUIRED_MARGIN = 2.0


@dataclass(frozen=True)
class Knob:
    name: str        # the case's `knob`
    key: str         # its list under benchmark.stability
    tag: str         # in case ids: <run>-<tag><value>
    title: str       # section title of the report
    label: str       # axis label
    worse: str       # "larger" or "smaller": the direction towards instability
    keys: tuple[str, ...]   # the dotted keys of the shear settings it sets (the first: its default)
    where_set: tuple[str, ...] = ()   # keys it sets only where the run has a value for them
    reference: str | None = None   # "smallest": the tested value taken as the accurate limit
    bm_only: bool = False
    numerical: bool = True   # a setting of the method (q should not depend on it) or physics
    fixed: tuple = ()        # (dotted key, value) it sets besides: the mode it acts in

    def overrides(self, settings: dict, value: float) -> dict:
        """The dotted-key overrides of a run's shear settings that set this knob to `value`."""
        keys = [*self.keys, *(k for k in self.where_set if get_dotted(settings, k) is not None)]
        return {**dict(self.fixed), **{k: float(value) for k in keys}}

    def default(self, settings: dict) -> float:
        """The knob's value in a run's shear settings (the BM bound as the run applies it,
        where it is given as the paper's scene)."""
        value = get_dotted(settings, self.keys[0])
        if value == bm_mod.PAPER_SCENE:
            m = settings["material"]
            return bm_mod.paper_scene_bounds(settings["bm"], m["density"], m["poisson_ratio"],
                                             settings["run"]["shear_modulus"])[0]
        # a mode the run does not use (a fixed rate: no inertial number)
        return math.nan if value is None else float(value)


# the modes a knob may need that the study does not use: the stiffness step; the rate that
# holds an inertial number, free between 1 and 1e5 /s, at the smoke study's I where the knob
# is not I itself (configs/smoke.yaml)
STIFFNESS_STEP = ("shear.timestep", "stiffness")
RATE_LIMITS = (("shear.strain_rate", 1.0), ("shear.max_strain_rate", 1.0e5))
SMOKE_INERTIAL_NUMBER = 9.0e-4

KNOBS: dict[str, Knob] = {k.name: k for k in [
    Knob("timestep_fraction", "timestep_fractions", "f", "Time-step fraction f",
         "time-step fraction f of the Rayleigh step", "larger", ("shear.timestep_fraction",),
         reference="smallest"),
    Knob("gain", "gains", "gain", "Servo gain alpha",
         "servo gain alpha of fix triax (shear.gain)", "larger", ("shear.gain",)),
    Knob("bm_dilatancy", "bm_dilatancy_rates", "D", "BM bound on the dilatancy rate",
         "bm.max_dilatancy_rate", "larger", ("bm.max_dilatancy_rate",), bm_only=True),
    Knob("strain_rate", "strain_rates", "rate", "Strain rate (inertial number)",
         "axial strain rate [1/s]", "larger", ("shear.strain_rate",), reference="smallest"),
    # the time step from the contact stiffness (step_law.h): its safety factor on sqrt(m/K),
    # with the cap at 2 dt_R (the schema's largest) so that the factor, not the cap, acts
    Knob("timestep_safety", "timestep_safeties", "s", "Stiffness time step: safety factor",
         "safety factor on min sqrt(m/K) (shear.timestep stiffness)", "larger",
         ("shear.timestep_safety",),
         fixed=(STIFFNESS_STEP, ("shear.timestep_max_fraction", 2.0)),
         reference="smallest"),
    # the rate that holds an inertial number, from 1 /s up to 1e5 /s
    Knob("inertial_number", "inertial_numbers", "I", "Inertial number held",
         "inertial number I held by the axial rate (shear.inertial_number)", "larger",
         ("shear.inertial_number",), fixed=RATE_LIMITS, reference="smallest"),
    # the stiffness step's largest rise per update: how fast it may grow from its start
    # (timestep_fraction dt_R) to min sqrt(m/K) and follow a softening packing
    Knob("timestep_growth", "timestep_growths", "grow", "Stiffness time step: growth per update",
         "largest relative rise of the step per update (shear.timestep_growth)", "larger",
         ("shear.timestep_growth",), fixed=(STIFFNESS_STEP,),
         reference="smallest"),
    # the stiffness step's cap, at the largest safety factor the schema accepts (2, one mass
    # on one spring), so that the cap is what acts where the contacts are soft
    Knob("timestep_max_fraction", "timestep_max_fractions", "cap",
         "Stiffness time step: cap on dt / dt_R",
         "cap of the stiffness step over dt_R (shear.timestep_max_fraction, safety 2)",
         "larger", ("shear.timestep_max_fraction",),
         fixed=(STIFFNESS_STEP, ("shear.timestep_safety", 2.0)),
         reference="smallest"),
    # the largest relative change of the rate that holds the inertial number, per update,
    # at the smoke study's I = 9e-4
    Knob("rate_change", "rate_changes", "dr", "Inertial-number rate: change per update",
         "largest relative change of the axial rate per update (shear.rate_change, I = 9e-4)",
         "larger", ("shear.rate_change",),
         fixed=(("shear.inertial_number", SMOKE_INERTIAL_NUMBER), *RATE_LIMITS),
         reference="smallest"),
    Knob("shear_modulus", "shear_moduli", "G", "Particle shear modulus G (default f)",
         "particle shear modulus G [Pa]", "smaller", ("run.shear_modulus",), numerical=False),
    # drained sigma_3, constant p': the target moves with the stress
    Knob("confining_stress", "confining_stresses", "sig", "Confining stress (overlap)",
         "consolidation stress sigma'_0 or target p' [Pa]", "larger",
         ("run.consolidation_stress", "run.confining_stress"), where_set=("run.target",),
         numerical=False),
]}
BY_KEY = {k.key: k for k in KNOBS.values()}


# ------------------------------------------------------------------ the cases
def case_settings(cfg: dict, run: dict, knob: str | None, value: float | None) -> dict:
    """What one case runs with: the run's shear settings with `knob` set to `value`
    (None: the run's own settings, its baseline)."""
    base = stages.shear_settings(cfg, run)
    if knob is None:
        return base
    return case_mod.apply(base, KNOBS[knob].overrides(base, value),
                          f"stability knob {knob} of {run['run_id']}", known=True)


def default_job(run_id: str) -> str:
    return f"{run_id}-default"


def stability_cases(cfg: dict, runs: dict) -> dict[str, dict]:
    """case id -> {run, knob, value, default, job}, for every sweep of benchmark.stability.

    `job` is the computation the case's result comes from: the case itself, or
    `<run>-default` when the case runs with the run's own settings.  Raises
    ConfigError naming the field for a sweep that names an unknown run, a cap
    sweep without a BM run, or values that spell the same case id.
    """
    spec = (cfg.get("benchmark") or {}).get("stability") or {}
    sel = spec.get("runs") or {}
    field = "benchmark.stability"
    unknown = sorted(set(sel) - set(BY_KEY))
    if unknown:
        raise ConfigError(f"{field}.runs: {unknown} are not sweeps (sweeps: {sorted(BY_KEY)})")
    if not any(spec.get(k) for k in BY_KEY):
        raise ConfigError(f"{field}: give at least one sweep ({', '.join(BY_KEY)})")
    cases: dict[str, dict] = {}
    for key, knob in BY_KEY.items():
        values = spec.get(key)
        if not values:
            if sel.get(key):
                raise ConfigError(f"{field}.runs.{key}: names runs for a sweep that is not given "
                                  f"({field}.{key})")
            continue
        if key in sel:
            chosen = list(sel[key])
            missing = [r for r in chosen if r not in runs]
            if missing:
                raise ConfigError(f"{field}.runs.{key}: {missing} not in the study's run table "
                                  f"(runs: {sorted(runs)})")
            if knob.bm_only:
                not_bm = [r for r in chosen if runs[r]["method"] != "BM"]
                if not_bm:
                    raise ConfigError(f"{field}.runs.{key}: {not_bm} are not BM runs; the cap "
                                      "acts on the bulk-modulus method only")
        else:
            chosen = sorted(r for r in runs if not knob.bm_only or runs[r]["method"] == "BM")
            if not chosen:
                raise ConfigError(f"{field}.{key}: the study has no BM run to sweep the cap on; "
                                  "add BM to runs.undrained.methods")
        spelled: dict[str, float] = {}
        for v in values:
            s = fmt_value(float(v))
            if s in spelled:
                raise ConfigError(f"{field}.{key}: {spelled[s]!r} and {v!r} give the same case id "
                                  f"(...-{knob.tag}{s}); make them differ in the first 5 digits")
            spelled[s] = float(v)
        for rid in chosen:
            base = stages.shear_settings(cfg, runs[rid])
            for s, v in spelled.items():
                cid = f"{rid}-{knob.tag}{s}"
                same = case_settings(cfg, runs[rid], knob.name, v) == base
                default = knob.default(base)
                if math.isnan(default):   # a mode the study does not use: the stated default
                    default = float(spec.get("defaults", {}).get(key, math.nan))
                cases[cid] = {"run": rid, "knob": knob.name, "value": v, "default": default,
                              "job": default_job(rid) if same else cid}
    return cases


def stability_jobs(cases: dict[str, dict]) -> dict[str, dict]:
    """job id -> {run, knob, value}: the distinct computations behind the cases.

    The baseline job `<run>-default` has knob and value None.
    """
    jobs: dict[str, dict] = {}
    for cid, c in cases.items():
        if c["job"] == cid:
            jobs[cid] = {"run": c["run"], "knob": c["knob"], "value": c["value"]}
        else:
            jobs[c["job"]] = {"run": c["run"], "knob": None, "value": None}
    return dict(sorted(jobs.items()))


# ----------------------------------------------------------------- one case
_CAUSE_KINDS = [
    ("overlap", re.compile(r"overlap of", re.I)),
    ("kinetic energy", re.compile(r"kinetic energy", re.I)),
    ("servo", re.compile(r"servo cannot hold", re.I)),
    ("not stationary", re.compile(r"did not become stationary", re.I)),
    ("non-finite stress", re.compile(r"not finite", re.I)),
    ("lost atoms", re.compile(r"lost atoms", re.I)),
]
# the record's names of the measures (demtriax.data.measures) of a (possibly partial) series
SERIES_MEASURES = {"overlap_max_series": "overlap_max_peak",
                   "overlap_mean_series": "overlap_mean_max",
                   "servo_error_max_series": "servo_error_max", "p_min_series": "p_min",
                   "inertial_number_max_series": "inertial_number_max"}


def cause_kind(cause: str) -> str:
    """A short name for a failure cause: overlap, kinetic energy, servo, ... or other."""
    if not cause:
        return ""
    for name, pat in _CAUSE_KINDS:
        if pat.search(cause):
            return name
    return "other"


def _failure_place(log: Path) -> tuple[str, int | None]:
    """Where a run stopped: 'consolidation' (before its isotropic stage became stationary) or 'shear',
    and the step number the cause names (shear steps count from the start of shearing)."""
    try:
        text = Path(log).read_text(errors="replace")
    except OSError:
        return "", None
    consolidating = (re.search(r"^fix iso ", text, re.M)
                     and not re.search(r"^CONSOLIDATED", text, re.M))
    stage = "consolidation" if consolidating else "shear"
    m = re.search(r"^ERROR.*?at step (\d+)", text, re.M)
    return stage, int(m.group(1)) if m else None


def run_stability_case(settings: dict, knob: str | None, value: float | None,
                       run_shear_modulus: float, prep_restart: Path, info: Path,
                       plugin: Path, out_json: Path, log: Path) -> dict:
    """Shear one run with the case's settings (case_settings); record whether it held.

    `knob` and `value` name the case (None: the baseline), `run_shear_modulus` is the
    run's own G (before the case's overrides); `prep_restart` and `info` are the
    run's preparation of the first replicate (a case with another G or stress first
    consolidates from it: runner.needs_consolidation).
    """
    s, run = settings, settings["run"]
    sh = s["shear"]
    sample = json.loads(Path(info).read_text())
    rate, g = float(sh["strain_rate"]), float(run["shear_modulus"])
    density = float(s["material"]["density"])
    work = Path(tempfile.mkdtemp(dir=Path(out_json).parent, prefix=f".{Path(out_json).stem}."))
    try:
        # the time step and shear steps the run gets (the runner's own variables)
        lmp_vars = runner.shear_variables(s, sample, prep_restart, plugin, work / "run.work")
        dt = lmp_vars["dt"]
        result = {
            "job": Path(out_json).stem, "run": run["run_id"], "contact": run["contact"],
            "method": run["method"], "run_shear_modulus": float(run_shear_modulus),
            "knob": knob or "default", "value": float(value) if value is not None else math.nan,
            # the case's settings, whatever was swept
            "timestep_fraction": float(sh["timestep_fraction"]),
            "gain": float(sh["gain"]), "strain_rate": rate, "shear_modulus": g,
            "confining_stress": float(run["consolidation_stress"]),
            "timestep_s": dt, "n_steps": None, "overlap_limit": float(sh["overlap_limit"]),
            "d50": float(sample["d50"]), "density": density, "n_particles": int(sample["n"]),
            "inertial_number": inertial_number(rate, sample["d50"], density,
                                               run["consolidation_stress"]),
        }
        if run["method"] == "BM":
            vals = bm_mod.fix_values(s["bm"], s["material"], g, sh["final_strain"])
            result["bm_dilatancy_bound"] = vals["dilatancy"]
            result["bm_cap_per_step"] = vals["dilatancy"] * rate * dt
        try:
            meta = runner.shear(s, prep_restart, info, plugin, work / "run.nc",
                                work / "run.series.txt", log)
            cols = series.read(work / "run.series.txt")
            result.update(stable=True, cause="", cause_kind="", stage="", fail_step=None,
                          wall_time_s=meta["wall_time_s"],
                          cpu_time_s=meta["cpu_time_s"], timestep_s=meta["timestep_s"],
                          n_steps=meta["n_steps"], p_end=float(cols["p_eff"][-1]),
                          q_end=float(cols["q"][-1]))
        except runner.RunFailed as exc:
            cause = runner.failure_cause(log)
            stage, step = _failure_place(log)
            result.update(stable=False, cause=cause, cause_kind=cause_kind(cause), stage=stage,
                          fail_step=step, message=str(exc).split(" | log:")[0][:500],
                          wall_time_s=getattr(exc, "wall_time_s", math.nan),
                          cpu_time_s=getattr(exc, "cpu_time_s", math.nan))
            try:   # the series as far as it got
                cols = series.read(work / "run.work" / "series.txt")
            except (OSError, ValueError):
                cols = None
            if stage == "shear" and step is not None and cols is not None:
                # the last output before the failure
                result["fail_axial_strain"] = float(cols["axial_strain"][-1])
        if cols is not None:
            m = run_measures(cols, sh["cs_window"], sh["cs_rate_tol"], sh["cs_e_tol"], rate,
                             sample["d50"], density)
            result["series_rows"] = int(cols["step"].size)
            result.update({name: m[measure] for name, measure in SERIES_MEASURES.items()})
            if result["stable"]:
                result["axial_strain_end"] = m["strain_end"]
    finally:
        shutil.rmtree(work, ignore_errors=True)
    write_json(Path(out_json), result)
    return result


def main(argv: list[str] | None = None) -> int:
    """python -m demtriax.bench.stability case --settings JSON [--knob K --value V] ...

    One case in its own process (a Snakemake shell job, cheaper than a spawned `run:`
    job): JSON is what the case runs with (case_settings), the rule's params.
    """
    ap = argparse.ArgumentParser(prog="python -m demtriax.bench.stability",
                                 description="Run one case of the stability stress test.")
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("case", help="shear one run with one knob moved")
    c.add_argument("--settings", required=True,
                   help="the case's shear settings as JSON text (case_settings)")
    c.add_argument("--knob", default="default", choices=["default", *KNOBS],
                   help="the knob the case moves (default: none, the run's baseline)")
    c.add_argument("--value", type=float, default=None, help="the knob's value")
    c.add_argument("--run-shear-modulus", required=True, type=float,
                   help="the run's own G, before the case's overrides (for the report)")
    for name in ("restart", "info", "plugin", "out", "log"):
        c.add_argument(f"--{name}", required=True, type=Path)
    a = ap.parse_args(argv)
    from demtriax.styles import env  # noqa: PLC0415

    try:
        settings = json.loads(a.settings)
        get_dotted(settings, "run.run_id")
    except (ValueError, KeyError):
        ap.error("--settings: not the JSON of a run's shear settings (no run.run_id)")
    knob = None if a.knob == "default" else a.knob
    if (knob is None) != (a.value is None):
        ap.error("--knob and --value go together (neither for the baseline)")
    if knob is not None and KNOBS[knob].default(settings) != a.value:
        ap.error(f"--value {a.value:g}: the settings have {KNOBS[knob].keys[0]} = "
                 f"{KNOBS[knob].default(settings):g}")
    env.ensure_runtime_env()
    run_stability_case(settings, knob, a.value, a.run_shear_modulus, a.restart, a.info, a.plugin,
                       a.out, a.log)
    return 0


# ------------------------------------------------------------------ the report
def stability_limits(values, stable, default: float, worse: str) -> dict:
    """The stable window around `default` and the margin of the default.

    Walking from the default towards `worse` ("larger" or "smaller"), the first
    unstable value ends the window: a stable value beyond it does not widen it.
    margin = first_unstable / default (larger is less stable) or
    default / first_unstable (smaller is); NaN if no tested value was unstable
    in that direction, and then margin_at_least = the largest stable ratio
    tested.  The same walk the other way gives the other side's first
    instability, if any (e.g. a servo gain too low to hold its target).
    """
    if worse not in ("larger", "smaller"):
        raise ValueError(f"worse must be 'larger' or 'smaller', got {worse!r}")
    pts = sorted((float(v), bool(s)) for v, s in zip(values, stable))

    def walk(seq):
        ok, bad = math.nan, math.nan
        for v, s in seq:
            if not s:
                bad = v
                break
            ok = v
        return ok, bad

    up = walk([p for p in pts if p[0] >= default])
    down = walk([p for p in reversed(pts) if p[0] <= default])
    (ok, bad), (ok_o, bad_o) = (up, down) if worse == "larger" else (down, up)

    def ratio(x):
        return x / default if worse == "larger" else default / x

    margin = ratio(bad) if not math.isnan(bad) else math.nan
    at_least = ratio(ok) if math.isnan(bad) and not math.isnan(ok) else math.nan
    if not math.isnan(margin):
        meets = "yes" if margin >= REQUIRED_MARGIN else "no"
    elif not math.isnan(at_least) and at_least >= REQUIRED_MARGIN:
        meets = "yes (no instability found)"
    else:
        meets = "not shown (too few values beyond the default)"
    return {"largest_stable": ok, "first_unstable": bad, "margin": margin,
            "margin_at_least": at_least, "meets_2x": meets,
            "other_side_last_stable": ok_o, "other_side_first_unstable": bad_o}


def _g(x, fmt="{:g}") -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return fmt.format(x)


def _ratio_text(x: float) -> str:
    return f"{x:.2f}x" if x < 100 else f"{x:,.0f}x"


def _margin_text(s: dict) -> str:
    if not math.isnan(s["margin"]):
        return _ratio_text(s["margin"])
    if not math.isnan(s["margin_at_least"]):
        return "> " + _ratio_text(s["margin_at_least"])
    return "-"


def stability_report(cases: dict[str, dict], job_jsons: list[Path], out_dir: Path) -> list[Path]:
    """index.md, stability.csv, stability_summary.csv and stability_<knob>.png per sweep.

    `cases` is stability_cases(...); `job_jsons` the results of its jobs
    (run_stability_case), one per job of stability_jobs(cases).
    """
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    df = _case_table(cases, job_jsons)
    order = [k for k in KNOBS if k in set(df.knob)]
    df, summ = _margins(df, order)
    written: list[Path] = []

    def atomic(path: Path, write):
        with atomic_output(path) as tmp:
            write(tmp)
        written.append(path)

    atomic(out_dir / "stability.csv", lambda t: df.to_csv(t, index=False))
    atomic(out_dir / "stability_summary.csv", lambda t: summ.to_csv(t, index=False))
    for knob in order:
        fig = _sweep_figure(knob, df, summ)
        atomic(out_dir / f"stability_{knob}.png", lambda t: fig.savefig(t, format="png", dpi=130))
        plt.close(fig)
    atomic(out_dir / "index.md", lambda t: Path(t).write_text(_index_md(df, summ, order)))
    return written


def _case_table(cases: dict, job_jsons):
    """A row per case: its knob, value and default, and its job's result."""
    import pandas as pd  # noqa: PLC0415

    results = {}
    for p in job_jsons:
        r = json.loads(Path(p).read_text())
        results[r.get("job", Path(p).stem)] = r
    missing = sorted({c["job"] for c in cases.values()} - set(results))
    if missing:
        raise ValueError(f"stability report: no result for jobs {missing}")
    rows = []
    for cid, c in sorted(cases.items()):
        r = {k: v for k, v in results[c["job"]].items() if k not in ("knob", "value", "message")}
        rows.append({"case": cid, "knob": c["knob"], "value": c["value"], "default": c["default"],
                     "worse": KNOBS[c["knob"]].worse, **r})
    df = pd.DataFrame(rows)
    for col in ("n_steps", "p_end", "q_end", "overlap_max_series", "servo_error_max_series",
                "inertial_number", "inertial_number_max_series", "wall_time_s", "cpu_time_s",
                "fail_step"):
        if col not in df:
            df[col] = math.nan
    for col in ("cause", "cause_kind", "stage"):
        df[col] = df[col].fillna("") if col in df else ""
    return df


def _margins(df, order):
    """(the cases sorted, with q at the end relative to the default's; a row per sweep and
    run: the stability limits on each side of the default, the cause, the deviation of the
    default from the sweep's reference)."""
    import pandas as pd  # noqa: PLC0415

    df["knob_order"] = df.knob.map(order.index)
    df = df.sort_values(["knob_order", "run", "value"]).drop(columns="knob_order")
    df["q_end_rel_to_default"] = math.nan
    summary = []
    for knob in order:
        spec = KNOBS[knob]
        for rid, grp in df[df.knob == knob].groupby("run", sort=True):
            d = float(grp.default.iloc[0])
            lim = stability_limits(grp.value, grp.stable, d, spec.worse)
            base = grp[grp.value == d]
            q_def = float(base.q_end.iloc[0]) if len(base) else math.nan
            if q_def == q_def and q_def != 0:
                df.loc[grp.index, "q_end_rel_to_default"] = (grp.q_end - q_def) / q_def
            first = grp[grp.value == lim["first_unstable"]]
            other = grp[grp.value == lim["other_side_first_unstable"]]
            row = {"knob": knob, "run": rid, "contact": grp.contact.iloc[0],
                   "method": grp.method.iloc[0], "run_shear_modulus": grp.run_shear_modulus.iloc[0],
                   "worse": spec.worse, "default": d, "n_values": len(grp),
                   "tested_min": float(grp.value.min()), "tested_max": float(grp.value.max()),
                   **lim,
                   "cause": first.cause.iloc[0] if len(first) else "",
                   "cause_kind": first.cause_kind.iloc[0] if len(first) else "",
                   "stage": first.stage.iloc[0] if len(first) else "",
                   "other_side_cause": other.cause.iloc[0] if len(other) else "",
                   "q_end_dev_default_vs_reference": math.nan, "reference_value": math.nan}
            if spec.reference == "smallest":
                ref = grp[grp.stable].sort_values("value")
                if len(ref) and len(base) and bool(base.stable.iloc[0]):
                    q_ref = float(ref.q_end.iloc[0])
                    row["reference_value"] = float(ref.value.iloc[0])
                    row["q_end_dev_default_vs_reference"] = (q_def - q_ref) / q_ref
            summary.append(row)
    return df, pd.DataFrame(summary)


_MARKERS = {"overlap": "X", "kinetic energy": "s", "servo": "^", "not stationary": "v",
            "non-finite stress": "D", "lost atoms": "P", "other": "*"}


def _sweep_figure(knob: str, df, summ):
    """One sweep's figure: stable and stopped cases per run, with margins (top), and what
    a stable case still shows (bottom)."""
    import matplotlib.pyplot as plt  # noqa: PLC0415

    markers = _MARKERS
    spec = KNOBS[knob]
    sub = df[df.knob == knob]
    groups = list(sub.groupby("run", sort=True))
    fig, (ax, ax2) = plt.subplots(
        2, 1, sharex=True, figsize=(8.5, 3.4 + 0.45 * len(groups)),
        gridspec_kw={"height_ratios": [0.6 + 0.45 * len(groups), 2.2]})
    seen = set()
    for k, (rid, grp) in enumerate(groups):
        ok, bad = grp[grp.stable], grp[~grp.stable]
        ax.scatter(ok.value, [k] * len(ok), marker="o", color="tab:green",
                   label=None if "stable" in seen else "stable")
        seen.add("stable")
        for kind, b in bad.groupby("cause_kind"):
            lab = f"stopped: {kind}"
            ax.scatter(b.value, [k] * len(b), marker=markers.get(kind, "*"), color="tab:red",
                       s=60, label=None if lab in seen else lab)
            seen.add(lab)
        ax.plot([grp.default.iloc[0]] * 2, [k - 0.35, k + 0.35], color="k", lw=1.5,
                label=None if "default" in seen else "default of the run")
        seen.add("default")
        srow = summ[(summ.knob == knob) & (summ.run == rid)].iloc[0]
        at = srow.first_unstable if not math.isnan(srow.first_unstable) else (
            srow.tested_max if spec.worse == "larger" else srow.tested_min)
        edge = "center" if not math.isnan(srow.first_unstable) else (
            "right" if spec.worse == "larger" else "left")
        ax.annotate(f"margin {_margin_text(srow)}", (at, k), xytext=(0, 9),
                    textcoords="offset points", ha=edge, fontsize=7)
        # the lower panel: what a stable case still shows
        if spec.numerical:
            y = 1.0 + ok.q_end_rel_to_default
        else:
            y = ok.overlap_max_series
        ax2.plot(ok.value, y, marker="o", ms=4, lw=1, label=rid)
    ax.set_yticks(range(len(groups)), [rid for rid, _ in groups])
    ax.set_ylim(-0.7, len(groups) - 0.2)
    ax.set_xscale("log")
    ax.set_title(f"{spec.title}: {spec.worse} is less stable", fontsize=10)
    if knob == "strain_rate":
        # I = rate d50 sqrt(density / p'): one factor if every run has the same p', d50
        factor = (sub.inertial_number / sub.value).round(12).unique()
        if len(factor) == 1 and factor[0] > 0:
            top = ax.secondary_xaxis("top", functions=(lambda x, c=factor[0]: x * c,
                                                       lambda x, c=factor[0]: x / c))
            top.set_xlabel("inertial number I (p' = consolidation stress)", fontsize=8)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    if spec.numerical:
        ax2.axhline(1.0, color="0.6", lw=0.8)
        ax2.set_ylabel("q at the end /\nq at the default", fontsize=8)
    else:
        ax2.set_ylabel("largest overlap_max\n/ mean radius", fontsize=8)
    ax2.set_xlabel(spec.label)
    ax2.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, title="stable cases",
               title_fontsize=8)
    fig.tight_layout()
    return fig



def _limit_text(df) -> str:
    """The overlap limit(s) of the cases, in per cent of the smaller radius."""
    values = sorted(set(df.overlap_limit.dropna())) if "overlap_limit" in df else []
    return " / ".join(f"{100 * v:g} %" for v in values) or "the overlap limit"


def _index_md(df, summ, order) -> str:
    jobs = df.drop_duplicates("job")
    wall = float(jobs.wall_time_s.sum())
    cpu = float(jobs.cpu_time_s.sum()) if "cpu_time_s" in jobs else math.nan
    n_part = float(df.n_particles.max()) if "n_particles" in df else math.nan
    lines = [
        "# Stability stress test",
        "",
        f"Each case shears one run of the study's run table ({_g(n_part, '{:.0f}')} particles, "
        f"{_g(float(df.n_steps.max()), '{:.0f}')} shear steps at most) from its preparation "
        "(the first replicate's sample, with the run's contact law and G) with one knob moved from its default, all else at the study's values (the "
        "sweeps: `benchmark.stability` of the study's config). A case is unstable when fix triax or LAMMPS stopped it, "
        f"with the cause it named: an overlap above {_limit_text(df)} of the smaller radius "
        "(`shear.overlap_limit`), kinetic energy "
        "above p' sum(d^3) (both checked every 20 steps), a servo error above 50 % for 5000 "
        "steps in a row, a non-finite stress, lost atoms, or an isotropic stage that did not "
        "become stationary. *Stage* says whether it stopped while consolidating to the run's stress with "
        "the run's G and time step (the start of every run) or while shearing; *step* is the "
        "step the cause names (shear steps count from the start of shearing).",
        "",
        f"{len(df)} cases from {len(jobs)} LAMMPS runs (a case at a run's default value is that "
        f"run's baseline, run once); LAMMPS time {_g(cpu, '{:.0f}')} CPU-s, "
        f"{wall:.0f} s wall, in all.",
        "",
        f"**Margin of the default**: first unstable / default for a knob where larger is less "
        f"stable, default / first unstable where smaller is (G). Required: at least "
        f"{REQUIRED_MARGIN:g}x. \"> x\" means that no tested value was unstable in that "
        "direction and x is the largest stable ratio tested: the margin is larger, by how much "
        "is not measured.",
        "",
        "## Summary",
        "",
        "| sweep | run | default | largest stable | first unstable | margin | >= 2x | stage | cause |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for _, s in summ.iterrows():
        edge = s.tested_max if s.worse == "larger" else s.tested_min
        lines.append(f"| {s.knob} ({s.worse} is worse) | {s.run} | {s.default:g} | "
                     f"{_g(s.largest_stable)} | {_g(s.first_unstable)} | {_margin_text(s)} | "
                     f"{s.meets_2x} | {s.stage or '-'} | "
                     f"{s.cause_kind or 'none up to ' + _g(edge)} |")
    for knob in order:
        lines += _index_md_sweep(knob, df, summ)
    lines += ["", "## What the checks can see", "",
              "- The overlap and kinetic-energy checks run with fix triax's stiffness estimate, "
              "every 20 steps: a run of fewer steps (the fastest strain rates) is checked once "
              "or not at all while shearing.",
              "- The servo check needs 5000 steps in a row with an error above 50 %: it cannot "
              "trip in a run of fewer shear steps (the steps column).",
              "- fix triax accepts a gain alpha in (0, 1] only, and the schema allows the same: "
              "the gain cannot be pushed past 1.",
              "- The checks see instabilities, not inaccuracy: a case that ran to its end can "
              "still be wrong (q against the default above).",
              "", "All cases: `stability.csv`; per sweep and run: `stability_summary.csv`."]
    return "\n".join(lines) + "\n"

def _index_md_sweep(knob: str, df, summ) -> list[str]:
    """index.md: one sweep's section (its table of margins, its cases, its figure)."""
    lines: list[str] = []
    spec = KNOBS[knob]
    sub, ss = df[df.knob == knob], summ[summ.knob == knob]
    how = ("first unstable / default" if spec.worse == "larger"
           else "default / first unstable")
    lines += ["", f"## {spec.title}", "",
              f"Sweep `benchmark.stability.{spec.key}`: {spec.label}. {spec.worse.capitalize()} "
              f"is less stable; margin = {how}.", ""]
    lines += ["| run | default | tested | largest stable | first unstable | margin | stage, step "
              "| cause | other side: first unstable, cause |",
              "|---|---|---|---|---|---|---|---|---|"]
    for _, s in ss.iterrows():
        first = sub[(sub.run == s.run) & (sub.value == s.first_unstable)]
        where = "-"
        if len(first):
            f0 = first.iloc[0]
            step = f0.get("fail_step")
            where = (f"{f0.stage}, {int(step)}" if step is not None and step == step
                     else f0.stage)
        other = "-" if math.isnan(s.other_side_first_unstable) else \
            f"{s.other_side_first_unstable:g}: {s.other_side_cause}"
        lines.append(f"| {s.run} | {s.default:g} | {s.tested_min:g} .. {s.tested_max:g} "
                     f"({s.n_values}) | {_g(s.largest_stable)} | {_g(s.first_unstable)} | "
                     f"{_margin_text(s)} | {where} | {s.cause or '-'} | {other} |")
    quiet = ss[ss.first_unstable.isna()]
    if len(quiet):
        lines += ["", "Without an instability:", ""]
        for _, s in quiet.iterrows():
            g = sub[(sub.run == s.run) & sub.stable]
            lo_n, hi_n = float(g.n_steps.min()), float(g.n_steps.max())
            steps = (_g(lo_n, "{:.0f}") if lo_n == hi_n or math.isnan(lo_n)
                     else f"{lo_n:.0f} to {hi_n:.0f}")
            text = (f"- {s.run}: no check tripped from {s.tested_min:g} to {s.tested_max:g} "
                    f"({len(g)} stable cases, {steps} shear steps)")
            dev = g.q_end_rel_to_default.dropna()
            if spec.numerical and len(dev):
                lo, hi = dev.idxmin(), dev.idxmax()
                text += (f"; q at the end against the default: {100 * dev[lo]:+.1f} % at "
                         f"{g.value[lo]:g} to {100 * dev[hi]:+.1f} % at {g.value[hi]:g}")
            lines.append(text + ".")
    if spec.reference == "smallest":
        lines += ["", f"q at the end of the shear, default against the smallest stable "
                  f"{spec.name} tested (the accurate limit):", ""]
        for _, s in ss.iterrows():
            if not math.isnan(s.q_end_dev_default_vs_reference):
                lines.append(f"- {s.run}: {100 * s.q_end_dev_default_vs_reference:+.1f} % "
                             f"(reference {s.reference_value:g})")
    lines += ["", "Per case: shear steps, the end of the shear, the largest overlap along the "
              f"series (overlap_max, / mean radius; the {_limit_text(df)} check uses the smaller radius of "
              "each contact) and the largest servo error"
              + ("; I = rate d50 sqrt(density / p') with p' the consolidation stress "
                 "(quasi-static below about 1e-3) and the largest I along the series"
                 if knob == "strain_rate" else "") + ":", ""]
    head = ["case", "value", "stable", "steps", "p' end [kPa]", "q end [kPa]"]
    if spec.numerical:
        head.append("q end vs default")
    head += ["overlap_max / mean r", "servo error"]
    if knob == "strain_rate":
        head += ["I", "largest I"]
    head.append("cause")
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for _, r in sub.iterrows():
        cells = [r.case, f"{r.value:g}", "yes" if r.stable else "no",
                 _g(r.get("n_steps", math.nan), "{:.0f}"),
                 _g(r.get("p_end", math.nan) / 1e3, "{:.4g}"),
                 _g(r.get("q_end", math.nan) / 1e3, "{:.4g}")]
        if spec.numerical:
            cells.append(_g(100 * r.q_end_rel_to_default, "{:+.1f} %"))
        cells += [_g(r.get("overlap_max_series", math.nan), "{:.3f}"),
                  _g(r.get("servo_error_max_series", math.nan), "{:.3g}")]
        if knob == "strain_rate":
            cells += [_g(r.inertial_number, "{:.2e}"),
                      _g(r.get("inertial_number_max_series", math.nan), "{:.2e}")]
        cells.append(r.cause_kind if isinstance(r.cause_kind, str) and r.cause_kind else "-")
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", f"![{knob}](stability_{knob}.png)"]
    return lines



if __name__ == "__main__":
    sys.exit(main())
