import json
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from demtriax import __version__
from demtriax import netcdf_io as nio
from demtriax.critical_state import critical_state
from demtriax.timestep import inertial_number

COLUMNS = nio.REQUIRED_COLUMNS


def synthetic_frame(final=0.3, n=301, p0=300e3, extra=True):
    ea = np.linspace(0.0, final, n)
    decay = np.exp(-ea / 0.02)
    p = 150e3 + (p0 - 150e3) * decay
    q = 180e3 * (1 - decay)
    df = pd.DataFrame({
        "step": np.arange(n, dtype=np.int64) * 1000,
        "time_s": ea / 0.1,
        "axial_strain": ea,
        "vol_strain": np.zeros(n),
        "shear_strain": ea,
        "sxx": p - q / 3, "syy": p - q / 3, "szz": p + 2 * q / 3,
        "p_eff": p, "q": q,
        "excess_pore_pressure": p0 - p + q / 3,
        "void_ratio": 0.6 + 0.0 * ea,
        "volume": np.full(n, 1e-6),
        "servo_error": np.full(n, 1e-4),
        "coordination": 4.5 - decay,
        "mech_coordination": 4.7 - decay,
        "fabric_dev": 0.1 * (1 - decay),
        "overlap_mean": np.full(n, 1e-3),
        "overlap_max": np.full(n, 1e-2),
        "rattler_fraction": np.full(n, 0.05),
        "n_contacts": np.full(n, 20000, dtype=np.int64),
        "n_particles": np.full(n, 10000, dtype=np.int64),
        "ke": np.full(n, 1e-9),
    })
    if extra:
        df["my_extra"] = np.arange(n) * 0.5
    return df


def write_series(path, df):
    with open(path, "w") as f:
        f.write("# " + " ".join(df.columns) + "\n")
        for row in df.itertuples(index=False):
            f.write(" ".join(repr(v) if isinstance(v, float) else str(v) for v in row) + "\n")


def metadata(run_id="r1", final=0.3, **over):
    meta = {
        "run_id": run_id, "method": "CV", "contact": "smooth",
        "shear_modulus": 29e9, "confining_stress": 300e3, "crushing": 0,
        "strain_rate": 0.1, "d50": 2.5e-4, "density": 2650.0,
        "timestep_s": 1e-8, "n_steps": 300000, "wall_time_s": 12.5, "seed": 7,
        "settings_digest": "abc123", "lammps_version": "22 Jul 2025",
        "package_version": "0.1.0", "git_commit": "deadbeef", "study": "unit",
        "final_strain": final,
    }
    meta.update(over)
    return meta


def make_run(tmp_path, run_id="r1", final=0.3, run_final=None, **meta_over):
    run_final = final if run_final is None else run_final
    df = synthetic_frame(final=run_final)
    s = tmp_path / f"{run_id}.txt"
    m = tmp_path / f"{run_id}.json"
    out = tmp_path / f"{run_id}.nc"
    write_series(s, df)
    m.write_text(json.dumps(metadata(run_id, final, **meta_over)))
    nio.write_run(s, m, out)
    return out, df


# --------------------------------------------------------------------------- #
def test_read_series_keeps_extra_columns(tmp_path):
    df = synthetic_frame()
    write_series(tmp_path / "s.txt", df)
    got = nio.read_series(tmp_path / "s.txt")
    assert list(got.columns) == list(df.columns)
    np.testing.assert_allclose(got["p_eff"], df["p_eff"], rtol=1e-15)
    assert got["step"].dtype == np.int64


def test_read_series_missing_column_names_file_and_column(tmp_path):
    df = synthetic_frame(extra=False).drop(columns=["mech_coordination"])
    path = tmp_path / "bad.txt"
    write_series(path, df)
    with pytest.raises(ValueError, match=r"bad\.txt.*mech_coordination"):
        nio.read_series(path)


def test_read_series_nan_and_bad_values(tmp_path):
    df = synthetic_frame(extra=False, n=5)
    path = tmp_path / "s.txt"
    write_series(path, df)
    text = path.read_text().splitlines()
    fields = text[2].split()
    fields[COLUMNS.index("fabric_dev")] = "-nan"
    text[2] = " ".join(fields)
    path.write_text("\n".join(text) + "\n")
    got = nio.read_series(path)
    assert np.isnan(got["fabric_dev"].iloc[1])
    fields[COLUMNS.index("ke")] = "oops"
    text[2] = " ".join(fields)
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(ValueError, match="'ke'.*oops"):
        nio.read_series(path)


def test_read_series_ragged_row(tmp_path):
    path = tmp_path / "s.txt"
    write_series(path, synthetic_frame(extra=False, n=4))
    with open(path, "a") as f:
        f.write("1 2 3\n")
    with pytest.raises(ValueError, match=r"s\.txt:6: 3 fields"):
        nio.read_series(path)


def test_metadata_missing_field(tmp_path):
    meta = metadata()
    del meta["density"]
    path = tmp_path / "m.json"
    path.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=r"m\.json.*density"):
        nio.read_metadata(path)
    path.write_text(json.dumps(metadata(method="XX")))
    with pytest.raises(ValueError, match="method"):
        nio.read_metadata(path)


def test_write_run_round_trip(tmp_path):
    out, df = make_run(tmp_path)
    assert sorted(os.listdir(tmp_path)) == ["r1.json", "r1.nc", "r1.txt"]  # no temp files left
    with xr.open_dataset(out, engine="netcdf4") as ds:
        ds = ds.load()
    assert ds.sizes["step"] == len(df)
    np.testing.assert_array_equal(ds["step"].values, df["step"].values)
    np.testing.assert_array_equal(ds["axial_strain"].values, df["axial_strain"].values)
    for name in df.columns:
        np.testing.assert_array_equal(ds[name].values, df[name].values, err_msg=name)
    for name in ds.variables:
        assert "units" in ds[name].attrs and "long_name" in ds[name].attrs, name
    assert ds["p_eff"].attrs["units"] == "Pa"
    assert ds["overlap_max"].attrs["units"] == "1 (divided by mean radius)"
    assert ds["my_extra"].attrs["units"] == "unknown"
    expected_i = 0.1 * 2.5e-4 * np.sqrt(2650.0 / df["p_eff"].values)
    np.testing.assert_allclose(ds["inertial_number"].values, expected_i, rtol=1e-12)
    np.testing.assert_allclose(
        ds["inertial_number"].values,
        inertial_number(0.1, 2.5e-4, 2650.0, df["p_eff"].values), rtol=1e-15)
    # metadata and critical state as global attributes
    meta = metadata()
    for key, value in meta.items():
        assert ds.attrs[key] == value, key
    cs = critical_state(df["axial_strain"], df["p_eff"], df["q"], df["void_ratio"])
    for key in ("p_cs", "q_cs", "M_cs", "e_cs"):
        assert ds.attrs[key] == pytest.approx(cs[key], rel=1e-12)
    assert ds.attrs["cs_reached"] == 1 and cs["cs_reached"]
    assert ds.attrs["cs_status"] == "ok"


def test_write_run_short_series_records_status(tmp_path):
    with pytest.warns(UserWarning, match="critical state not determined"):
        out, _ = make_run(tmp_path, "iso", final=0.02, method="isotropic")
    with xr.open_dataset(out) as ds:
        assert ds.attrs["cs_reached"] == 0
        assert np.isnan(ds.attrs["p_cs"])
        assert "shorter than the critical-state window" in ds.attrs["cs_status"]


def test_write_run_failure_leaves_no_output(tmp_path):
    df = synthetic_frame(extra=False)
    s = tmp_path / "s.txt"
    write_series(s, df)
    m = tmp_path / "m.json"
    m.write_text(json.dumps(metadata(d50=-1.0)))
    with pytest.raises(ValueError, match="d50"):
        nio.write_run(s, m, tmp_path / "out.nc")
    assert sorted(os.listdir(tmp_path)) == ["m.json", "s.txt"]


def test_atomic_output_removes_temp_on_error(tmp_path):
    target = tmp_path / "x.nc"
    with pytest.raises(RuntimeError):
        with nio.atomic_output(target) as tmp:
            tmp.write_text("partial")
            raise RuntimeError("boom")
    assert os.listdir(tmp_path) == []


# --------------------------------------------------------------------------- #
def test_gather(tmp_path):
    a, df_a = make_run(tmp_path, "CV_a", final=0.3)
    b, df_b = make_run(tmp_path, "CV_b", final=0.3, run_final=0.12, contact="rough")
    c, df_c = make_run(tmp_path, "dr_c", final=0.3, run_final=0.2, method="drained",
                       confining_stress=100e3)
    out_nc, out_csv = tmp_path / "study.nc", tmp_path / "cs_summary.csv"
    nio.gather([b, a, c], out_nc, out_csv, axial_grid_points=61,
               expected_runs=["CV_a", "CV_b", "gone", "dr_c"], study_attrs={"purpose": "test"})

    with xr.open_dataset(out_nc, engine="netcdf4") as ds:
        ds = ds.load()
    assert list(ds["run"].values) == ["CV_a", "CV_b", "dr_c"]  # expected order
    assert ds["run"].dtype.kind == "U"
    assert ds.attrs["missing_runs"] == "gone"
    assert ds.attrs["n_missing_runs"] == 1
    assert ds.attrs["purpose"] == "test"
    assert ds.attrs["package_version"] == __version__
    for key in ("lammps_version", "git_commit", "creation_time"):
        assert ds.attrs[key]
    grid = ds["axial_strain"].values
    np.testing.assert_allclose(grid, np.linspace(0, 0.3, 61))
    assert list(ds["method"].values) == ["CV", "CV", "drained"]
    assert list(ds["contact"].values) == ["smooth", "rough", "smooth"]
    assert ds["confining_stress"].sel(run="dr_c") == 100e3
    assert ds["shear_modulus"].attrs["units"] == "Pa"
    for name in nio.STUDY_VARIABLES:
        assert ds[name].dims == ("run", "axial_strain")
        assert "units" in ds[name].attrs
    for name in ds.variables:
        assert "units" in ds[name].attrs, name

    # interpolation equals the synthetic curve, NaN beyond each run's end
    q_b = ds["q"].sel(run="CV_b").values
    inside = grid <= 0.12 + 1e-12
    np.testing.assert_allclose(q_b[inside], np.interp(grid[inside], df_b["axial_strain"], df_b["q"]))
    assert np.isnan(q_b[~inside]).all() and (~inside).sum() == 36
    p_c = ds["p_eff"].sel(run="dr_c").values
    assert np.isnan(p_c[grid > 0.2 + 1e-12]).all()
    assert np.isfinite(p_c[grid <= 0.2]).all()
    assert np.isfinite(ds["q"].sel(run="CV_a").values).all()

    # summaries equal the per-run files
    with xr.open_dataset(a) as ra:
        assert ds["p_cs"].sel(run="CV_a") == ra.attrs["p_cs"]
        assert ds["cs_reached"].sel(run="CV_a") == ra.attrs["cs_reached"]
    assert int(ds["n_steps"].sel(run="CV_a")) == 300000
    assert float(ds["wall_time_s"].sel(run="CV_a")) == 12.5

    csv = pd.read_csv(out_csv)
    assert list(csv.columns) == nio.CS_SUMMARY_COLUMNS
    assert list(csv["run"]) == ["CV_a", "CV_b", "dr_c"]
    np.testing.assert_allclose(csv["p_cs"], ds["p_cs"].values, rtol=1e-15)
    np.testing.assert_allclose(csv["M_cs"], ds["M_cs"].values, rtol=1e-15)
    assert list(csv["cs_reached"]) == list(ds["cs_reached"].values)
    assert (csv["window"] == 0.05).all()
    assert list(csv["method"]) == ["CV", "CV", "drained"]
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]


def test_gather_no_extrapolation_below_first_strain(tmp_path):
    a, _ = make_run(tmp_path, "a")
    with xr.open_dataset(a) as ds:
        ds = ds.load()
    late = ds.isel(step=slice(10, None))  # starts at eps_a = 0.01
    late.attrs["run_id"] = "late"
    late.to_netcdf(tmp_path / "late.nc")
    out = nio.gather([tmp_path / "late.nc"], tmp_path / "s.nc", tmp_path / "s.csv",
                     axial_grid_points=31)
    q = out["q"].values[0]
    assert np.isnan(q[0]) and np.isfinite(q[1:]).all()


def test_gather_duplicate_and_decreasing(tmp_path):
    a, _ = make_run(tmp_path, "a")
    with pytest.raises(ValueError, match="'a' appears in both"):
        nio.gather([a, a], tmp_path / "s.nc", tmp_path / "s.csv")
    with xr.open_dataset(a) as ds:
        ds = ds.load()
    ds = ds.assign_coords(axial_strain=("step", ds["axial_strain"].values[::-1]))
    ds.to_netcdf(tmp_path / "rev.nc")
    with pytest.raises(ValueError, match=r"rev\.nc.*decreases"):
        nio.gather([tmp_path / "rev.nc"], tmp_path / "s.nc", tmp_path / "s.csv")
    assert not (tmp_path / "s.nc").exists() and not (tmp_path / "s.csv").exists()


def test_gather_no_runs(tmp_path):
    out_nc = tmp_path / "study.nc"
    nio.gather([], out_nc, tmp_path / "c.csv", axial_grid_points=11,
               expected_runs=["x", "y"], final_strain=0.3)
    with xr.open_dataset(out_nc) as ds:
        assert ds.sizes["run"] == 0
        assert ds.attrs["missing_runs"] == "x,y"
    assert pd.read_csv(tmp_path / "c.csv").empty
    with pytest.raises(ValueError, match="final_strain"):
        nio.gather([], out_nc, tmp_path / "c.csv")


def test_cli_run_and_gather(tmp_path):
    df = synthetic_frame(extra=False, n=101)
    write_series(tmp_path / "s.txt", df)
    (tmp_path / "m.json").write_text(json.dumps(metadata("cli")))
    env = dict(os.environ)
    workflow = os.path.join(os.path.dirname(__file__), "..", "..", "workflow")
    env["PYTHONPATH"] = os.path.abspath(workflow) + os.pathsep + env.get("PYTHONPATH", "")
    run = [sys.executable, "-m", "demtriax.netcdf_io"]
    subprocess.run(run + ["run", "s.txt", "m.json", "cli.nc"], cwd=tmp_path, env=env, check=True,
                   capture_output=True)
    subprocess.run(run + ["gather", "--out", "study.nc", "--csv", "cs.csv",
                          "--expected", "cli", "other", "--", "cli.nc"],
                   cwd=tmp_path, env=env, check=True, capture_output=True)
    with xr.open_dataset(tmp_path / "study.nc") as ds:
        assert list(ds["run"].values) == ["cli"]
        assert ds.attrs["missing_runs"] == "other"
    # a run file swallowed by --expected is refused, not recorded as a missing run
    bad = subprocess.run(run + ["gather", "--out", "s2.nc", "--csv", "s2.csv",
                                "--expected", "cli", "cli.nc"],
                         cwd=tmp_path, env=env, capture_output=True, text=True)
    assert bad.returncode == 2 and "--expected took file name(s) cli.nc" in bad.stderr
    assert not (tmp_path / "s2.nc").exists()


# --------------------------------------------------------------------------- #
# optional series, per-run statistics and the CSL attributes of gather
# --------------------------------------------------------------------------- #
BM_COLUMNS = {"fluid_pressure_abs": "Pa", "fluid_bulk_modulus": "Pa", "bm_stored_strain": "1",
              "bm_cap_active": "1", "pore_volume": "m3"}


def test_gather_optional_bm_series(tmp_path):
    a, _ = make_run(tmp_path, "cv")
    df = synthetic_frame(extra=False)
    n = len(df)
    df["fluid_pressure_abs"] = np.linspace(1e5, 2.5e4, n)
    df["fluid_bulk_modulus"] = 1.0 / (1 / 2.2e9 + 0.05 / df["fluid_pressure_abs"])
    df["bm_stored_strain"] = np.full(n, 1e-6)
    df["bm_cap_active"] = (np.arange(n) % 2).astype(float)
    df["pore_volume"] = np.full(n, 3.8e-8)
    write_series(tmp_path / "bm.txt", df)
    (tmp_path / "bm.json").write_text(json.dumps(metadata("bm", method="BM")))
    nio.write_run(tmp_path / "bm.txt", tmp_path / "bm.json", tmp_path / "bm.nc")
    out = nio.gather([a, tmp_path / "bm.nc"], tmp_path / "s.nc", tmp_path / "s.csv",
                     axial_grid_points=31)
    for name, units in BM_COLUMNS.items():
        assert name in nio.OPTIONAL_STUDY_VARIABLES
        assert out[name].dims == ("run", "axial_strain")
        assert out[name].attrs["units"] == units
        assert np.isnan(out[name].sel(run="cv")).all()
        grid = out["axial_strain"].values
        np.testing.assert_allclose(out[name].sel(run="bm").values,
                                   np.interp(grid, df["axial_strain"], df[name]), rtol=1e-12)
    # every run without them: the variables are there, all NaN
    only = nio.gather([a], tmp_path / "o.nc", tmp_path / "o.csv", axial_grid_points=11)
    assert all(np.isnan(only[name]).all() for name in BM_COLUMNS)


def test_gather_per_run_statistics_and_sample(tmp_path):
    a, df = make_run(tmp_path, "a", n_particles=10000, d_min=1e-4, d_max=1e-3)
    b, _ = make_run(tmp_path, "b")   # metadata without the sample's N and sizes
    out = nio.gather([a, b], tmp_path / "s.nc", tmp_path / "s.csv", axial_grid_points=31)
    ra = out.sel(run="a")
    assert int(ra["sample_n_particles"]) == 10000 and float(ra["sample_d_min"]) == 1e-4
    assert np.isnan(out["sample_n_particles"].sel(run="b"))
    assert float(ra["sample_d50"]) == 2.5e-4 and float(ra["strain_rate"]) == 0.1
    with xr.open_dataset(a) as run:
        start = run.attrs["cs_strain_start"]
    win = df["axial_strain"] >= start
    for name in ("coordination", "mech_coordination", "fabric_dev", "overlap_mean", "overlap_max",
                 "vol_strain"):
        assert float(ra[f"{name}_cs"]) == pytest.approx(df.loc[win, name].mean(), rel=1e-12)
    assert float(ra["fabric_dev_peak"]) == pytest.approx(df["fabric_dev"].max(), rel=1e-12)
    assert float(ra["overlap_max_peak"]) == pytest.approx(1e-2)
    g = (df["q"][1] - df["q"][0]) / (df["shear_strain"][1] - df["shear_strain"][0]) / 3
    assert float(ra["G_sec_initial"]) == pytest.approx(g, rel=1e-12)
    assert float(ra["G_sec_initial_strain"]) == pytest.approx(df["shear_strain"][1])
    assert float(ra["series_strain_step"]) == pytest.approx(0.001, rel=1e-9)
    assert float(ra["inertial_number_max"]) == pytest.approx(
        inertial_number(0.1, 2.5e-4, 2650.0, df["p_eff"].min()), rel=1e-12)
    for name in ("coordination_cs", "G_sec_initial", "sample_d_max", "series_strain_step"):
        assert out[name].attrs["units"], name


def test_gather_writes_the_csl_fit(tmp_path):
    paths = []
    for rid, method, p0 in (("d1", "drained", 1e5), ("d2", "drained", 3e5), ("c1", "CV", 2e5)):
        paths.append(make_run(tmp_path, rid, method=method, confining_stress=p0)[0])
    out = nio.gather(paths, tmp_path / "s.nc", tmp_path / "s.csv", axial_grid_points=31)
    for key in ("csl_M", "csl_M_ci_low", "csl_M_ci_high", "csl_lambda", "csl_Gamma",
                "csl_status", "csl_M_runs", "csl_e_runs"):
        assert key in out.attrs, key
    assert out.attrs["csl_M"] == pytest.approx(float(out["M_cs"].mean()), rel=1e-12)
    with xr.open_dataset(tmp_path / "s.nc") as ds:
        assert ds.attrs["csl_M"] == out.attrs["csl_M"]


def test_gather_psd_variables(tmp_path):
    a, _ = make_run(tmp_path, "a")
    b, _ = make_run(tmp_path, "b")
    with xr.open_dataset(a) as ds:
        ds = ds.load()
    ds["psd_diameter"] = ("psd_point", np.array([1e-4, 5e-4, 1e-3]))
    ds["psd_passing"] = (("psd_stage", "psd_point"), np.array([[0, 40, 100], [10, 60, 100.0]]))
    ds["psd_stage_strain"] = ("psd_stage", np.array([0.0, 0.15]))
    ds.to_netcdf(tmp_path / "a2.nc")
    out = nio.gather([tmp_path / "a2.nc", b], tmp_path / "s.nc", tmp_path / "s.csv",
                     axial_grid_points=11)
    assert out["psd_passing"].dims == ("run", "psd_stage", "psd_point")
    np.testing.assert_array_equal(out["psd_passing"].sel(run="a").values[1], [10, 60, 100])
    assert np.isnan(out["psd_passing"].sel(run="b")).all()
    assert out["psd_diameter"].attrs["units"] == "m"
    ds = ds.drop_vars("psd_stage_strain")
    ds.to_netcdf(tmp_path / "a3.nc")
    with pytest.raises(ValueError, match=r"a3\.nc: PSD variables incomplete.*psd_stage_strain"):
        nio.gather([tmp_path / "a3.nc"], tmp_path / "t.nc", tmp_path / "t.csv")
