"""The study report: figures, CSL fit, tables beside the paper, the page (demtriax.report)."""
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml

from demtriax.data.gather import OPTIONAL_SERIES, gather
from demtriax.report import figures, tables
from demtriax.report import page as report

import synthetic_study as syn

REPO = Path(__file__).resolve().parents[2]
REFERENCE = REPO / "configs" / "reference" / "keishing2020.yaml"
KEYS = [s.key for s in report.FIGURES]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """The synthetic study with every kind of run, and its report."""
    work = tmp_path_factory.mktemp("full")
    nc = syn.make_study(work)
    files = report.make_report(nc, work / "rep")
    return nc, work / "rep", files


def figure_blocks(page):
    """figure key -> 'drawn' | 'skipped: reason' from report.html."""
    out = {}
    for m in re.finditer(r'<figure class="figure" id="(\w+)" data-figure="\w+"[^>]*>\s*<img [^>]*'
                         r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page):
        assert len(m.group(2)) > 1000, m.group(1)
        out[m.group(1)] = "drawn"
    for m in re.finditer(r'<div class="skipped" id="(\w+)" data-figure="\w+" data-skipped="([^"]+)"',
                         page):
        out[m.group(1)] = "skipped: " + m.group(2)
    return out


# --------------------------------------------------------------------------- #
def test_labels():
    runs = [("cv_s", "CV", "smooth", 29e9, 300e3), ("cv_r", "CV", "rough", 29e9, 300e3),
            ("dr", "drained", "smooth", 29e9, 300e3), ("cp", "constant_p", "smooth", 29e9, 40e6)]

    def dataset(rs):
        n = len(rs)
        return xr.Dataset(coords={
            "run": ("run", [r[0] for r in rs]), "stress_path": ("run", [r[1] for r in rs]),
            "contact": ("run", [r[2] for r in rs]), "shear_modulus": ("run", [r[3] for r in rs]),
            "confining_stress": ("run", [r[4] for r in rs]), "crushing": ("run", np.zeros(n, int))})

    assert report.run_labels(dataset(runs)) == [
        "CV smooth G=29 GPa", "CV rough G=29 GPa", "drained σ'3=300 kPa", "constant p'=40 MPa"]
    assert report.run_labels(dataset([("a", "CV", "smooth", 29e9, 300e3),
                                      ("b", "CV", "smooth", 29e9, 1e6)])) == [
        "CV smooth G=29 GPa σ'0=300 kPa", "CV smooth G=29 GPa σ'0=1 MPa"]
    assert report.run_labels(dataset([("a", "CV", "smooth", 29e9, 300e3),
                                      ("b", "CV", "smooth", 29e9, 300e3)])) == [
        "CV smooth G=29 GPa [a]", "CV smooth G=29 GPa [b]"]


def test_full_study_has_every_figure(full):
    nc, out, files = full
    assert [f.name for f in files] == report.output_names()
    assert sorted(os.listdir(out)) == sorted(report.output_names())   # no temp files
    for f in files:
        if f.suffix == ".png":
            assert f.read_bytes()[:8] == PNG_MAGIC, f
        if f.suffix == ".svg":
            assert b"<svg" in f.read_bytes()[:2000], f
    page = (out / "report.html").read_text()
    assert figure_blocks(page) == {k: "drawn" for k in KEYS}
    # self-contained: no external stylesheet, script or image
    assert not re.search(r'<(link|script)[^>]+(href|src)=', page)
    assert not re.search(r'<img [^>]*src="(?!data:)', page)
    md = (out / "report.md").read_text()
    for spec in report.FIGURES:
        assert f"]({spec.stem}.png)" in md
    assert 'href="report.html"' in (out / "index.html").read_text()
    assert "study: synthetic" in page        # the config used
    assert "Provenance" in page and "deadbeef" in page and "55" in page


def test_every_panel_of_every_figure_has_data(full):
    page = (full[1] / "report.html").read_text()
    found = dict(re.findall(r'<figure class="figure" id="(\w+)" [^>]*data-axes-with-data="([^"]*)"',
                            page))
    assert set(found) == set(KEYS)
    for key, value in found.items():
        k, n = map(int, value.split("/"))
        assert n >= 1 and k == n, (key, value)


def test_axes_with_data_finds_an_empty_panel():
    import matplotlib

    matplotlib.use("Agg")
    fig = figures._figure()
    a, b, c = (fig.add_subplot(1, 3, k) for k in (1, 2, 3))
    a.plot([0, 1], [1, 2], label="run A")
    b.plot([0, 1], [np.nan, np.nan], label="run A")      # a run, but no finite point
    b.axhline(1.0, label="paper")                        # a reference line is not data
    c.plot([1], [1], gid=figures.DATA_GID, label="run A, before shearing")
    assert figures.axes_with_data(fig, ["run A"]) == (2, 3)


def test_study_nc_carries_the_csl_fit_and_the_new_variables(full):
    nc, _, _ = full
    with xr.open_dataset(nc) as ds:
        a = ds.attrs
        # recovered from the synthetic end states through write_run and gather
        assert abs(a["csl_M"] - syn.M_TRUE) < 1e-6
        assert abs(a["csl_lambda"] - syn.LAMBDA) < 1e-6
        assert abs(a["csl_Gamma"] - syn.GAMMA) < 1e-6
        assert a["csl_M_ci_low"] <= a["csl_M"] <= a["csl_M_ci_high"]
        assert a["csl_status"] == "ok" and a["csl_p_ref"] == 1e3
        # the end states of the CSL fit: run/replicate
        assert a["csl_e_runs"].split(",") == [f"{r}/r0" for r in (
            "cv-smooth-G2.9e10", "drained-s3_1.5e5", "drained-s3_3e5", "drained-s3_5e5",
            "constp-p4e7", "constp-p4.7e7")]
        assert "crush-cv-smooth-G2.9e10" not in a["csl_M_runs"]
        for name in OPTIONAL_SERIES:
            assert ds[name].dims == ("run", "replicate", "axial_strain")
            assert ds[name].attrs["units"]
            assert np.isfinite(ds[name].sel(run="bm-smooth-G2.9e10")).any(), name
            if name in ("fluid_pressure_abs", "fluid_bulk_modulus"):     # the BM path's alone
                assert np.isnan(ds[name].sel(run="cv-smooth-G2.9e10")).all(), name
        assert ds["fluid_pressure_abs"].attrs["units"] == "Pa"
        assert ds["pore_volume"].attrs["units"] == "m3"
        assert (ds["sample_n_particles"] == 1000).all()
        assert float(ds["sample_d_min"][0, 0]) == 3e-4 and float(ds["sample_d_max"][0, 0]) == 1e-3
        assert ds["psd_passing"].dims == ("run", "replicate", "psd_stage", "psd_point")
        assert np.isnan(ds["psd_passing"].sel(run="cv-smooth-G2.9e10")).all()
        for name in ("coordination_cs", "fabric_dev_cs", "overlap_max_peak", "G_sec_initial"):
            assert np.isfinite(ds[name]).all(), name
            assert ds[name].attrs["units"]


def test_paper_values_are_the_reference_files(full, tmp_path):
    nc, out, _ = full
    ref = yaml.safe_load(REFERENCE.read_text())

    def check(table_dir, ref):
        cs = pd.concat([pd.read_csv(table_dir / "table_cs_comparison.csv"),
                        pd.read_csv(table_dir / "table_micro.csv")], ignore_index=True)
        given = {(r["method"], r["contact"], float(r["G_Pa"])): r for r in ref["runs"]}
        with xr.open_dataset(nc) as ds:
            # a run with rolling resistance has no paper values, as a crushing run
            meta = {str(r): (str(m), str(c), float(g), int(k) or mr > 0) for r, m, c, g, k, mr
                    in zip(ds.run.values, ds.stress_path.values, ds.contact.values,
                           ds.shear_modulus.values, ds.crushing.values,
                           ds.rolling_friction.values)}
        n_matched = 0
        for _, row in cs.iterrows():
            method, contact, g, crush = meta[row["run"]]
            paper_run = given.get((method, contact, g)) if not crush else None
            if row["quantity"] in ("p_cs", "q_cs"):
                if paper_run is not None:
                    assert row["paper"] == float(paper_run[f"{row['quantity']}_Pa"])
                    n_matched += 1
                else:
                    assert math.isnan(row["paper"])
            if row["quantity"] == "M_cs" and not crush:
                assert row["paper"] == float(ref["trends"]["stress_ratio_cs_M"])
            if row["quantity"] == "coordination_cs" and method in ("CV", "BM") and not crush:
                assert [row["paper_low"], row["paper_high"]] == ref["trends"]["coordination_cs_range"]
            if row["quantity"] == "mech_coordination_cs" and method in ("CV", "BM") and not crush:
                assert [row["paper_low"], row["paper_high"]] == \
                    ref["trends"]["mech_coordination_cs_range"]
            if row["quantity"] == "fabric_dev_cs" and method in ("CV", "BM") and not crush:
                assert [row["paper_low"], row["paper_high"]] == ref["trends"]["fabric_dev_cs_range"]
            if row["quantity"] == "overlap_mean_cs" and method in ("CV", "BM") and not crush:
                assert row["paper_high"] == ref["trends"]["mean_overlap_over_mean_radius_max"]
            if row["quantity"] == "e_cs":
                assert math.isnan(row["paper"])   # the paper gives none
        assert n_matched == 2 * len(ref["runs"])   # every paper run has its twin here
        csl = pd.read_csv(table_dir / "table_csl.csv").set_index("quantity")
        assert csl.loc["M", "paper"] == ref["trends"]["stress_ratio_cs_M"]
        scale = pd.read_csv(table_dir / "table_scale.csv").set_index("quantity")
        for key in ("n_particles", "d_min_m", "d_max_m", "d50_m", "strain_rate_per_s",
                    "max_inertial_number"):
            assert scale.loc[key, "paper"] == float(ref["sample"][key]), key
        ratios = pd.read_csv(table_dir / "table_ratios.csv")
        r = ratios[(ratios.ratio == "rough/smooth") & (ratios.numerator == "cv-rough-G2.9e10")
                   & (ratios.quantity == "p_cs")].iloc[0]
        p = {(x["method"], x["contact"], float(x["G_Pa"])): float(x["p_cs_Pa"]) for x in ref["runs"]}
        assert r["paper"] == pytest.approx(p[("CV", "rough", 2.9e10)] / p[("CV", "smooth", 2.9e10)],
                                           rel=1e-12)
        assert r["mean"] == pytest.approx(50 / 60, rel=1e-9)
        return cs

    cs = check(out, ref)
    page = (out / "report.html").read_text()
    # the page shows the same numbers (4 significant digits, MPa)
    cv = ref["runs"][0]
    assert f'<td class="paper">{float(cv["p_cs_Pa"]) / 1e6:.4g}</td>' in page
    assert f'<td class="paper">{float(cv["q_cs_Pa"]) / 1e6:.4g}</td>' in page
    lo, hi = ref["trends"]["coordination_cs_range"]
    assert f'<td class="paper">{lo:.4g}–{hi:.4g}</td>' in page
    assert len(cs) == (len(tables._CS_QUANTITIES) + len(tables._MICRO_QUANTITIES)) * len(syn.FULL_RUNS)

    # another reference file: the report follows the file, not constants in the code
    alt = yaml.safe_load(REFERENCE.read_text())
    for run in alt["runs"]:
        run["p_cs_Pa"] = float(run["p_cs_Pa"]) * 1.1
        run["q_cs_Pa"] = float(run["q_cs_Pa"]) * 0.9
    alt["trends"]["stress_ratio_cs_M"] = 0.8
    alt["trends"]["coordination_cs_range"] = [4.0, 4.4]
    alt["sample"]["n_particles"] = 12345
    alt_path = tmp_path / "alt.yaml"
    alt_path.write_text(yaml.safe_dump(alt))
    with xr.open_dataset(nc) as ds:
        ds = ds.load()
    ctx, _ = report.build_context(ds, alt_path)
    (tmp_path / "rep").mkdir()
    shown = []
    for t in tables.all_tables(ds, ctx.labels, ctx.ref, ctx.csl):
        t.data.to_csv(tmp_path / "rep" / f"table_{t.key}.csv", index=False)
        if t.key in ("cs_comparison", "micro"):
            shown.append(t)
        if t.key == "scale":
            assert t.rows[0][2] == "12345"
    check(tmp_path / "rep", alt)
    html = report._render_html("t", [], [], shown, "", [])
    assert f'<td class="paper">{float(alt["runs"][0]["p_cs_Pa"]) / 1e6:.4g}</td>' in html
    assert '<td class="paper">4–4.4</td>' in html


def test_drained_only_study_skips_with_reasons(tmp_path):
    nc = syn.make_study(tmp_path, runs=syn.DRAINED_ONLY)
    files = report.make_report(nc, tmp_path / "rep", svg=False)
    assert [f.name for f in files] == report.output_names(svg=False)
    page = (tmp_path / "rep" / "report.html").read_text()
    assert ".svg\"" not in page        # no link to a figure it did not write
    blocks = figure_blocks(page)
    assert set(blocks) == set(KEYS)
    assert blocks["fig05"].startswith("skipped: no run with particle crushing")
    assert blocks["fig06"].startswith("skipped: no particle-size distributions")
    for key in ("fig01", "fig07", "fig08", "fig09", "fig10", "fig11", "fig12", "fig13", "fig14"):
        assert blocks[key] == "drawn", key
    assert "no BM run series" in page                     # Fig. 1: the law alone
    assert "No comparable pairs of runs" in page          # ratio table
    # the placeholder image exists and says why
    assert (tmp_path / "rep" / "fig05_crushing.png").read_bytes()[:8] == PNG_MAGIC
    with xr.open_dataset(nc) as ds:
        assert ds.attrs["csl_e_n"] == 3 and abs(ds.attrs["csl_lambda"] - syn.LAMBDA) < 1e-6


def skip_reasons(ds):
    """figure key -> None (drawn) or the reason, from the builders (no rendering)."""
    ctx, _ = report.build_context(ds)
    out = {}
    for spec in report.FIGURES:
        try:
            figures.build(spec, ctx)
            out[spec.key] = None
        except figures.Skip as exc:
            out[spec.key] = str(exc)
    return out


def test_missing_variable_and_no_runs(full, tmp_path):
    nc, _, _ = full
    with xr.open_dataset(nc) as ds:
        ds = ds.load()
    reasons = skip_reasons(ds.drop_vars("mech_coordination"))
    assert reasons["fig13"] == "variable 'mech_coordination' absent from the study file"
    assert reasons["fig07"] is None
    cut = ds.copy()
    cut["fabric_dev"][:] = np.nan
    assert skip_reasons(cut)["fig14"] == "variable 'fabric_dev' has no finite values in the sheared runs"
    no_bm = ds.drop_vars(["fluid_pressure_abs", "fluid_bulk_modulus"])
    assert skip_reasons(no_bm)["fig01"] is None              # the law alone

    empty = tmp_path / "empty.nc"
    gather([], empty, tmp_path / "cs.csv", axial_grid_points=11, expected_runs=["a"],
           final_strain=0.3)
    with xr.open_dataset(empty) as ds0:
        reasons = skip_reasons(ds0.load())
    assert reasons["fig01"] is None                          # the law needs no runs
    assert all(reasons[k].startswith("no run") for k in KEYS if k != "fig01"), reasons


def test_fig1_draws_the_law_from_the_plugin_it_is_given(full, monkeypatch, tmp_path):
    """The workflow's report passes the study's own plugin build; the checkout's may not
    exist (a fresh clone's `make smoke` builds only the study's)."""
    from demtriax.styles import plugin_lib

    built = plugin_lib.plugin_path()
    monkeypatch.delenv("TRIAX_PLUGIN", raising=False)
    monkeypatch.setattr(plugin_lib, "DEFAULT_PLUGIN", tmp_path / "absent" / "triaxstyles.so")
    plugin_lib.load.cache_clear()
    try:
        nc, _, _ = full
        with xr.open_dataset(nc) as ds:
            ds = ds.load()
        [fig1] = [s for s in report.FIGURES if s.key == "fig01"]
        ctx, _ = report.build_context(ds)
        with pytest.raises(figures.Skip, match="absent/triaxstyles.so is not built"):
            figures.build(fig1, ctx)
        ctx, _ = report.build_context(ds, plugin=built)
        figures.build(fig1, ctx)                             # drawn
    finally:
        plugin_lib.load.cache_clear()


def test_old_study_file_gets_the_fit_at_report_time(full):
    nc, _, _ = full
    with xr.open_dataset(nc) as ds:
        ds = ds.load()
    stored, source = report.study_csl_attrs(ds)
    assert source.startswith("study file")
    ds.attrs = {k: v for k, v in ds.attrs.items() if not k.startswith("csl_")}
    csl, source = report.study_csl_attrs(ds)
    assert "computed at report time" in source
    for key in ("csl_M", "csl_M_ci_low", "csl_lambda", "csl_Gamma", "csl_e_runs"):
        assert csl[key] == stored[key], key


def test_every_output_has_a_caption_file():
    captions = REPO / "workflow" / "report"
    for spec in report.FIGURES:
        text = (captions / f"{spec.key}.rst").read_text()
        # the Snakemake report's caption opens with the figure's own (FIGURES), not a copy
        # that drifted from it
        caption = spec.caption.replace(figures.BAND, "")
        assert text.splitlines()[0] == f"**Fig. {spec.number} – {spec.title}.** {caption}", \
            spec.key
    for key in report.TABLE_KEYS:
        assert (captions / f"table_{key}.rst").exists()
    assert (captions / "report_html.rst").exists() and (captions / "workflow.rst").exists()
    assert len({s.stem for s in report.FIGURES}) == len(report.FIGURES)
    # the paper's figures 1 and 5-14 are all there
    assert {s.number for s in figures.FIGURES} >= {"1"} | {str(k) for k in range(5, 15)}


def test_report_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.nc"):
        report.make_report(tmp_path / "nope.nc", tmp_path / "rep")
    assert not (tmp_path / "rep").exists()


def test_report_cli(tmp_path):
    nc = tmp_path / "empty.nc"
    gather([], nc, tmp_path / "cs.csv", axial_grid_points=11, final_strain=0.3)
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO / "workflow") + os.pathsep + env.get("PYTHONPATH", "")
    res = subprocess.run([sys.executable, "-m", "demtriax.report", str(nc), str(tmp_path / "r"),
                          "--no-svg"], env=env, check=True, capture_output=True, text=True)
    assert res.stdout.split() == [str(tmp_path / "r" / f) for f in report.output_names(svg=False)]
    page = (tmp_path / "r" / "report.html").read_text()
    assert "No comparable pairs" in page and "Skipped: no runs in the study" in page
