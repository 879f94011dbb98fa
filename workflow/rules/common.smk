# Configuration, the run table and the paths every rule shares.

import os
import sys
import re

import json

from demtriax.plan import config as dtx_config
from demtriax.plan import cost as dtx_cost
from demtriax.styles import env as dtx_env
from demtriax.plan import resources as dtx_resources
from demtriax.plan import stages as dtx_stages
from demtriax.plan import study as dtx_study

# The default study is configs/smoke.yaml.  (Not a `configfile:` directive: that
# would be merged key by key under a --configfile given on the command line.)
if not config:
    config.update(dtx_config.read_yaml(Path(workflow.basedir) / "configs" / "smoke.yaml"))

dtx_env.ensure_runtime_env()
# shell rules run `python -m demtriax...`: make the package importable there too
os.environ["PYTHONPATH"] = os.pathsep.join(
    [str(Path(workflow.basedir) / "workflow")] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])
CFG = dtx_study.load_config(config)      # complete: every default filled; validated
RUNS = dtx_study.run_table(CFG)
PREPS = dtx_study.preparations(CFG)
REPLICATES = dtx_study.replicates(CFG)
STUDY = CFG["study"]
# where jobs run (not what they compute): handed to the runner apart from the settings
SLURM = CFG["slurm"]


def settings_param(settings):
    """A stage's settings (demtriax.plan.stages) as its rule's params: canonical JSON, so a
    change to anything the stage reads reruns it and a reordered config reruns nothing.
    The rule's job reads them back with `settings_of(params)`."""
    return dtx_stages.as_param(settings)


def settings_of(params):
    return json.loads(params.settings)

RES = f"results/{STUDY}"
REPORTS = f"reports/{STUDY}"
# each study's own copy of the plugin (from the cache in build/styles/<key>/: demtriax/styles/build.py),
# so that two studies never share an output
PLUGIN = f"{RES}/plugin/triaxstyles.so"
STUDY_NC = f"{RES}/study.nc"
CS_CSV = f"{RES}/cs_summary.csv"
ENSEMBLE_CSV = f"{RES}/ensemble_summary.csv"
REPORT_INDEX = f"{REPORTS}/index.html"
BENCH_STABILITY = bool((CFG.get("benchmark") or {}).get("stability"))
BENCH_ACCURACY = bool((CFG.get("benchmark") or {}).get("accuracy"))

wildcard_constraints:
    run="|".join(re.escape(r) for r in RUNS) if RUNS else "^$",
    prep="|".join(re.escape(p) for p in PREPS) if PREPS else "^$",
    replicate=r"\d+",


def run_files(ext):
    """Every run file of the study (every run of every replicate) with extension `ext`."""
    return [f"{RES}/runs/{run}/r{k}.{ext}" for run in sorted(RUNS) for k in REPLICATES]

# the study's complete config beside its results, for `demtriax status` (not on a dry run,
# which writes nothing)
if not (workflow.dryrun or {"-n", "--dry-run", "--dryrun"} & set(sys.argv)):
    from demtriax.cli import record_config as _record_config
    _record_config(CFG, RES)

# a dry run shows what the study will cost before any job runs (the executor, which
# knows it is a dry run, is set up only after the Snakefile is read: look at the flags)
if workflow.dryrun or {"-n", "--dry-run", "--dryrun"} & set(sys.argv):
    print(dtx_cost.table(CFG, RUNS), file=sys.stderr)
