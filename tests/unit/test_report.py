import os
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from demtriax import report
from demtriax.netcdf_io import STUDY_VARIABLES, gather

FIGS = list(report.FIGURES)
PAGES = ["report.md", "index.html"]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def study_dataset(runs):
    """A study.nc-like dataset; runs = list of (id, method, contact, G, sigma0)."""
    grid = np.linspace(0, 0.3, 31)
    n = len(runs)
    decay = np.exp(-grid / 0.03)
    data = {}
    for name in STUDY_VARIABLES:
        data[name] = (("run", "axial_strain"), np.tile(1.0 - 0.5 * decay, (n, 1)))
    data["p_eff"] = (("run", "axial_strain"),
                     np.array([r[4] * (0.5 + 0.5 * decay) for r in runs]).reshape(n, -1))
    data["q"] = (("run", "axial_strain"),
                 np.array([r[4] * 0.6 * (1 - decay) for r in runs]).reshape(n, -1))
    for name in ("p_cs", "q_cs", "M_cs", "e_cs", "cs_window"):
        data[name] = ("run", np.full(n, 0.05 if name == "cs_window" else 1.0))
    data["p_cs"] = ("run", np.array([r[4] * 0.5 for r in runs], dtype=float))
    data["q_cs"] = ("run", np.array([r[4] * 0.6 for r in runs], dtype=float))
    data["cs_reached"] = ("run", np.ones(n, dtype=np.int8))
    ds = xr.Dataset(
        data,
        coords={
            "run": ("run", np.array([r[0] for r in runs], dtype=str)),
            "axial_strain": grid,
            "method": ("run", np.array([r[1] for r in runs], dtype=str)),
            "contact": ("run", np.array([r[2] for r in runs], dtype=str)),
            "shear_modulus": ("run", np.array([r[3] for r in runs], dtype=float)),
            "confining_stress": ("run", np.array([r[4] for r in runs], dtype=float)),
            "crushing": ("run", np.zeros(n, dtype=np.int8)),
        },
        attrs={"package_version": "0.1.0", "missing_runs": ""},
    )
    return ds


RUNS = [
    ("cv_s", "CV", "smooth", 29e9, 300e3),
    ("cv_r", "CV", "rough", 29e9, 300e3),
    ("dr", "drained", "smooth", 29e9, 300e3),
    ("cp", "constant_p", "smooth", 29e9, 40e6),
]


def test_labels():
    ds = study_dataset(RUNS)
    assert report.run_labels(ds) == [
        "CV smooth G=29 GPa", "CV rough G=29 GPa", "drained σ'3=300 kPa", "constant p'=40 MPa"]
    ds2 = study_dataset([("a", "CV", "smooth", 29e9, 300e3), ("b", "CV", "smooth", 29e9, 1e6)])
    assert report.run_labels(ds2) == ["CV smooth G=29 GPa σ'0=300 kPa", "CV smooth G=29 GPa σ'0=1 MPa"]
    ds3 = study_dataset([("a", "CV", "smooth", 29e9, 300e3), ("b", "CV", "smooth", 29e9, 300e3)])
    assert report.run_labels(ds3) == ["CV smooth G=29 GPa [a]", "CV smooth G=29 GPa [b]"]


def test_report_writes_all_figures(tmp_path):
    nc = tmp_path / "study.nc"
    study_dataset(RUNS).to_netcdf(nc)
    out = tmp_path / "rep"
    files = report.make_report(nc, out)
    assert [f.name for f in files] == FIGS + PAGES
    for f in files[:len(FIGS)]:
        assert f.read_bytes()[:8] == PNG_MAGIC
    assert sorted(os.listdir(out)) == sorted(FIGS + PAGES)  # no temp files
    md = (out / "report.md").read_text()
    page = (out / "index.html").read_text()
    for fig in FIGS:
        assert f"]({fig})" in md
        assert f'<img src="{fig}"' in page
    assert "Skipped" not in md and "Skipped" not in page
    assert "| cv_s | CV smooth G=29 GPa | CV | smooth | 29 GPa | 300 kPa |" in md
    assert "| cp | constant p'=40 MPa |" in md
    assert "<td>constant p&#x27;=40 MPa</td>" in page
    assert page.count("<tr>") == len(RUNS) + 1


def test_report_skips_absent_data_with_note(tmp_path):
    ds = study_dataset(RUNS).drop_vars("mech_coordination")
    nc = tmp_path / "study.nc"
    ds.to_netcdf(nc)
    out = tmp_path / "rep"
    out.mkdir()
    stale = out / "fig_c_coordination.png"
    stale.write_bytes(b"old")
    files = report.make_report(nc, out)
    names = [f.name for f in files]
    assert "fig_c_coordination.png" not in names
    assert not stale.exists()  # an out-of-date figure does not survive
    assert "fig_a_q_p_axial.png" in names
    md = (out / "report.md").read_text()
    assert "*Skipped: variable 'mech_coordination' absent from the study file.*" in md
    page = (out / "index.html").read_text()
    assert "Skipped: variable &#x27;mech_coordination&#x27; absent" in page
    assert "fig_c_coordination.png" not in page


def test_report_all_nan_variable_skipped(tmp_path):
    ds = study_dataset(RUNS)
    ds["coordination"][:] = np.nan
    nc = tmp_path / "study.nc"
    ds.to_netcdf(nc)
    files = report.make_report(nc, tmp_path / "rep")
    assert "fig_c_coordination.png" not in [f.name for f in files]
    assert "'coordination' has no finite values" in (tmp_path / "rep" / "report.md").read_text()


def test_report_no_runs_from_gather(tmp_path):
    nc = tmp_path / "study.nc"
    gather([], nc, tmp_path / "cs.csv", axial_grid_points=11, expected_runs=["a"], final_strain=0.3)
    files = report.make_report(nc, tmp_path / "rep")
    assert [f.name for f in files] == PAGES
    md = (tmp_path / "rep" / "report.md").read_text()
    assert md.count("*Skipped: no runs in the study.*") == len(FIGS)
    assert "missing runs: a" in md
    assert "No runs in the study" in (tmp_path / "rep" / "index.html").read_text()


def test_report_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.nc"):
        report.make_report(tmp_path / "nope.nc", tmp_path / "rep")
    assert not (tmp_path / "rep").exists()


def test_report_cli(tmp_path):
    nc = tmp_path / "study.nc"
    study_dataset(RUNS[:2]).to_netcdf(nc)
    env = dict(os.environ)
    workflow = os.path.join(os.path.dirname(__file__), "..", "..", "workflow")
    env["PYTHONPATH"] = os.path.abspath(workflow) + os.pathsep + env.get("PYTHONPATH", "")
    res = subprocess.run([sys.executable, "-m", "demtriax.report", str(nc), str(tmp_path / "r")],
                         env=env, check=True, capture_output=True, text=True)
    assert res.stdout.split() == [str(tmp_path / "r" / f) for f in FIGS + PAGES]
