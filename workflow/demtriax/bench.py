"""Benchmarks run as part of the workflow (a config's `benchmark:` section).

The stability sweep (configs/bench-stability.yaml): every run of the study's
run table is sheared with each time-step fraction f of the sweep, from the one
prepared sample.  A run that fix triax or LAMMPS stops (an overlap above 30 %
of the radius, kinetic energy growing without load, a non-finite stress, lost
atoms) is recorded as unstable with its cause: that is the measurement, not a
failure of the workflow.  The report gives the stable range of f per contact
law and G, and the margin of the study's default f below the first
instability.
"""

from __future__ import annotations

import copy
import json
import shutil
import tempfile
from pathlib import Path

from . import netcdf_io, runner
from .study import fmt_value


def stability_cases(cfg: dict, runs: dict) -> dict[str, dict]:
    """case id -> {run, f}: every run of the study with every f of the sweep."""
    fs = cfg["benchmark"]["stability"]["timestep_fractions"]
    return {f"{rid}-f{fmt_value(f)}": {"run": rid, "f": float(f)} for rid in sorted(runs) for f in fs}


def run_stability_case(cfg: dict, run: dict, f: float, dense: Path, info: Path, plugin: Path,
                       out_json: Path, log: Path) -> dict:
    """Shear one run with time-step fraction f; record whether it stayed stable."""
    case_cfg = copy.deepcopy(cfg)
    case_cfg["shear"]["timestep_fraction"] = f
    work = Path(tempfile.mkdtemp(dir=Path(out_json).parent, prefix=f".{Path(out_json).stem}."))
    result = {"run": run["run_id"], "contact": run["contact"], "method": run["method"],
              "shear_modulus": run["shear_modulus"], "f": f}
    try:
        meta = runner.shear(case_cfg, run, dense, info, plugin, work / "run.nc",
                            work / "run.series.txt", log)
        last = netcdf_io.read_series(work / "run.series.txt").iloc[-1]
        result.update(stable=True, cause="", wall_time_s=meta["wall_time_s"],
                      timestep_s=meta["timestep_s"], n_steps=meta["n_steps"],
                      axial_strain_end=float(last["axial_strain"]), p_end=float(last["p_eff"]),
                      q_end=float(last["q"]))
    except runner.RunFailed as exc:
        result.update(stable=False, cause=runner.failure_cause(log), message=str(exc)[:500],
                      wall_time_s=getattr(exc, "wall_time_s", float("nan")))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    runner.write_json(Path(out_json), result)
    return result


def stability_report(case_jsons: list[Path], out_dir: Path, default_f: float) -> list[Path]:
    """stability.csv, stability.png and index.md: the stable f range per contact law and G."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415
    import pandas as pd  # noqa: PLC0415

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = [json.loads(Path(p).read_text()) for p in case_jsons]
    df = pd.DataFrame(rows).sort_values(["contact", "shear_modulus", "f"])
    # accuracy before blow-up: q at the end of the shear against the smallest f's
    q_ref = df.groupby(["contact", "shear_modulus"]).q_end.transform("first")
    df["q_end_rel_dev"] = (df.q_end - q_ref) / q_ref
    summary = []
    for (contact, g), grp in df.groupby(["contact", "shear_modulus"]):
        unstable = grp[~grp.stable]
        first_bad = float(unstable.f.min()) if len(unstable) else float("nan")
        stable_below = grp[grp.f < first_bad] if len(unstable) else grp
        summary.append({"contact": contact, "shear_modulus": g,
                        "largest_stable_f": float(stable_below[stable_below.stable].f.max()),
                        "first_unstable_f": first_bad,
                        "cause": unstable.sort_values("f").cause.iloc[0] if len(unstable) else "",
                        "default_f": default_f,
                        "q_end_dev_at_default": float(grp[grp.f == default_f].q_end_rel_dev.iloc[0])
                        if (grp.f == default_f).any() else float("nan"),
                        "margin": first_bad / default_f if len(unstable) else float("nan")})
    summ = pd.DataFrame(summary)
    written = []

    def atomic(path: Path, write):
        with netcdf_io.atomic_output(path) as tmp:
            write(tmp)
        written.append(path)

    atomic(out_dir / "stability.csv", lambda t: df.to_csv(t, index=False))
    atomic(out_dir / "stability_summary.csv", lambda t: summ.to_csv(t, index=False))

    fig, ax = plt.subplots(figsize=(8.5, 3.2))
    labels = []
    for k, ((contact, g), grp) in enumerate(df.groupby(["contact", "shear_modulus"])):
        labels.append(f"{contact}, G = {g / 1e9:g} GPa")
        ok, bad = grp[grp.stable], grp[~grp.stable]
        ax.scatter(ok.f, [k] * len(ok), marker="o", color="tab:green", label="stable" if k == 0 else None)
        ax.scatter(bad.f, [k] * len(bad), marker="x", color="tab:red", s=60,
                   label="stopped: unstable" if k == 0 else None)
    ax.axvline(default_f, color="k", ls="--", lw=1, label=f"default f = {default_f:g}")
    ax.set_yticks(range(len(labels)), labels)
    ax.set_xscale("log")
    ax.set_xlabel("time-step fraction f of the Rayleigh step")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    atomic(out_dir / "stability.png", lambda t: fig.savefig(t, format="png", dpi=150))
    plt.close(fig)

    lines = ["# Stability of the time step", "",
             f"Every run sheared with each f (dt = f x Rayleigh step of the smallest particle and "
             f"the run's G); the default is f = {default_f:g}. An unstable run is one that fix "
             "triax or LAMMPS stopped, with the cause it named.", "",
             "| contact | G [GPa] | largest stable f | first unstable f | margin of the default | "
             "q at the end, default f vs smallest f | cause |",
             "|---|---|---|---|---|---|---|"]
    for r in summary:
        lines.append(f"| {r['contact']} | {r['shear_modulus'] / 1e9:g} | {r['largest_stable_f']:g} | "
                     f"{r['first_unstable_f']:g} | {r['margin']:.2f}x | "
                     f"{100 * r['q_end_dev_at_default']:+.1f} % | {r['cause']} |")
    lines += ["", "![stability](stability.png)", "", "All cases: `stability.csv`."]
    atomic(out_dir / "index.md", lambda t: Path(t).write_text("\n".join(lines) + "\n"))
    return written
