"""The stages of a study, as plain functions the Snakemake rules call.

make_sample -> prepare (isotropic compression, mu_prep) -> shear (one run).
Each stage gets its settings (demtriax.plan.stages: the config restricted to what the
stage reads, and nothing else from the config) and the paths of its files; each
writes its outputs under a temporary name and renames them at the end, so a
failed stage leaves nothing that looks finished.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from demtriax.core.files import atomic_output, write_json
from demtriax.core.paths import LMPDIR, REPO
from demtriax.core.version import __version__
from demtriax.data import cyclic, gather, runfile, series
from demtriax.physics import crushing, distributions
from demtriax.physics.preparation import preload_ratio
from demtriax.physics.psd import grading_stats
from demtriax.physics.sample import make_loose_sample, write_lammps_data
from demtriax.physics.timestep import shear_rate, steps_for_strain
from demtriax.plan import cost, registry
from demtriax.plan.config import digest
from demtriax.plan.study import r_min, run_timestep, sample_psd
from demtriax.styles import env


class RunFailed(RuntimeError):
    """A LAMMPS stage ended with an error; the message gives the one-line cause."""


# ----------------------------------------------------------------- helpers
def git_commit() -> str:
    """The commit of the project's checkout ('+dirty' if it has local changes), or 'unknown'."""
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=REPO,
                               capture_output=True, text=True, check=True).stdout.strip()
        return head + ("+dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def lammps_version(log: Path) -> str:
    """The version line LAMMPS writes at the top of its log, e.g. '22 Jul 2025 - Update 4'."""
    with open(log, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            m = re.match(r"LAMMPS \((.*)\)", line)
            if m:
                return m.group(1)
    return "unknown"


def failure_cause(log: Path) -> str:
    """The first ERROR line of a LAMMPS log (ours or LAMMPS's own)."""
    if not Path(log).exists():
        return "LAMMPS wrote no log"
    with open(log, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            if line.startswith("ERROR"):
                # without LAMMPS's "(source file:line)" of where the error was raised
                return re.sub(r"\s*\([^()]*\.(?:cpp|h):\d+\)\s*$", "", line.strip())
    return "no ERROR line in the log (crash or signal?)"


def lammps_vars(variables: dict) -> list[str]:
    """-var NAME VALUE arguments (floats at full precision; word lists as one value)."""
    out: list[str] = []
    for k, v in variables.items():
        if isinstance(v, float):
            s = repr(v)
        elif isinstance(v, (list, tuple)):
            s = " ".join(str(w) for w in v)
        else:
            s = str(v)
        out += ["-var", k, s]
    return out


def run_lammps(script: Path, variables: dict, log: Path, lammps: dict,
               ranks: int | None = None, slurm: dict | None = None) -> tuple[float, float]:
    """Run a LAMMPS input script on `ranks` MPI ranks (default: lammps.ranks).

    `lammps` is the stage's `lammps` settings (executable, ranks, threads: each rank runs
    the pair style's force loop on that many OpenMP threads, OMP_NUM_THREADS); `slurm`
    the config's slurm section (how ranks are started inside a job).  Returns (wall
    time, CPU time) [s]: the CPU time is user + system of the LAMMPS processes
    (all ranks, via the launcher), which other work sharing the machine disturbs
    less than the wall time.  Raises RunFailed with the cause.
    """
    lmp = env.lmp_executable(lammps["executable"])
    ranks = int(ranks or lammps["ranks"])
    threads = int(lammps["threads"])
    cmd = [lmp, "-in", str(script), "-log", str(log), "-screen", "none", *lammps_vars(variables)]
    if ranks > 1:
        cmd = [*env.mpi_launcher(ranks, slurm, threads=threads), *cmd]
    environment = env.runtime_env()
    environment["OMP_NUM_THREADS"] = str(threads)     # not the caller's: threads change digits
    Path(log).parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with tempfile.TemporaryFile(mode="w+") as out:
        proc = subprocess.Popen(cmd, env=environment, stdout=out, stderr=subprocess.STDOUT,
                                text=True)
        try:
            _, status, usage = os.wait4(proc.pid, 0)
        except BaseException:
            proc.kill()
            proc.wait()
            raise
        proc.returncode = os.waitstatus_to_exitcode(status)
        wall = time.perf_counter() - t0
        cpu = usage.ru_utime + usage.ru_stime
        out.seek(0)
        output = out.read()
    if proc.returncode != 0:
        cause = failure_cause(log)
        tail = output.strip().splitlines()[-3:]
        exc = RunFailed(f"{script.name} failed (exit {proc.returncode}): {cause}"
                        + (f" | {' '.join(tail)}" if tail else "") + f" | log: {log}")
        exc.wall_time_s = wall
        exc.cpu_time_s = cpu
        raise exc
    return wall, cpu


def multi_collections(d_min: float, d_max: float, n: int = 3) -> dict:
    """Upper bounds of `n` size collections for `neighbor multi`, geometric in diameter."""
    cuts = [d_min * (d_max / d_min) ** (k / n) for k in range(1, n + 1)]
    cuts[-1] = 1.1 * d_max
    return {f"coll{k + 1}": c for k, c in enumerate(cuts)}


def _common_vars(s: dict, data: Path, plugin: Path, sample: dict, shear_modulus: float,
                 contact: str, dt: float) -> dict:
    """The variables of setup.lmp: the packing, styles, contact law, damping, time step."""
    mat = s["material"]
    return {
        "data": str(data),
        "plugin": str(Path(plugin).resolve()),
        "lmpdir": str(LMPDIR),
        "skin": s["lammps"]["skin_fraction"] * sample["d_min"],
        "neigh": s["lammps"]["neighbor"],
        **multi_collections(sample["d_min"], sample["d_max"]),
        "nu": mat["poisson_ratio"],
        "G": shear_modulus,
        "mu_prep": mat["friction_prep"],
        "pair_words": registry.pair_words(contact, s),
        "damping": mat["local_damping"],
        "dt": dt,
    }


# preparation.ke_of: the fewest contacts a particle has for its kinetic energy to count
KE_MIN_CONTACTS = {"network": 2, "all": 0}


def stationary_vars(s: dict, sample: dict, sigma: float) -> dict:
    """The variables of converge.lmp: when an isotropic stage is stationary (the stress on
    target, the kinetic energy and the creep of e small against the shear's scales)."""
    st, sh = s["preparation"], s["shear"]
    mass = s["material"]["density"] * sample["solid_volume"]
    # the shear's rate where it starts, at this stress (or the stated one)
    rate = st["stationary_rate"] or shear_rate(s["shear"], s["material"]["density"],
                                               sample["d50"], sigma)
    return {
        "sigma_iso": sigma,
        "tol": st["tolerance"],
        # the kinetic energy of the shear's affine velocity between neighbours
        "ke_max": st["ke_tolerance"] * 0.5 * mass * (rate * sample["d50"]) ** 2,
        # whose kinetic energy: the force network's (2 contacts or more) or every particle's
        "ke_min_contacts": KE_MIN_CONTACTS[st["ke_of"]],
        "creep_tol": st["creep_tolerance"],
        "shear_time": sh["final_strain"] / rate,
        "creep_window": st["creep_checks"] * st["check_every"],
        "check_every": st["check_every"],
        "max_checks": max(1, st["max_steps"] // st["check_every"]),
        "alpha": st["gain"],
        "maxrate": st["max_rate"],
    }


def _last_line(log: Path, pattern: str, stage: str) -> dict:
    """The named fields of the last line of a log that matches `pattern`."""
    m = None
    for line in Path(log).read_text().splitlines():
        m = re.match(pattern, line) or m
    if m is None:
        raise RunFailed(f"{stage} ended without its {pattern.split()[0]} line | log: {log}")
    return m.groupdict()


# ----------------------------------------------------------------- stages
def make_sample(s: dict, out_data: Path, out_json: Path) -> dict:
    """A replicate's loose packing: draw the PSD and place the spheres (its own seed); write
    the data file and its grading."""
    smp = s["sample"]
    psd = sample_psd(s)
    if smp["data_file"] is not None:        # the user's own sample (demtriax.plan.inputs)
        from demtriax.plan.inputs import read_data_file  # noqa: PLC0415

        loose = read_data_file(smp["data_file"], s["material"]["density"],
                               smp["data_file_max_overlap"])
    else:
        rng = np.random.default_rng(s["seed"])
        loose = make_loose_sample(psd, rng, n_particles=smp["n_particles"],
                                  cell_size=smp["cell_size"],
                                  loose_solid_fraction=smp["loose_solid_fraction"])
    write_lammps_data(out_data, loose, s["material"]["density"])
    stats = asdict(grading_stats(loose.diameters))
    info = {**stats, "n": loose.n, "loose_cell_size": loose.cell_size,
            "solid_volume": loose.solid_volume,
            "loose_void_ratio": loose.cell_size**3 / loose.solid_volume - 1.0,
            "seed": s["seed"], "replicate": s["replicate"], "settings_digest": digest(s),
            "psd_points_m": [list(p) for p in psd.points]}
    write_json(out_json, info)
    return info


def prepare(s: dict, loose_data: Path, sample_json: Path, plugin: Path, out_restart: Path,
            out_data: Path, out_json: Path, log: Path, ranks: int | None = None,
            slurm: dict | None = None) -> dict:
    """A replicate's loose packing compressed to sigma'_0 with one contact law, G and
    mu_prep, to a stationary state; writes it as a restart file, a data file and a record
    (e0, Z0, the steps it took)."""
    sample = json.loads(Path(sample_json).read_text())
    prep = s["preparation_of"]
    g = prep["shear_modulus"]
    dt = run_timestep(s, sample["d_min"], g, fraction=s["preparation"]["timestep_fraction"])
    with atomic_output(out_restart) as tmp_restart, atomic_output(out_data) as tmp_data:
        ratio = preload_ratio(s["preparation"]["preload_ratio"], g,
                              s["material"]["poisson_ratio"], prep["stress"])
        variables = {**_common_vars(s, loose_data, plugin, sample, g, prep["contact"], dt),
                     **stationary_vars(s, sample, prep["stress"]), "preload_ratio": ratio,
                     "out_restart": str(tmp_restart), "out_data": str(tmp_data)}
        if "friction" in prep:      # a set's own preparation friction (runs.cyclic)
            variables["mu_prep"] = prep["friction"]
        wall, cpu = run_lammps(LMPDIR / "prepare.lmp", variables, log, s["lammps"], ranks, slurm)
        done = _last_line(log, r"PREPARED e=(?P<e>\S+) p=(?P<p>\S+) Z=(?P<z>\S+) V=(?P<v>\S+) "
                               r"steps=(?P<steps>\d+)", "prepare.lmp")
        preload = (_last_line(log, r"PRELOADED e=(?P<e>\S+) p=(?P<p>\S+) Z=(?P<z>\S+) "
                                   r"steps=(?P<steps>\d+)", "preload.lmp")
                   if ratio > 1.0 else None)
    info = {**sample, "preparation": prep["id"], "contact": prep["contact"],
            "shear_modulus": g, "stress": prep["stress"],
            "friction_prep": variables["mu_prep"], "e0": float(done["e"]),
            "p_eff": float(done["p"]), "Z0": float(done["z"]), "volume": float(done["v"]),
            "preparation_steps": int(done["steps"]), "timestep_s": dt, "wall_time_s": wall,
            "cpu_time_s": cpu, "preload_ratio": ratio,
            # the preload stage (preload_ratio > 1): its stress, and its state and steps at
            # its end, before the unloading to the preparation's stress
            "preload_stress": ratio * prep["stress"] if preload else None,
            "preload_e": float(preload["e"]) if preload else None,
            "preload_Z": float(preload["z"]) if preload else None,
            "preload_steps": int(preload["steps"]) if preload else 0,
            "lammps_version": lammps_version(log), "settings_digest": digest(s)}
    write_json(out_json, info)
    return info


def sheared_line(log: Path) -> dict:
    """The end of a shear run from its log's SHEARED line: steps, axial strain, stopped at CS."""
    m = None
    for line in Path(log).read_text().splitlines():
        m = re.match(r"SHEARED steps=(\d+) eps_a=(\S+) .*stopped_at_cs=(\d)", line) or m
    if m is None:
        raise RunFailed(f"shear ended without its SHEARED line | log: {log}")
    return {"steps": int(m.group(1)), "eps_a": float(m.group(2)),
            "stopped_at_cs": int(m.group(3))}


def cycled_line(log: Path) -> dict:
    """The end of a cyclic run from its log's CYCLED line: steps, cycles, axial strain."""
    m = None
    for line in Path(log).read_text().splitlines():
        m = re.match(r"CYCLED steps=(\d+) cycles=(\S+) eps_a=(\S+) ", line) or m
    if m is None:
        raise RunFailed(f"cyclic loading ended without its CYCLED line | log: {log}")
    return {"steps": int(m.group(1)), "cycles": float(m.group(2)), "eps_a": float(m.group(3)),
            "stopped_at_cs": 0}


def _latest_checkpoint(workdir: Path) -> tuple[Path, int] | None:
    """The newest complete checkpoint ckpt.<step>.restart of a run's work folder."""
    found = []
    for f in workdir.glob("ckpt.*.restart"):
        m = re.fullmatch(r"ckpt\.(\d+)\.restart", f.name)
        if m:
            found.append((int(m.group(1)), f))
    if not found:
        return None
    step, path = max(found)
    return path, step


def needs_consolidation(run: dict, prep: dict) -> bool:
    """Whether a run must first bring its preparation's state to a stationary state of its
    own: at another stress (a drained or constant-p' run), or with another contact law or
    G than the preparation's (whose overlaps then no longer balance the stress)."""
    return not (math.isclose(run["consolidation_stress"], prep["stress"], rel_tol=1e-12)
                and math.isclose(run["shear_modulus"], prep["shear_modulus"], rel_tol=1e-12)
                and run["contact"] == prep["contact"])


def shear_variables(s: dict, prep: dict, prep_restart: Path, plugin: Path,
                    workdir: Path) -> dict:
    """The LAMMPS variables of one shear run (shear.lmp): everything it reads.

    `s` is the run's settings (demtriax.plan.stages.shear_settings), `prep` the record of its
    preparation (the sample's sizes and the prepared state); the run's series and
    checkpoints go to `workdir`, and the input that writes its series is read from there
    (written by series.write_lammps_snippets: this function writes nothing).
    """
    run, sh = s["run"], s["shear"]
    g = run["shear_modulus"]
    crush = bool(run["crushing"])
    dt = run_timestep(s, prep["d_min"], g, crushing=crush)
    rate = sh["strain_rate"]
    workdir = Path(workdir)
    scene = {"strain_rate": rate, "timestep": dt, "r_min": prep["d_min"] / 2.0,
             "d50": prep["d50"],
             "timestep_max": run_timestep(s, prep["d_min"], g, crushing=crush,
                                          fraction=sh["timestep_max_fraction"])}
    consolidate = needs_consolidation(run, prep)
    variables = {
        **_common_vars(s, prep_restart, plugin, prep, g, run["contact"], dt),
        **stationary_vars(s, prep, run["consolidation_stress"]),
        "restart": str(prep_restart), "fresh": 1, "consolidate": int(consolidate),
        # a consolidation follows the preparation's protocol, its time step included
        "dt_consolidate": run_timestep(s, prep["d_min"], g,
                                       fraction=s["preparation"]["timestep_fraction"]),
        "triax_words": registry.triax_words(run, s, scene),
        "mu_shear": s["material"]["friction_shear"],
        # rolling resistance while shearing (never while consolidating: shear.lmp)
        "roll_shear": registry.rolling_words(s),
        # a consolidation to a run's own stress (tens of MPa at constant p') has its limit
        "overlap_limit": sh["overlap_limit"],
        # strain drives the stage (shear_stage.lmp): outputs every output_strain, the
        # last at final_strain, a checkpoint every checkpoint_strain (a whole number of
        # outputs: a run stops, and resumes, on an output)
        "out_strain": sh["output_strain"],
        "final_strain": sh["final_strain"],
        "ckpt_outputs": max(1, round(sh["checkpoint_strain"] / sh["output_strain"])),
        # log lines: every thermo_strain at the starting rate and time step
        "thermo_every": steps_for_strain(
            sh["thermo_strain"], shear_rate(sh, s["material"]["density"], prep["d50"],
                                            run["consolidation_stress"]),
            dt),
        "series": str(workdir / "series.txt"),
        "workdir": str(workdir),
        # rows at the log-spaced small strains below the first output, 1e300 the end mark
        "early_list": [*series.small_strain_outputs(sh), 1e300],
        # particle and contact dumps at these strains (shear_stage.lmp), 1e300 the end mark
        # (and at the distribution strains, whose dumps are counted and then deleted)
        "dump_list": [*distributions.dump_targets(sh)[0], 1e300],
        "dump_dir": str(workdir / "dumps"),
        # stopping at critical state: the check at each checkpoint (cs_check.lmp), from
        # cs_min_strain on
        "stop_at_cs": int(bool(sh["stop_at_cs"])),
        "cs_min_strain": sh["cs_min_strain"] * (1.0 - 1e-9),
        "cs_window": sh["cs_window"],
        "cs_rate_tol": sh["cs_rate_tol"],
        "cs_e_tol": sh["cs_e_tol"],
        "cs_check_e": int(registry.path(run["method"]).volume_changes),
        "python": sys.executable,
        "crushing": int(crush),
        "cyclic": 0,
    }
    cyc = run.get("cyclic")
    if cyc:     # cyclic_stage.lmp: outputs by cycle fraction, the stop rule, no dumps
        per = int(cyc["outputs_per_cycle"])
        variables.update({
            "cyclic": 1, "per_cycle": per, "n_max": cyc["n_max"],
            "max_strain": cyc["max_strain"], "stop_all": int(cyc["stop_when"] == "all"),
            "ckpt_outputs": per * int(cyc["checkpoint_cycles"]), "stop_at_cs": 0})
    if crush:
        variables.update(crushing.lammps_values(s["crushing"]))
        variables["crush_series"] = str(workdir / "crush.txt")
        variables["crush_events"] = str(workdir / crushing.EVENTS_FILE)
    # the input that writes the series, generated from their contract (demtriax.data.series)
    variables.update(series.snippet_paths(workdir, crush))
    return variables


def shear(s: dict, prep_restart: Path, prep_json: Path, plugin: Path, out_nc: Path,
          out_series: Path, log: Path, ranks: int | None = None,
          slurm: dict | None = None) -> dict:
    """One triaxial run of one replicate, from its preparation's state: a drained or
    constant-p' run first consolidates to its own stress (to a stationary state); then it
    shears along its path.

    `s` is the run's settings (demtriax.plan.stages.shear_settings).  The run works in
    `<run>/r<k>.work/` beside its outputs: the series grows there and a checkpoint is
    written every `shear.checkpoint_strain`.  If a run with the same settings, rank
    count and inputs was killed, it continues from its last checkpoint.  The outputs
    appear (atomically) only when the run has finished.
    """
    prep = json.loads(Path(prep_json).read_text())
    crush = bool(s["run"]["crushing"])
    workdir = Path(out_nc).with_suffix(".work")
    variables = shear_variables(s, prep, prep_restart, plugin, workdir)
    ranks = int(ranks or s["lammps"]["ranks"])
    # the same run (settings, rank count and inputs) may continue from a checkpoint
    fingerprint = {"settings": digest(s), "ranks": ranks,   # (threads are in the settings)
                   "preparation_mtime": Path(prep_restart).stat().st_mtime_ns,
                   "plugin_mtime": Path(plugin).stat().st_mtime_ns}
    previous, checkpoint = _work_folder(workdir, fingerprint)
    # the input that writes the series, from their contract, once, in the folder as it is now
    cyc = bool(s["run"].get("cyclic"))
    series.write_lammps_snippets(workdir, crush, cyclic=cyc)
    wall, cpu = _run_shear_lammps(s, variables, workdir, checkpoint, previous, fingerprint, log,
                                  ranks, slurm)
    consolidated = _consolidated(log, previous)
    series.clean(workdir / "series.txt")
    if crush:
        series.clean(workdir / "crush.txt")
    # the state the run starts shearing from: its preparation's, or its own consolidation's
    start = consolidated or {"e": prep["e0"], "z": prep["Z0"], "steps": 0}
    past = previous or {"wall_time_s": 0.0, "cpu_time_s": 0.0}
    meta = run_metadata(s, prep, variables, cycled_line(log) if cyc else sheared_line(log),
                        start, log, ranks, wall_s=past["wall_time_s"] + wall,
                        cpu_s=past["cpu_time_s"] + cpu, resumed=checkpoint is not None)
    meta_path = Path(out_nc).with_suffix(".json")
    write_json(meta_path, meta)
    if cyc:
        cyclic.write_run(workdir / "series.txt", meta_path, Path(out_nc))
        os.replace(workdir / "series.txt", out_series)
        shutil.rmtree(workdir, ignore_errors=True)
    else:
        _write_run_outputs(s, workdir, meta_path, Path(out_nc), Path(out_series), crush)
    return meta


def _work_folder(workdir: Path, fingerprint: dict):
    """(the record of an earlier attempt, its last checkpoint) of the same run, to continue
    from; or (None, None) with `workdir` emptied for a fresh start.  The folder's stamp
    (run.json) records the fingerprint and the time spent so far."""
    stamp = workdir / "run.json"
    previous = json.loads(stamp.read_text()) if stamp.exists() else None
    checkpoint = (_latest_checkpoint(workdir)
                  if previous and previous["fingerprint"] == fingerprint else None)
    if checkpoint is None or not (workdir / "series.txt").exists():
        shutil.rmtree(workdir, ignore_errors=True)
        workdir.mkdir(parents=True)
        previous, checkpoint = None, None
    write_json(stamp, {"fingerprint": fingerprint,
                       "wall_time_s": previous["wall_time_s"] if previous else 0.0,
                       "cpu_time_s": previous["cpu_time_s"] if previous else 0.0,
                       "consolidated": previous["consolidated"] if previous else None})
    return previous, checkpoint


def _run_shear_lammps(s, variables, workdir, checkpoint, previous, fingerprint, log, ranks,
                      slurm) -> tuple[float, float]:
    """shear.lmp from the start or from `checkpoint` (the series cut back to its step);
    (wall, cpu) seconds.  A failure adds its time to the folder's stamp and is raised."""
    try:
        if checkpoint is None:
            return run_lammps(LMPDIR / "shear.lmp", variables, log, s["lammps"], ranks, slurm)
        ckpt, step = checkpoint
        series.clean(workdir / "series.txt", up_to_step=step)
        if s["run"]["crushing"]:
            series.clean(workdir / "crush.txt", up_to_step=step)
            crushing.clean_events(workdir / crushing.EVENTS_FILE, up_to_step=step)
        return run_lammps(LMPDIR / "shear.lmp", {**variables, "restart": str(ckpt), "fresh": 0},
                          log, s["lammps"], ranks, slurm)
    except RunFailed as exc:
        past = previous or {"wall_time_s": 0.0, "cpu_time_s": 0.0}
        write_json(workdir / "run.json", {
            "fingerprint": fingerprint,
            "wall_time_s": past["wall_time_s"] + getattr(exc, "wall_time_s", 0.0),
            "cpu_time_s": past["cpu_time_s"] + getattr(exc, "cpu_time_s", 0.0),
            "consolidated": _consolidated(log, previous)})
        raise


def run_metadata(s: dict, prep: dict, variables: dict, done: dict, start: dict, log: Path,
                 ranks: int, wall_s: float, cpu_s: float, resumed: bool) -> dict:
    """A finished run's record (its .json and the run file's attributes): what it is, the
    state it started from, what it took, and its provenance."""
    run, sh = s["run"], s["shear"]
    crush = bool(run["crushing"])
    law = registry.contact(run["contact"])
    meta = {
        **{k: run[k] for k in ("run_id", "method", "contact", "shear_modulus",
                               "confining_stress", "crushing", "preparation")},
        "replicate": s["replicate"],
        "fix_triax_path": registry.path(run["method"]).fix_path,
        # the fixed rate, or with inertial_number the lowest rate (the series has the rate)
        "strain_rate": sh["strain_rate"], "inertial_number_target": sh["inertial_number"] or math.nan,
        "timestep_mode": sh["timestep"], "d50": prep["d50"],
        "density": s["material"]["density"], "timestep_s": variables["dt"],
        "n_steps": done["steps"],
        # the cost model's steps for the whole shear stage (docs/performance.md "Cost model")
        "n_steps_planned": cost.stage_steps(
            s, sh, run, run_timestep(s, prep["d_min"], run["shear_modulus"], crush, fraction=1.0),
            prep["d50"])[0],
        "stop_at_cs": int(bool(sh["stop_at_cs"])),
        # stopped: ended at critical state before its final strain
        "stopped_at_cs": int(done["stopped_at_cs"]
                             and done["eps_a"] < sh["final_strain"] * (1.0 - 1e-6)),
        "strain_end": done["eps_a"],
        "e0": float(start["e"]), "Z0": float(start["z"]),
        "consolidation_steps": int(prep["preparation_steps"]) + int(start["steps"]),
        "preparation_e0": prep["e0"],
        # what the preparation this run starts from cost (shared by the runs of its law and G)
        "preparation_steps": int(prep["preparation_steps"]),
        "preparation_cpu_time_s": float(prep["cpu_time_s"]),
        "preload_ratio": float(prep.get("preload_ratio", 1.0)),
        "wall_time_s": wall_s, "cpu_time_s": cpu_s,
        # beside the measured CPU time (docs/performance.md "Cost model")
        # (the consolidation's steps without rolling resistance, the shear's with the run's)
        "predicted_cpu_time_s": cost.run_cpu_seconds(
            prep["n"], done["steps"], law.name, ranks * int(s["lammps"]["threads"]),
            cost.rolls(run)) + cost.run_cpu_seconds(
            prep["n"], int(start["steps"]), law.name, ranks * int(s["lammps"]["threads"])),
        "resumed": int(resumed),
        "seed": s["seed"], "settings_digest": digest(s),
        "lammps_version": lammps_version(log), "package_version": __version__,
        "git_commit": git_commit(), "study": s["study"], "final_strain": sh["final_strain"],
        "n_particles": prep["n"], "d_min": prep["d_min"], "d_max": prep["d_max"],
        "r_min": r_min(s, prep["d_min"], crush),
        "ranks": ranks, "threads": int(s["lammps"]["threads"]), "cpu_model": env.cpu_model(),
        "contact_law": f"pair triax/contact {' '.join(variables['pair_words'])}" + (
            f" {' '.join(variables['roll_shear'])}" if run.get("rolling_friction") else ""),
        "rolling_friction": float(run.get("rolling_friction", 0.0)),
        "affine_contact_loading": "streaming term: box rate times branch vector (pair triax/contact affine yes)",
        "fix_triax_args": " ".join(variables["triax_words"]),
        "cs_window": sh["cs_window"],
        "small_strain_outputs": series.small_strain_outputs(sh),
    }
    if run.get("cyclic"):
        cyc = run["cyclic"]
        meta.update({"cyclic": 1, "csr": cyc["csr"], "q_cyc": cyc["q_cyc"],
                     "saturation": cyc["saturation"], "waveform": cyc["waveform"],
                     "period_s": cyc["period"], "n_max": cyc["n_max"],
                     "double_amplitude_threshold": cyc["double_amplitude_strain"],
                     "pore_pressure_ratio_threshold": cyc["pore_pressure_ratio"],
                     "stop_when": cyc["stop_when"], "max_strain": cyc["max_strain"],
                     "friction_prep": prep.get("friction_prep", s["material"]["friction_prep"]),
                     "cycles_end": done["cycles"]})
    if run["method"] == "BM":
        values = registry.bm_fix_values(s, run)
        meta["bm_constants"] = json.dumps(values, sort_keys=True)
        meta["bm_air_criterion"] = int(values["air"] == "on")
        meta["bm_dilatancy_bound"] = float(values["dilatancy"])     # ("inf": cyclic, none)
    if crush:
        meta["crushing_constants"] = json.dumps(
            {k: variables[k] for k in variables
             if k.startswith("crush_") and k not in ("crush_series", "crush_events")},
            sort_keys=True)
    return meta


def _write_run_outputs(s: dict, workdir: Path, meta_path: Path, out_nc: Path,
                       out_series: Path, crush: bool) -> None:
    """The run file from the work folder's series, record and dumps (the contact
    histograms of the distribution strains, whose dumps are then deleted unless kept); the
    kept dumps and the series beside it; the work folder removed."""
    sh = s["shear"]
    series_path = workdir / "series.txt"
    dumps = workdir / "dumps"
    targets, dist = distributions.dump_targets(sh)
    snaps = distributions.snapshots(dumps, targets)
    dist_vars = None
    if dist:                    # the step of each snapshot -> its axial strain, from the series
        rows = series.read(series_path, required=("step", "axial_strain"))
        dist_vars = distributions.run_variables(
            snaps, dist, dict(zip(rows["step"].astype(int).tolist(),
                                  rows["axial_strain"].tolist())))
    runfile.write_run(series_path, meta_path, out_nc, window=sh["cs_window"],
                      rate_tol=sh["cs_rate_tol"], e_tol=sh["cs_e_tol"],
                      crushing={"workdir": workdir, "series": workdir / "crush.txt",
                                "psd_strains": s["crushing"]["psd_strains"],
                                "rlim": s["crushing"]["comminution_radius_m"]}
                      if crush else None,
                      distributions=dist_vars)
    kept = {float(e) for e in sh["dump_strains"]}
    for target, (_, particles, contacts) in snaps.items():
        if target not in kept:          # a distribution strain's dumps, counted
            particles.unlink()
            contacts.unlink()
    if sh["dump_strains"]:
        final_dumps = out_nc.with_suffix(".dumps")
        shutil.rmtree(final_dumps, ignore_errors=True)
        if dumps.is_dir():
            os.replace(dumps, final_dumps)
    os.replace(series_path, out_series)
    shutil.rmtree(workdir, ignore_errors=True)


def _consolidated(log: Path, previous: dict | None) -> dict | None:
    """e, Z and steps of a run's own consolidation (its log's CONSOLIDATED line; a resumed
    run's log has none: its first log's, kept in its work folder's record)."""
    m = None
    if Path(log).exists():
        for line in Path(log).read_text().splitlines():
            m = re.match(r"CONSOLIDATED e=(\S+) Z=(\S+) steps=(\d+)", line) or m
    if m is not None:
        return {"e": float(m.group(1)), "z": float(m.group(2)), "steps": int(m.group(3))}
    return previous.get("consolidated") if previous else None


def gather_available(runs: list[str], replicates: list[int], res_dir: Path,
                     study_attrs: dict) -> Path | None:
    """After a failed study: gather the runs that finished into study.partial.nc (and
    cs_summary.partial.csv, ensemble_summary.partial.csv): not study.nc, which would look
    finished, to Snakemake too, and stop the next invocation from running what is missing.

    The failed or unfinished (run, replicate) files are listed as missing, each with the
    cause from its log.  Returns the file's path, or None if no run finished.
    """
    res_dir = Path(res_dir)
    expected = [(r, k) for r in runs for k in replicates]
    done = [res_dir / "runs" / r / f"r{k}.nc" for r, k in expected
            if (res_dir / "runs" / r / f"r{k}.nc").exists()]
    if not done:
        return None
    causes = {}
    for r, k in expected:
        if not (res_dir / "runs" / r / f"r{k}.nc").exists():
            log = res_dir / "logs" / f"r{k}" / f"{r}.log"
            causes[f"{r}/r{k}"] = failure_cause(log) if log.exists() else "not run"
    attrs = {**study_attrs, "missing_run_causes": json.dumps(causes, sort_keys=True)}
    out = res_dir / "study.partial.nc"
    gather.gather(done, out, res_dir / "cs_summary.partial.csv",
                  res_dir / "ensemble_summary.partial.csv", expected_runs=list(runs),
                  replicates=list(replicates), study_attrs=attrs)
    return out
