"""study.nc, cs_summary.csv and ensemble_summary.csv from run files (demtriax.data.gather):
the data contract, the ensemble statistics and the paired ratios."""
import os

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from demtriax import __version__, open_study
from demtriax.data import gather, stats
from demtriax.data.results import read_study

from run_files import make_run

BM_COLUMNS = {"fluid_pressure_abs": "Pa", "fluid_bulk_modulus": "Pa", "bm_stored_strain": "1",
              "bm_bound_active": "1", "pore_volume": "m3", "bm_bound_active_share": "1",
              "bm_air_volume": "1", "bm_dilatancy_bound": "1", "bm_air_bound_share": "1"}


def test_gather(tmp_path):
    a, cols_a = make_run(tmp_path, "CV_a", final=0.3)
    b, cols_b = make_run(tmp_path, "CV_b", final=0.3, run_final=0.12, contact="rough")
    c, _ = make_run(tmp_path, "dr_c", final=0.3, run_final=0.2, method="drained",
                    confining_stress=100e3)
    out_nc, out_csv = tmp_path / "study.nc", tmp_path / "cs_summary.csv"
    gather.gather([b, a, c], out_nc, out_csv, axial_grid_points=61,
                  expected_runs=["CV_a", "CV_b", "gone", "dr_c"], study_attrs={"purpose": "test"})
    with xr.open_dataset(out_nc, engine="netcdf4") as ds:
        ds = ds.load()
    assert list(ds["run"].values) == ["CV_a", "CV_b", "dr_c"]  # expected order
    assert ds.attrs["missing_runs"] == "gone/r0" and ds.attrs["n_missing_runs"] == 1
    assert list(ds["replicate"].values) == [0] and ds.attrs["n_replicates"] == 1
    assert ds.attrs["purpose"] == "test" and ds.attrs["package_version"] == __version__
    for key in ("lammps_version", "git_commit", "creation_time", "reproducibility"):
        assert ds.attrs[key]
    grid = ds["axial_strain"].values
    np.testing.assert_allclose(grid, np.linspace(0, 0.3, 61))
    assert list(ds["stress_path"].values) == ["CV", "CV", "drained"]
    assert list(ds["contact"].values) == ["smooth", "rough", "smooth"]
    assert ds["confining_stress"].sel(run="dr_c") == 100e3
    for name in gather.STUDY_SERIES:
        assert ds[name].dims == ("run", "replicate", "axial_strain")
    for name in ds.variables:
        assert "units" in ds[name].attrs, name
    # interpolation equals the synthetic curve, NaN beyond each run's end
    q_b = ds["q"].sel(run="CV_b", replicate=0).values
    inside = grid <= 0.12 + 1e-12
    np.testing.assert_allclose(q_b[inside], np.interp(grid[inside], cols_b["axial_strain"],
                                                      cols_b["q"]))
    assert np.isnan(q_b[~inside]).all() and (~inside).sum() == 36
    # measures and records equal the run files'
    with xr.open_dataset(a) as ra:
        for name in ("p_cs", "cs_reached", "coordination_cs", "G_sec_initial", "q_peak"):
            assert ds[name].sel(run="CV_a", replicate=0) == ra.attrs[name], name
            # one replicate: its value is the mean, with no interval
            assert ds[f"{name}_mean"].sel(run="CV_a") == ra.attrs[name], name
            assert int(ds[f"{name}_n"].sel(run="CV_a")) == 1
            assert np.isnan(ds[f"{name}_ci_low"].sel(run="CV_a")), name
    assert int(ds["n_steps"].sel(run="CV_a", replicate=0)) == 300000
    assert float(ds["wall_time_s"].sel(run="CV_a", replicate=0)) == 12.5
    assert np.isnan(ds["sample_n_particles"].sel(run="CV_a", replicate=0))  # not in this metadata
    assert list(ds["settings_digest"].values.ravel()) == ["abc123"] * 3
    assert list(ds["seed"].values) == [7]
    csv = pd.read_csv(out_csv)
    assert list(csv.columns) == gather.CS_SUMMARY_COLUMNS
    assert list(csv["run"]) == ["CV_a", "CV_b", "dr_c"]
    np.testing.assert_allclose(csv["p_cs"], ds["p_cs"].values.ravel(), rtol=1e-15)
    assert list(csv["replicate"]) == [0, 0, 0]
    assert (csv["window"] == 0.05).all()
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]


def test_study_file_follows_cf_and_keeps_counts_whole(tmp_path):
    """CF-1.10 global attributes, UDUNITS units on every variable, flags with their
    meanings, and integer counts: a crushing run's particle count steps, never fractions."""
    import cf_units
    import netCDF4

    def crushes(cols):     # 1000 particles, one more every 7 outputs
        cols["n_particles"] = 1000 + np.arange(cols["step"].size, dtype=np.int64) // 7

    a, cols = make_run(tmp_path, "crush", crushing=1, columns=crushes)
    b, _ = make_run(tmp_path, "short", run_final=0.1)
    gather.gather([a, b], tmp_path / "s.nc", tmp_path / "s.csv", axial_grid_points=97)
    with xr.open_dataset(tmp_path / "s.nc") as ds:
        ds = ds.load()
    assert ds.attrs["Conventions"] == "CF-1.10"
    assert "demtriax.data.gather" in ds.attrs["history"] and "Keishing" in ds.attrs["references"]
    for name in ds.variables:
        units = ds[name].attrs.get("units")
        assert units is not None, name
        cf_units.Unit(units)                     # raises on a unit UDUNITS does not know
    for name in ("crushing", "cs_reached", "stopped_at_cs"):
        if name in ds.variables:
            assert list(ds[name].attrs["flag_values"]) == [0, 1], name
            assert len(ds[name].attrs["flag_meanings"].split()) == 2, name
    n = ds["n_particles"].sel(run="crush", replicate=0).values
    assert np.all(n == np.round(n)) and n[0] == 1000 and n[-1] == cols["n_particles"][-1]
    # the last output at or before each grid strain
    at = np.searchsorted(cols["axial_strain"], ds["axial_strain"].values, side="right") - 1
    np.testing.assert_array_equal(n, cols["n_particles"][at])
    short = ds["n_particles"].sel(run="short", replicate=0).values
    assert np.isnan(short[ds["axial_strain"].values > 0.1 + 1e-12]).all()
    with netCDF4.Dataset(tmp_path / "s.nc") as raw:
        for name in ("n_particles", "n_steps"):
            assert raw[name].dtype == np.int32 and raw[name].getncattr("_FillValue") == -1


def test_no_extrapolation_below_the_first_strain(tmp_path):
    a, _ = make_run(tmp_path, "a")
    with xr.open_dataset(a) as ds:
        ds = ds.load()
    late = ds.isel(step=slice(10, None))  # starts at eps_a = 0.01
    late.attrs["run_id"] = "late"
    late.to_netcdf(tmp_path / "late.nc")
    out = gather.gather([tmp_path / "late.nc"], tmp_path / "s.nc", tmp_path / "s.csv",
                        axial_grid_points=31)
    q = out["q"].values[0, 0]
    assert np.isnan(q[0]) and np.isfinite(q[1:]).all()


def test_duplicate_and_decreasing_runs_are_refused(tmp_path):
    a, _ = make_run(tmp_path, "a")
    with pytest.raises(ValueError, match="'a' replicate 0 appears in both"):
        gather.gather([a, a], tmp_path / "s.nc", tmp_path / "s.csv")
    with xr.open_dataset(a) as ds:
        ds = ds.load()
    ds = ds.assign_coords(axial_strain=("step", ds["axial_strain"].values[::-1]))
    ds.to_netcdf(tmp_path / "rev.nc")
    with pytest.raises(ValueError, match=r"rev\.nc.*decreases"):
        gather.gather([tmp_path / "rev.nc"], tmp_path / "s.nc", tmp_path / "s.csv")
    assert not (tmp_path / "s.nc").exists() and not (tmp_path / "s.csv").exists()


def test_no_runs(tmp_path):
    out_nc = tmp_path / "study.nc"
    gather.gather([], out_nc, tmp_path / "c.csv", axial_grid_points=11, expected_runs=["x", "y"],
                  final_strain=0.3)
    with xr.open_dataset(out_nc) as ds:
        assert ds.sizes["run"] == 0 and ds.attrs["missing_runs"] == "x/r0,y/r0"
    assert pd.read_csv(tmp_path / "c.csv").empty
    with pytest.raises(ValueError, match="final_strain"):
        gather.gather([], out_nc, tmp_path / "c.csv")


def test_the_bm_series(tmp_path):
    a, _ = make_run(tmp_path, "cv")
    b, cols = make_run(tmp_path, "bm", bm=True, method="BM")
    out = gather.gather([a, b], tmp_path / "s.nc", tmp_path / "s.csv", axial_grid_points=31)
    grid = out["axial_strain"].values
    for name, units in BM_COLUMNS.items():
        assert out[name].dims == ("run", "replicate", "axial_strain")
        assert out[name].attrs["units"] == units
        np.testing.assert_allclose(out[name].sel(run="bm", replicate=0).values,
                                   np.interp(grid, cols["axial_strain"], cols[name]), rtol=1e-12)
    assert np.isnan(out["fluid_pressure_abs"].sel(run="cv")).all()


def test_the_csl_fit(tmp_path):
    paths = [make_run(tmp_path, rid, method=method, confining_stress=p0)[0]
             for rid, method, p0 in (("d1", "drained", 1e5), ("d2", "drained", 3e5),
                                     ("c1", "CV", 2e5))]
    out = gather.gather(paths, tmp_path / "s.nc", tmp_path / "s.csv", axial_grid_points=31)
    for key in ("csl_M", "csl_M_ci_low", "csl_M_ci_high", "csl_lambda", "csl_Gamma",
                "csl_status", "csl_M_runs", "csl_e_runs"):
        assert key in out.attrs, key
    assert out.attrs["csl_M"] == pytest.approx(float(out["M_cs"].mean()), rel=1e-12)


def test_psd_variables(tmp_path):
    a, _ = make_run(tmp_path, "a")
    b, _ = make_run(tmp_path, "b")
    with xr.open_dataset(a) as ds:
        ds = ds.load()
    ds["psd_diameter"] = ("psd_point", np.array([1e-4, 5e-4, 1e-3]))
    ds["psd_passing"] = (("psd_stage", "psd_point"), np.array([[0, 40, 100], [10, 60, 100.0]]))
    ds["psd_stage_strain"] = ("psd_stage", np.array([0.0, 0.15]))
    ds.to_netcdf(tmp_path / "a2.nc")
    out = gather.gather([tmp_path / "a2.nc", b], tmp_path / "s.nc", tmp_path / "s.csv",
                        axial_grid_points=11)
    assert out["psd_passing"].dims == ("run", "replicate", "psd_stage", "psd_point")
    np.testing.assert_array_equal(out["psd_passing"].sel(run="a", replicate=0).values[1],
                                  [10, 60, 100])
    assert np.isnan(out["psd_passing"].sel(run="b")).all()
    assert out["psd_diameter"].attrs["units"] == "m"
    ds = ds.drop_vars("psd_stage_strain")
    ds.to_netcdf(tmp_path / "a3.nc")
    with pytest.raises(ValueError, match=r"a3\.nc: PSD variables incomplete.*psd_stage_strain"):
        gather.gather([tmp_path / "a3.nc"], tmp_path / "t.nc", tmp_path / "t.csv")


# ----------------------------------------------------------------- ensembles
def _ensemble(tmp_path, p_cv, p_bm, missing=()):
    """A CV and a BM run (same contact and G) on replicates 0..K-1; p' at critical state
    scaled per replicate (the synthetic series end at 150 kPa x scale)."""
    paths = []
    for k, (a, b) in enumerate(zip(p_cv, p_bm)):
        for rid, method, scale in (("cv", "CV", a), ("bm", "BM", b)):
            if (rid, k) in missing:
                continue
            d = tmp_path / f"{rid}{k}"
            d.mkdir()
            path, _ = make_run(d, rid, method=method, replicate=k, seed=100 + k)
            with xr.open_dataset(path) as ds:
                ds = ds.load()
            for name in ("p_cs", "q_cs"):
                ds.attrs[name] = float(ds.attrs[name]) * scale
            ds.to_netcdf(d / "scaled.nc")
            paths.append(d / "scaled.nc")
    return paths


def test_replicates_give_means_intervals_and_paired_ratios(tmp_path):
    p_cv, p_bm = [1.0, 1.2, 0.9], [0.5, 0.66, 0.36]
    paths = _ensemble(tmp_path, p_cv, p_bm)
    out = gather.gather(paths, tmp_path / "s.nc", tmp_path / "s.csv", tmp_path / "e.csv",
                        expected_runs=["cv", "bm"], replicates=[0, 1, 2], axial_grid_points=11)
    assert out.sizes["replicate"] == 3 and list(out["seed"].values) == [100, 101, 102]
    assert out.attrs["missing_runs"] == ""
    base = 150e3 * np.asarray(p_cv)       # the synthetic runs' p' at critical state
    cv = out["p_cs"].sel(run="cv").values
    np.testing.assert_allclose(cv / cv[0], np.asarray(p_cv) / p_cv[0], rtol=1e-12)
    ref = stats.mean_ci(cv)
    assert float(out["p_cs_mean"].sel(run="cv")) == pytest.approx(ref["mean"], rel=1e-12)
    assert float(out["p_cs_ci_low"].sel(run="cv")) == pytest.approx(ref["ci_low"], rel=1e-12)
    assert float(out["p_cs_ci_high"].sel(run="cv")) == pytest.approx(ref["ci_high"], rel=1e-12)
    assert int(out["p_cs_n"].sel(run="cv")) == 3
    # the 95 % t interval of 3 values: mean +- t(0.975, 2) sd / sqrt(3), t = 4.303
    sd = np.std(cv, ddof=1)
    assert float(out["p_cs_ci_high"].sel(run="cv") - out["p_cs_mean"].sel(run="cv")) == \
        pytest.approx(4.302652729911275 * sd / np.sqrt(3), rel=1e-9)
    assert base[0] > 0
    # the pair BM/CV: a ratio per replicate (both runs share its sample), then its interval
    assert list(out["pair"].values) == ["bm/cv"]
    assert str(out["pair_kind"].values[0]) == "BM/CV"
    ratio = out["ratio_p_cs"].sel(pair="bm/cv").values
    np.testing.assert_allclose(ratio, np.asarray(p_bm) / np.asarray(p_cv), rtol=1e-12)
    rs = stats.mean_ci(ratio)
    assert float(out["ratio_p_cs_mean"].sel(pair="bm/cv")) == pytest.approx(rs["mean"])
    assert float(out["ratio_p_cs_ci_low"].sel(pair="bm/cv")) == pytest.approx(rs["ci_low"])
    # pairing: the ratios (0.5, 0.55, 0.4) spread less than the two means' ratio would say
    unpaired = stats.mean_ci(out["p_cs"].sel(run="bm").values)
    assert rs["ci_high"] - rs["ci_low"] < (unpaired["ci_high"] - unpaired["ci_low"]) / unpaired["mean"]
    ens = pd.read_csv(tmp_path / "e.csv")
    assert list(ens["run"]) == ["cv", "bm"]
    assert ens.loc[0, "p_cs_mean"] == pytest.approx(ref["mean"])
    csv = pd.read_csv(tmp_path / "s.csv")
    assert len(csv) == 6 and sorted(set(csv["replicate"])) == [0, 1, 2]


def test_a_missing_replicate_is_named_and_left_out_of_the_statistics(tmp_path):
    paths = _ensemble(tmp_path, [1.0, 1.2, 0.9], [0.5, 0.66, 0.36], missing={("bm", 1)})
    out = gather.gather(paths, tmp_path / "s.nc", tmp_path / "s.csv",
                        expected_runs=["cv", "bm"], replicates=[0, 1, 2], axial_grid_points=11)
    assert out.attrs["missing_runs"] == "bm/r1" and out.attrs["n_missing_runs"] == 1
    assert np.isnan(out["p_cs"].sel(run="bm", replicate=1))
    assert np.isnan(out["q"].sel(run="bm", replicate=1)).all()
    assert int(out["p_cs_n"].sel(run="bm")) == 2 and int(out["p_cs_n"].sel(run="cv")) == 3
    ratio = out["ratio_p_cs"].sel(pair="bm/cv").values
    assert np.isnan(ratio[1]) and np.isfinite(ratio[[0, 2]]).all()
    assert int(out["ratio_p_cs_n"].sel(pair="bm/cv")) == 2


def test_open_study_selects_runs_by_path_contact_and_g(tmp_path):
    paths = [make_run(tmp_path, rid, method=m, contact=c, shear_modulus=g)[0]
             for rid, m, c, g in (("a", "CV", "smooth", 2.9e10), ("b", "CV", "rough", 2.9e10),
                                  ("c", "BM", "rough", 1.46e9))]
    gather.gather(paths, tmp_path / "s.nc", tmp_path / "s.csv", axial_grid_points=11)
    ds = open_study(tmp_path / "s.nc")
    assert list(ds.sel(stress_path="CV")["run_id"].values) == ["a", "b"]
    rough_soft = ds.sel(contact="rough", shear_modulus=1.46e9)
    assert list(rough_soft["run_id"].values) == ["c"]
    assert float(rough_soft["p_cs"].squeeze()) == float(ds["p_cs"].values[2, 0])
    assert list(ds.sel(stress_path="CV", contact="rough")["run_id"].values) == ["b"]
    assert ds["p_cs_mean"].sel(stress_path="CV").sizes["run"] == 2
    assert ds["shear_modulus"].attrs["units"] == "Pa"
    with pytest.raises(KeyError):
        ds.sel(stress_path="drained")
    with pytest.raises(FileNotFoundError, match="no study file"):
        open_study(tmp_path / "none.nc")
    xr.Dataset({"x": ("t", [1.0])}).to_netcdf(tmp_path / "other.nc")
    with pytest.raises(ValueError, match="not a study file"):
        open_study(tmp_path / "other.nc")


def test_plain_xarray_selects_runs_by_path(tmp_path):
    """study.nc as written: a plain xr.open_dataset selects by stress path and by a list of
    run ids, and there is no `method` (a keyword of sel) to fall into."""
    paths = [make_run(tmp_path, rid, method=m)[0]
             for rid, m in (("a", "CV"), ("b", "BM"), ("c", "CV"))]
    gather.gather(paths, tmp_path / "s.nc", tmp_path / "s.csv", axial_grid_points=11)
    with xr.open_dataset(tmp_path / "s.nc") as ds:
        assert "method" not in ds.variables
        assert list(ds.sel(stress_path="CV")["run"].values) == ["a", "c"]
        assert list(ds.sel(run=["b", "c"])["stress_path"].values) == ["BM", "CV"]
        assert ds["stress_path"].attrs["long_name"].startswith("stress path")
    assert "stress_path" in pd.read_csv(tmp_path / "s.csv").columns


def test_a_study_file_with_the_older_method_coordinate_still_reads(tmp_path):
    """Files gathered before the rename (their path coordinate is `method`) and before mu_roll
    read the same."""
    paths = [make_run(tmp_path, rid, method=m)[0] for rid, m in (("a", "CV"), ("b", "BM"))]
    gather.gather(paths, tmp_path / "s.nc", tmp_path / "s.csv", axial_grid_points=11)
    with xr.open_dataset(tmp_path / "s.nc") as ds:
        ds = ds.load().rename_vars({"stress_path": "method"})
        ds.drop_vars("rolling_friction").to_netcdf(tmp_path / "old.nc")   # nor mu_roll
    assert list(read_study(tmp_path / "old.nc")["stress_path"].values) == ["CV", "BM"]
    old = open_study(tmp_path / "old.nc")
    assert list(old.sel(stress_path="BM")["run_id"].values) == ["b"]
    assert list(old.sel(rolling_friction=0.0)["run_id"].values) == ["a", "b"]


def test_the_rate_and_time_step_series_are_on_the_grid(tmp_path):
    """The data contract's axial_strain_rate, dt_s and particle_step_min_s (the run series'
    rate and steps) are in study.nc with their units."""
    a, cols = make_run(tmp_path, "cv")
    out = gather.gather([a], tmp_path / "s.nc", tmp_path / "s.csv", axial_grid_points=31)
    for name, units in (("axial_strain_rate", "s-1"), ("dt_s", "s"),
                        ("particle_step_min_s", "s")):
        assert out[name].dims == ("run", "replicate", "axial_strain")
        assert out[name].attrs["units"] == units
        np.testing.assert_allclose(out[name].sel(run="cv", replicate=0).values, cols[name][0])


def test_rolling_runs_get_their_own_m_and_a_pair(tmp_path):
    """A drained run without and one with rolling resistance (mu_roll 0.2) on 3 replicates:
    study.nc holds rolling_friction per run, the CSL is fitted to the run without rolling,
    M per mu_roll comes from each run's own end states, and the two runs form a
    rolling/no rolling pair; a run file written before rolling existed counts as 0."""
    paths = []
    for k, scale in enumerate((1.0, 1.1, 0.95)):
        for rid, mu in (("d", None), ("d-mr2e-1", 0.2)):
            d = tmp_path / f"{rid}{k}"
            d.mkdir()
            extra = {} if mu is None else {"rolling_friction": mu}
            path, _ = make_run(d, rid, method="drained", replicate=k, seed=100 + k, **extra)
            with xr.open_dataset(path) as ds:
                ds = ds.load()
            if mu is not None:
                ds.attrs["q_cs"] = float(ds.attrs["q_cs"]) * 1.4 * scale
            ds.to_netcdf(d / "run.nc")
            paths.append(d / "run.nc")
    out = gather.gather(paths, tmp_path / "s.nc", tmp_path / "s.csv", tmp_path / "e.csv",
                        expected_runs=["d", "d-mr2e-1"], replicates=[0, 1, 2],
                        axial_grid_points=11)
    assert list(out["rolling_friction"].values) == [0.0, 0.2]
    m0 = (out["q_cs"] / out["p_cs"]).sel(run="d").values
    m1 = (out["q_cs"] / out["p_cs"]).sel(run="d-mr2e-1").values
    assert out.attrs["csl_M"] == pytest.approx(m0.mean(), rel=1e-12)
    assert "d-mr2e-1" not in out.attrs["csl_M_runs"]
    np.testing.assert_allclose(out.attrs["rolling_levels"], [0.0, 0.2])
    np.testing.assert_allclose(out.attrs["rolling_M"], [m0.mean(), m1.mean()], rtol=1e-12)
    ci = stats.mean_ci(m1)
    assert out.attrs["rolling_M_ci_low"][1] == pytest.approx(ci["ci_low"], rel=1e-12)
    assert list(out["pair"].values) == ["d-mr2e-1/d"]
    assert str(out["pair_kind"].values[0]) == "rolling/no rolling"
    np.testing.assert_allclose(out["ratio_q_cs"].sel(pair="d-mr2e-1/d").values,
                               1.4 * np.array([1.0, 1.1, 0.95]), rtol=1e-12)
    with xr.open_dataset(tmp_path / "s.nc") as ds:      # and it survives the file
        np.testing.assert_allclose(ds.attrs["rolling_M"], out.attrs["rolling_M"])
