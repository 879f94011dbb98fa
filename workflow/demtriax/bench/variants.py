"""Benchmarks on replicate ensembles: a study run again under its own name with one set
of overrides per variant (demtriax/bench/bm.py, demtriax/bench/pace.py).

A variant reruns only what its overrides touch (the workflow's stages), and its study.nc
is kept as results/<study>/variants/<variant>.nc beside a record of its config and of the
code that ran it: a kept variant with the same config and code is not run again, so an
interrupted benchmark goes on from the next variant.
"""

from __future__ import annotations

import copy
import csv
import hashlib
import json
import shutil
import subprocess
import sys
from pathlib import Path

from demtriax.core.paths import REPO
from demtriax.plan import config, study
from demtriax.styles import env


def variant_config(raw: dict, overrides: dict, where: str) -> dict:
    """The study config `raw` without its benchmark section, with the overrides; a bad
    override stops here, naming `where` and the field."""
    out = copy.deepcopy(raw)
    out.pop("benchmark", None)
    for key, value in overrides.items():
        config.set_dotted(out, key, value, where=where)
    study.load_config(out)
    return out


def code_digest() -> str:
    """A digest of the code the runs read (the plugin's sources, the LAMMPS scripts, the
    package, the config schema with its defaults): a kept variant is reused only if it was
    run by the same code."""
    h = hashlib.sha256()
    for folder, pattern in (("lammps_styles", "*"), ("workflow/lammps", "*"),
                            ("workflow/demtriax", "*.py"), ("workflow/schemas", "*")):
        for f in sorted((REPO / folder).rglob(pattern)):
            if f.is_file():
                h.update(str(f.relative_to(REPO)).encode())
                h.update(f.read_bytes())
    return h.hexdigest()[:16]


def run_variant(raw: dict, name: str, overrides: dict, cores: int, work: Path,
                where: str, reuse: bool = False) -> Path | None:
    """The variant's study.nc (kept under results/<study>/variants/), or None if it failed.
    With `reuse`, a kept one with the same config is taken even if the code has changed
    since it ran (`kept_code` tells which code that was)."""
    res = REPO / "results" / raw["study"]
    kept = res / "variants" / f"{name}.nc"
    record = kept.with_suffix(".json")
    text = config.canonical(variant_config(raw, overrides, where))
    # the whole variant's config (the study's settings, its replicates included), not its
    # overrides alone, and the code
    what = {"overrides": overrides, "config": hashlib.sha256(text.encode()).hexdigest()[:16],
            "code": code_digest()}
    if kept.exists() and record.exists():
        was = json.loads(record.read_text())
        if was == what or (reuse and {k: was.get(k) for k in ("overrides", "config")}
                           == {k: what[k] for k in ("overrides", "config")}):
            print(f"[{name}] up to date: {kept.relative_to(REPO)}"
                  + ("" if was == what else f" (reused: run by code {was.get('code')})"))
            return kept
    work.mkdir(parents=True, exist_ok=True)
    cfg_path = work / f"{name}.yaml"
    cfg_path.write_text(text)
    snakemake = str(Path(sys.executable).parent / "snakemake")
    print(f"[{name}] {overrides or 'the study as configured'}", flush=True)
    # the study.nc alone: no report per variant
    done = subprocess.run([snakemake, f"results/{raw['study']}/study.nc", "--cores",
                           str(cores), "--keep-going", "--configfile", str(cfg_path),
                           "--directory", str(REPO), "--snakefile", str(REPO / "Snakefile"),
                           "--quiet", "rules"], env=env.runtime_env(), cwd=REPO)
    if done.returncode != 0:
        print(f"[{name}] failed (exit {done.returncode}): left out of the report")
        return None
    kept.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(res / "study.nc", kept)
    record.write_text(json.dumps(what, sort_keys=True))
    return kept


def kept_code(raw: dict, names) -> str:
    """The code digests that ran the kept variants `names` of a study, and whether that is
    the code of this checkout."""
    res = REPO / "results" / raw["study"] / "variants"
    now = code_digest()
    ran = {}
    for name in names:
        record = res / f"{name}.json"
        if record.exists():
            ran[name] = json.loads(record.read_text()).get("code")
    digests = sorted(set(ran.values()))
    if digests == [now]:
        return f"every variant ran with this checkout's code ({now})"
    return ("kept variants ran with code " + ", ".join(
        f"{d} ({', '.join(n for n in ran if ran[n] == d)})" for d in digests)
        + f"; this checkout's code is {now}")


def write_rows(path: Path, rows: list[dict]) -> None:
    """A benchmark's flat table (one dict a row, the first row's keys as columns) as CSV;
    nothing is written for no rows."""
    if rows:
        with open(path, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)


def command_line(doc: str, section: str, argv=None):
    """The arguments of a variant benchmark (--config, --cores, --out, --reuse) and its raw
    config,
    which must have a benchmark.<section> (stops naming the file if not)."""
    import argparse  # noqa: PLC0415

    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--config", type=Path, default=REPO / "configs" / f"bench-{section}.yaml")
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--out", type=Path, default=REPO / "reports" / f"bench-{section}")
    ap.add_argument("--reuse", action="store_true",
                    help="report a kept variant whose config is unchanged even if the code "
                         "has changed since it ran (the report names the code that ran it)")
    a = ap.parse_args(argv)
    raw = config.read_yaml(a.config)
    if not (raw.get("benchmark") or {}).get(section):
        raise SystemExit(f"{a.config}: no benchmark.{section} section (variant name -> overrides)")
    return a, raw
