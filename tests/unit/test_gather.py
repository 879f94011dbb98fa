"""study.nc and cs_summary.csv from run files (demtriax.gather): the data contract."""
import os

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from demtriax import __version__, gather
from run_files import make_run

BM_COLUMNS = {"fluid_pressure_abs": "Pa", "fluid_bulk_modulus": "Pa", "bm_stored_strain": "1",
              "bm_cap_active": "1", "pore_volume": "m3"}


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
    assert ds.attrs["missing_runs"] == "gone" and ds.attrs["n_missing_runs"] == 1
    assert ds.attrs["purpose"] == "test" and ds.attrs["package_version"] == __version__
    for key in ("lammps_version", "git_commit", "creation_time", "reproducibility"):
        assert ds.attrs[key]
    grid = ds["axial_strain"].values
    np.testing.assert_allclose(grid, np.linspace(0, 0.3, 61))
    assert list(ds["method"].values) == ["CV", "CV", "drained"]
    assert list(ds["contact"].values) == ["smooth", "rough", "smooth"]
    assert ds["confining_stress"].sel(run="dr_c") == 100e3
    for name in gather.STUDY_SERIES:
        assert ds[name].dims == ("run", "axial_strain")
    for name in ds.variables:
        assert "units" in ds[name].attrs, name
    # interpolation equals the synthetic curve, NaN beyond each run's end
    q_b = ds["q"].sel(run="CV_b").values
    inside = grid <= 0.12 + 1e-12
    np.testing.assert_allclose(q_b[inside], np.interp(grid[inside], cols_b["axial_strain"],
                                                      cols_b["q"]))
    assert np.isnan(q_b[~inside]).all() and (~inside).sum() == 36
    # measures and records equal the run files'
    with xr.open_dataset(a) as ra:
        for name in ("p_cs", "cs_reached", "coordination_cs", "G_sec_initial", "q_peak"):
            assert ds[name].sel(run="CV_a") == ra.attrs[name], name
    assert int(ds["n_steps"].sel(run="CV_a")) == 300000
    assert float(ds["wall_time_s"].sel(run="CV_a")) == 12.5
    assert np.isnan(ds["sample_n_particles"].sel(run="CV_a"))       # not in this metadata
    assert list(ds["settings_digest"].values) == ["abc123"] * 3
    csv = pd.read_csv(out_csv)
    assert list(csv.columns) == gather.CS_SUMMARY_COLUMNS
    assert list(csv["run"]) == ["CV_a", "CV_b", "dr_c"]
    np.testing.assert_allclose(csv["p_cs"], ds["p_cs"].values, rtol=1e-15)
    assert (csv["window"] == 0.05).all()
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]


def test_no_extrapolation_below_the_first_strain(tmp_path):
    a, _ = make_run(tmp_path, "a")
    with xr.open_dataset(a) as ds:
        ds = ds.load()
    late = ds.isel(step=slice(10, None))  # starts at eps_a = 0.01
    late.attrs["run_id"] = "late"
    late.to_netcdf(tmp_path / "late.nc")
    out = gather.gather([tmp_path / "late.nc"], tmp_path / "s.nc", tmp_path / "s.csv",
                        axial_grid_points=31)
    q = out["q"].values[0]
    assert np.isnan(q[0]) and np.isfinite(q[1:]).all()


def test_duplicate_and_decreasing_runs_are_refused(tmp_path):
    a, _ = make_run(tmp_path, "a")
    with pytest.raises(ValueError, match="'a' appears in both"):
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
        assert ds.sizes["run"] == 0 and ds.attrs["missing_runs"] == "x,y"
    assert pd.read_csv(tmp_path / "c.csv").empty
    with pytest.raises(ValueError, match="final_strain"):
        gather.gather([], out_nc, tmp_path / "c.csv")


def test_the_bm_series(tmp_path):
    a, _ = make_run(tmp_path, "cv")
    b, cols = make_run(tmp_path, "bm", bm=True, method="BM")
    out = gather.gather([a, b], tmp_path / "s.nc", tmp_path / "s.csv", axial_grid_points=31)
    grid = out["axial_strain"].values
    for name, units in BM_COLUMNS.items():
        assert out[name].dims == ("run", "axial_strain") and out[name].attrs["units"] == units
        np.testing.assert_allclose(out[name].sel(run="bm").values,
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
    assert out["psd_passing"].dims == ("run", "psd_stage", "psd_point")
    np.testing.assert_array_equal(out["psd_passing"].sel(run="a").values[1], [10, 60, 100])
    assert np.isnan(out["psd_passing"].sel(run="b")).all()
    assert out["psd_diameter"].attrs["units"] == "m"
    ds = ds.drop_vars("psd_stage_strain")
    ds.to_netcdf(tmp_path / "a3.nc")
    with pytest.raises(ValueError, match=r"a3\.nc: PSD variables incomplete.*psd_stage_strain"):
        gather.gather([tmp_path / "a3.nc"], tmp_path / "t.nc", tmp_path / "t.csv")
