"""The installed package and its command: `demtriax status` (demtriax.cli)."""
import json
import os
import subprocess
import sys

import pytest

from demtriax import cli
from demtriax.core.paths import REPO
from demtriax.plan import cost, study


def test_the_package_imports_outside_the_checkout_without_pythonpath(tmp_path):
    """`make install` installs the package (editable) into the venv: no PYTHONPATH."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([sys.executable, "-c", "import demtriax; from demtriax import "
                          "open_study; print(demtriax.__file__)"],
                         cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == str(REPO / "workflow" / "demtriax" / "__init__.py")


def test_status_counts_what_is_done_started_and_pending(tmp_path):
    cfg = study.load_config(REPO / "configs" / "smoke.yaml")
    res = tmp_path / "results" / cfg["study"]
    prep = sorted(study.preparations(cfg))[0]
    run = sorted(study.run_table(cfg))[0]
    (res / "samples" / "r1").mkdir(parents=True)
    (res / "samples" / "r1" / f"{prep}.restart").write_text("x")
    (res / "runs" / run).mkdir(parents=True)
    (res / "runs" / run / "r1.nc").write_text("x")
    (res / "logs" / "r2").mkdir(parents=True)
    (res / "logs" / "r2" / f"{run}.log").write_text("step 100\nERROR: it broke\n")
    cli.record_config(cfg, res)

    st = cli.study_status(json.loads((res / "config.json").read_text()), res)
    by = {(i["kind"], i["name"], i["replicate"]): i for i in st["items"]}
    assert by[("preparation", prep, 1)]["state"] == "done"
    assert by[("run", run, 1)]["state"] == "done"
    assert by[("run", run, 2)]["state"] == "started"
    assert by[("run", run, 2)]["last_line"] == "ERROR: it broke"
    states = [i["state"] for i in st["items"]]
    assert states.count("done") == 2 and states.count("started") == 1
    n_items = len(study.replicates(cfg)) * (len(study.preparations(cfg)) + len(study.run_table(cfg)))
    assert len(states) == n_items
    done_hours = (cost.predict_preparation(cfg, prep)["core_hours"]
                  + cost.predict_run(cfg, study.run_table(cfg)[run])["core_hours"])
    assert st["core_hours_left"] == pytest.approx(st["core_hours_total"] - done_hours)
    text = cli.format_status(st)
    assert "runs: 1 done, 1 started" in text and f"started: run {run} r2" in text


def test_status_command_without_a_recorded_config_says_what_to_give(tmp_path):
    exe = REPO / ".venv" / "bin" / "demtriax"
    assert exe.is_file(), "make install installs the demtriax command into the venv"
    out = subprocess.run([str(exe), "status", str(tmp_path)], capture_output=True, text=True)
    assert out.returncode != 0 and "give the study's config with --config" in out.stderr
    out = subprocess.run([str(exe), "status", str(tmp_path), "--config",
                          str(REPO / "configs" / "smoke.yaml")], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "pending" in out.stdout and "core-hours still to go" in out.stdout
