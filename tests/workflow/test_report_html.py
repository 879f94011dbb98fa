"""The report rule through Snakemake, its `--report`, and report.html in headless Chromium.

A synthetic study file (every kind of run, so every figure is drawn) is put where the
workflow expects it; the `report` rule builds the report from it, with the study's plugin
for Fig. 1 (--allowed-rules report build_styles: no simulation runs; the plugin is a copy of
the checkout's cached build), `snakemake --report` collects it, and headless Chromium opens
report.html: a screenshot that is not blank, every figure in the DOM with its image
decoded and data in each of its panels, the crushing ratio with a value, no console
errors.  Chromium is a system dependency (`make system-deps`, which
`make test` runs): without it this test fails, it does not skip.
"""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from demtriax.report import page as report
from demtriax.styles import env

import synthetic_study as syn

REPO = Path(__file__).resolve().parents[2]
STUDY = "htmltest"
CONFIG = {
    "study": STUDY,
    "seed": 11,
    "material": {"density": 2675, "poisson_ratio": 0.2, "friction_prep": 0.0,
                 "friction_shear": 0.25, "local_damping": 0.2},
    "sample": {"psd_mm": [[0.4, 0], [0.6, 100]], "n_particles": 400, "loose_solid_fraction": 0.3},
    "preparation": {"confining_stress": 1.0e5, "shear_modulus": 1.0e8},
    "shear": {"strain_rate": 20.0, "final_strain": 0.03},
    "runs": {"drained": {"sigma3": [1.0e5]}},
}
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000"]


def chromium() -> str:
    for name in (os.environ.get("CHROMIUM"), "chromium", "chromium-browser"):
        if name and shutil.which(name):
            return shutil.which(name)
    pytest.fail("headless Chromium is needed for the report test and was not found: run "
                "`make system-deps` (apt-get install chromium) or set CHROMIUM=/path/to/chromium")


def snakemake(work, *args):
    cmd = [str(Path(sys.executable).parent / "snakemake"), "--snakefile", str(REPO / "Snakefile"),
           "--directory", str(work), "--configfile", str(work / "cfg.yaml"),
           "--allowed-rules", "report", "build_styles", *args]
    return subprocess.run(cmd, capture_output=True, text=True, env=env.runtime_env(), timeout=300)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    work = tmp_path_factory.mktemp("html")
    (work / "cfg.yaml").write_text(yaml.safe_dump(CONFIG))
    nc = syn.make_study(work / "synthetic")
    (work / "results" / STUDY).mkdir(parents=True)
    shutil.copy2(nc, work / "results" / STUDY / "study.nc")
    proc = snakemake(work, "--cores", "1", "--", f"reports/{STUDY}/index.html")
    assert proc.returncode == 0, proc.stderr[-4000:]
    return work


def test_report_rule_outputs(built):
    out = built / "reports" / STUDY
    assert sorted(p.name for p in out.iterdir()) == sorted(report.output_names())


def test_snakemake_report(built):
    target = built / "snakemake_report.html"
    proc = snakemake(built, "--report", str(target), "--", f"reports/{STUDY}/index.html")
    assert proc.returncode == 0, proc.stderr[-4000:]
    text = target.read_text(errors="replace")
    for spec in report.FIGURES:
        assert f"{spec.stem}.png" in text, spec.stem
    for key in report.TABLE_KEYS:
        assert f"table_{key}.csv" in text
    for category in ("Macro-scale", "Micro-scale", "Critical state", "Tables", "Study report"):
        assert category in text


def test_report_html_in_headless_chromium(built, tmp_path):
    import matplotlib.image

    page = built / "reports" / STUDY / "report.html"
    exe = chromium()
    shot = tmp_path / "shot.png"
    common = [exe, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}"]
    proc = subprocess.run([*common, f"--screenshot={shot}", "--window-size=1400,3000",
                           page.as_uri()], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    img = matplotlib.image.imread(shot)
    assert img.shape[:2] == (3000, 1400)
    rgb = img[..., :3]
    assert rgb.std() > 0.05                                   # not blank
    assert (rgb.min(axis=2) < 0.9).mean() > 0.02              # ink on the page
    colours = np.unique((rgb[::4, ::4] * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) > 50                                  # figures, not just text

    dom = subprocess.run([*common, "--dump-dom", page.as_uri()], capture_output=True, text=True,
                         timeout=120)
    assert dom.returncode == 0, dom.stderr[-3000:]
    n = len(report.FIGURES)
    assert f'data-figures-loaded="{n}/{n}"' in dom.stdout     # every image decoded
    for spec in report.FIGURES:
        m = re.search(rf'<figure class="figure" id="{spec.key}"[^>]*>\s*<img [^>]*'
                      rf'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', dom.stdout)
        assert m and len(m.group(1)) > 1000, spec.key
        # every panel of every figure draws some run's data (demtriax.report.figures.axes_with_data)
        d = re.search(rf'<figure class="figure" id="{spec.key}"[^>]*data-axes-with-data="(\d+)/(\d+)"',
                      dom.stdout)
        assert d and int(d.group(2)) >= 1 and d.group(1) == d.group(2), (spec.key, d and d.groups())
    # the crushing ratio row has this study's value and the paper's
    row = re.search(r"<tr><td>crushed/uncrushed</td>(.*?)</tr>", dom.stdout)
    assert row, "no crushed/uncrushed row in the ratios table"
    cells = re.findall(r"<td[^>]*>(.*?)</td>", row.group(1))
    assert re.match(r"\d+\.\d+", cells[3]) and re.match(r"\d+\.\d+", cells[4]), cells
    for text in (proc.stderr, dom.stderr):                    # no page errors
        console = [line for line in text.splitlines() if ":CONSOLE" in line]
        assert not console, console


def test_smoke_study_critical_state_line():
    """On the smoke study (after `make smoke`): the fitted M lies within 0.6-0.85."""
    nc = REPO / "results" / "smoke" / "study.nc"
    if not nc.exists():
        pytest.skip("results/smoke/study.nc not built (run `make smoke`)")
    import xarray as xr

    with xr.open_dataset(nc) as ds:
        csl, _ = report.study_csl_attrs(ds.load())
    assert 0.6 <= csl["csl_M"] <= 0.85, csl
    assert csl["csl_M_ci_low"] <= csl["csl_M"] <= csl["csl_M_ci_high"]
    assert csl["csl_lambda"] > 0
