"""A change to a config field reruns exactly the stages that read it (real `snakemake -n`).

A tiny study with every kind of run (CV and BM, smooth and rough, drained, constant p',
crushing) is run once.  Then every leaf field of the config schema is changed in turn to
another valid value, and the jobs a dry run schedules are compared with the jobs whose
settings (demtriax.plan.stages) the change alters, and everything downstream of them.  The
issue's own cases are also spelled out by hand: bm.S_r reruns the BM runs alone,
crushing.sigma0_Pa the crushing run alone, and the same config with its keys in another
order reruns nothing.
"""
import copy
import re
import subprocess
from concurrent.futures import ThreadPoolExecutor

import pytest
import yaml

from demtriax.plan import config, stages, study
from demtriax.styles import env

import tiny_study as tiny

RUNS = {"undrained": {"methods": ["CV", "BM"], "contacts": ["smooth", "rough"],
                      "shear_moduli": [1.0e8]},
        "drained": {"sigma3": [1.0e5]},
        "constant_p": {"p": [1.2e5]},
        "crushing": {"method": "CV", "contact": "smooth", "shear_modulus": 1.0e8}}
TINY = tiny.config("reruns", 13, RUNS, sample={"n_particles": 200},
                   shear={"final_strain": 0.01, "cs_window": 0.004, "cs_min_strain": 0.005},
                   crushing={"sigma0_Pa": 2.0e6, "d0_m": 5e-4, "psd_strains": [0.0, 0.005],
                             "comminution_radius_m": 1.5e-4})
# fields that are not of a stage's results, or only of another kind of config
SKIP_PREFIXES = ("benchmark.",)


@pytest.fixture(scope="module")
def done_study(tmp_path_factory):
    """The tiny study, done, by a copy of the checkout's workflow (work / "checkout"), which
    the test of the report's code edits."""
    work = tiny.study_dir(tmp_path_factory.mktemp("reruns"), TINY)
    tiny.snakemake(work, "--cores", "2", checkout=tiny.checkout_copy(work))
    return work


def scheduled(work, cfg: dict, name: str) -> set[tuple[str, str]]:
    """(rule, wildcards) of the jobs `snakemake -n` schedules for config `cfg`."""
    path = work / f"{name}.yaml"
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    proc = subprocess.run(tiny.snakemake_cmd(work, "-n", "--cores", "2", config_file=path,
                                             checkout=work / "checkout"),
                          capture_output=True, text=True, env=env.runtime_env())
    assert proc.returncode == 0, (name, (proc.stdout + proc.stderr)[-3000:])
    jobs, rule = set(), None
    for line in proc.stdout.splitlines():
        m = re.match(r"^(?:local)?rule (\w+):", line)
        if m:
            if rule is not None:
                jobs.add((rule, ""))
            rule = m.group(1)
            continue
        m = re.match(r"^\s+wildcards: (.*)$", line)
        if m and rule is not None:
            jobs.add((rule, m.group(1).strip()))
            rule = None
    if rule is not None:
        jobs.add((rule, ""))
    return {j for j in jobs if j[0] != "all"}


def job_settings(cfg: dict) -> dict:
    """Each job of a study (rule, wildcards as a dry run prints them) and the settings its
    rule hands it (canonical text): a sample per replicate, a preparation per replicate
    and (contact law, G), a shear job per run and replicate."""
    jobs = {("build_styles", ""): stages.plugin_settings(cfg),
            ("gather", ""): stages.gather_settings(cfg)}
    for k in study.replicates(cfg):
        jobs[("make_sample", f"replicate={k}")] = stages.sample_settings(cfg, k)
        for prep in study.preparations(cfg):
            jobs[("prepare", f"replicate={k}, prep={prep}")] = stages.prepare_settings(cfg, prep)
        for rid, run in study.run_table(cfg).items():
            jobs[("shear", f"run={rid}, replicate={k}")] = stages.shear_settings(cfg, run, k)
    return {j: config.canonical(v) for j, v in jobs.items()}


def _wildcards(job) -> dict:
    return dict(w.split("=", 1) for w in job[1].split(", ")) if job[1] else {}


def expected_jobs(before: dict, after: dict) -> set[tuple[str, str]]:
    """The jobs whose settings changed or that are new, and everything downstream."""
    a, b = job_settings(before), job_settings(after)
    changed = {j for j in b if a.get(j) != b[j]}
    if before["study"] != after["study"]:
        changed = set(b)                       # another output folder: everything
    plugin = ("build_styles", "") in changed
    samples = {_wildcards(j)["replicate"] for j in changed if j[0] == "make_sample"}
    changed |= {j for j in b if j[0] == "prepare"
                and (plugin or _wildcards(j)["replicate"] in samples)}
    preps = {(w["replicate"], w["prep"]) for w in map(_wildcards, changed)
             if "prep" in w}
    runs = study.run_table(after)
    changed |= {j for j in b if j[0] == "shear"
                and (plugin or (_wildcards(j)["replicate"],
                                runs[_wildcards(j)["run"]]["preparation"]) in preps)}
    if any(j[0] in ("shear", "gather") for j in changed):
        changed |= {("gather", ""), ("report", "")}
    return changed


def other_value(key: str, value, node: dict):
    """Candidate values for a field, different from `value`, of its schema's type."""
    if "enum" in node:
        return [v for v in node["enum"] if v != value]
    if isinstance(value, bool):
        return [not value]
    if isinstance(value, int):
        return [value + 1, value - 1]
    if isinstance(value, float):
        return [value * 1.1, value * 0.9] if value else [0.1]
    if value is None:
        return {"lammps.executable": ["lmp"], "lammps.prefix": ["/opt/lammps"],
                "shear.max_rate": [500.0], "shear.inertial_number": [1e-3],
                "shear.max_strain_rate": [500.0], "preparation.stationary_rate": [10.0],
                "slurm.partition": ["debug"],
                "slurm.account": ["demtriax"],
                "sample.size_range_mm": [[0.45, 0.6]], "sample.cell_size": [],
                "shear.distribution_strains": [[0.01]],
                **{f"runs.{k}.inertial_number": [1e-3]
                   for k in ("undrained", "drained", "constant_p", "crushing")},
                # a rolling sweep: the runs at mu_roll = 0 are the same runs, one more each
                **{f"runs.{k}.rolling_frictions": [[0.0, 0.1]]
                   for k in ("undrained", "drained", "constant_p")}}.get(key, [])
    if isinstance(value, str):
        # a number or the named default (bm.max_dilatancy_rate: paper_scene,
        # preparation.preload_ratio: auto)
        return {"bm.max_dilatancy_rate": [0.1],
                "bm.stored_decay_strain": [1e-3],
                "preparation.preload_ratio": [10.0]}.get(key, [value + "x"])
    if isinstance(value, list):
        if not value:
            return {"shear.dump_strains": [[0.01]]}.get(key, [])
        if value and isinstance(value[0], list):           # psd points
            out = copy.deepcopy(value)
            out[-1][0] *= 0.95
            return [out]
        if value and isinstance(value[0], str):
            return [value[:1]] if len(value) > 1 else []
        return [[v * 1.1 for v in value]] if value else []
    if isinstance(value, dict):
        return []
    raise AssertionError(f"{key}: no other value for {value!r}")


def changed_configs():
    """(field, raw config with that field changed) for every leaf field of the schema."""
    base = study.load_config(TINY)
    out = []
    for key in config.leaf_keys():
        if key.startswith(SKIP_PREFIXES):
            continue
        try:
            value = config.get_dotted(base, key)
        except KeyError:
            continue                   # a field of a section this study leaves out
        node = config.field_schema(key)
        for candidate in other_value(key, value, node):
            raw = copy.deepcopy(base)
            config.set_dotted(raw, key, candidate)
            if key == "sample.cell_size":
                continue
            try:
                study.load_config(raw)
            except config.ConfigError:
                continue
            out.append((key, raw))
            break
        else:
            out.append((key, None))
    return base, out


def test_every_field_reruns_exactly_its_readers(done_study):
    base, cases = changed_configs()
    untested = [k for k, raw in cases if raw is None]
    # fields without another valid value in this study (n_particles <-> cell_size; the
    # user's own files, which tests/unit/test_inputs.py and test_own_inputs.py cover)
    assert set(untested) <= {"sample.cell_size", "sample.n_particles", "runs.crushing.method",
                             "sample.psd_csv", "sample.data_file"}, untested
    cases = [(k, raw) for k, raw in cases if raw is not None]
    assert len(cases) > 60
    with ThreadPoolExecutor(max_workers=2) as pool:
        got = list(pool.map(lambda c: scheduled(done_study, c[1], c[0].replace(".", "_")),
                            cases))
    wrong = []
    for (key, raw), jobs in zip(cases, got):
        want = expected_jobs(base, study.load_config(raw))
        if jobs != want:
            wrong.append(f"{key}: scheduled {sorted(jobs - want)} beyond, missing "
                         f"{sorted(want - jobs)}")
        if not key.startswith("slurm.") and not want:
            wrong.append(f"{key}: no stage reads it")
    assert not wrong, "\n".join(wrong)


def test_the_issues_cases(done_study):
    base = study.load_config(TINY)
    bm_runs = {("shear", f"run={r}, replicate=0") for r, v in study.run_table(base).items()
               if v["method"] == "BM"}
    downstream = {("gather", ""), ("report", "")}
    s_r = copy.deepcopy(base)
    s_r["bm"]["S_r"] = 0.9
    assert scheduled(done_study, s_r, "s_r") == bm_runs | downstream
    sigma0 = copy.deepcopy(base)
    sigma0["crushing"]["sigma0_Pa"] = 3.0e6
    assert scheduled(done_study, sigma0, "sigma0") == \
        {("shear", "run=crush-cv-smooth-G1e8, replicate=0")} | downstream

    def reorder(node):
        if isinstance(node, dict):
            return {k: reorder(node[k]) for k in sorted(node, reverse=True)}
        return node

    assert scheduled(done_study, reorder(copy.deepcopy(TINY)), "reordered") == set()
    # where jobs run is not what they compute
    slurm = copy.deepcopy(TINY)
    slurm["slurm"] = {"partition": "other", "launcher": "mpirun"}
    assert scheduled(done_study, slurm, "slurm") == set()


@pytest.mark.parametrize("code", ["workflow/demtriax/data/stats.py",
                                  "workflow/demtriax/report/templates/report.html.j2"])
def test_a_change_to_the_reports_code_reruns_the_report(done_study, code):
    """The report's inputs are all of its code (what it imports, at any depth, and its
    template): an edit reruns it, and nothing upstream.  The study ran with a copy of the
    checkout's workflow, and the copy is edited (a comment line added: Snakemake compares
    the content of a newer input with what it recorded), then restored for the other tests;
    no tracked file is touched."""
    import os
    import time

    path = done_study / "checkout" / code
    before, stat = path.read_bytes(), path.stat()
    comment = b"\n{# edited by the rerun test #}\n" if code.endswith(".j2") else \
        b"\n# edited by the rerun test\n"
    try:
        path.write_bytes(before + comment)
        later = time.time() + 5
        os.utime(path, (later, later))
        jobs = scheduled(done_study, copy.deepcopy(TINY), "edited")
    finally:
        path.write_bytes(before)
        os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))
    assert ("report", "") in jobs
    assert not {j for j in jobs if j[0] in ("shear", "prepare", "make_sample")}, jobs
