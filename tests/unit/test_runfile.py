"""A run's netCDF file (demtriax.data.runfile): series, metadata and measures."""
import json
import os

import numpy as np
import pytest
import xarray as xr

from demtriax.core import files
from demtriax.data import runfile
from demtriax.data.critical_state import critical_state
from demtriax.physics.timestep import inertial_number

from run_files import frame, make_run, metadata, write_series


def test_metadata_is_checked(tmp_path):
    meta = metadata()
    del meta["density"]
    path = tmp_path / "m.json"
    path.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=r"m\.json.*density"):
        runfile.read_metadata(path)
    path.write_text(json.dumps(metadata(method="XX")))
    with pytest.raises(ValueError, match="'method' must be one of CV, BM, drained, constant_p"):
        runfile.read_metadata(path)
    path.write_text(json.dumps(metadata(contact="velvet")))
    with pytest.raises(ValueError, match="'contact' must be one of smooth, rough"):
        runfile.read_metadata(path)
    path.write_text(json.dumps(metadata(seed="x")))
    with pytest.raises(ValueError, match="'seed' must be a number"):
        runfile.read_metadata(path)


def test_write_run_round_trip(tmp_path):
    out, cols = make_run(tmp_path)
    assert sorted(os.listdir(tmp_path)) == ["r1.json", "r1.nc", "r1.txt"]  # no temp files left
    with xr.open_dataset(out, engine="netcdf4") as ds:
        ds = ds.load()
    assert ds.sizes["step"] == len(cols["step"])
    for name, values in cols.items():
        np.testing.assert_array_equal(ds[name].values, values, err_msg=name)
    for name in ds.variables:
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"], name
    assert ds["p_eff"].attrs["units"] == "Pa" and ds["overlap_max"].attrs["units"] == "1"
    np.testing.assert_allclose(ds["inertial_number"].values,
                               inertial_number(0.1, 2.5e-4, 2650.0, cols["p_eff"]), rtol=1e-15)
    for key, value in metadata().items():
        assert ds.attrs[key] == value, key
    cs = critical_state(cols["axial_strain"], cols["p_eff"], cols["q"], cols["void_ratio"],
                        window=0.05, rate_tol=0.05, e_tol=0.005)
    for key in ("p_cs", "q_cs", "M_cs", "e_cs"):
        assert ds.attrs[key] == pytest.approx(cs[key], rel=1e-12)
    assert ds.attrs["cs_reached"] == 1 and ds.attrs["cs_status"] == "ok"
    # the micro-scale means are over the critical-state window
    win = cols["axial_strain"] >= ds.attrs["cs_strain_start"] - 1e-12
    assert ds.attrs["coordination_cs"] == pytest.approx(cols["coordination"][win].mean())
    g = (cols["q"][1] - cols["q"][0]) / (cols["shear_strain"][1] - cols["shear_strain"][0]) / 3
    assert ds.attrs["G_sec_initial"] == pytest.approx(g, rel=1e-12)
    assert ds.attrs["inertial_number_max"] == pytest.approx(
        inertial_number(0.1, 2.5e-4, 2650.0, cols["p_eff"].min()), rel=1e-12)


def test_short_series_records_why_there_is_no_critical_state(tmp_path):
    out, _ = make_run(tmp_path, "short", final=0.02)
    with xr.open_dataset(out) as ds:
        assert ds.attrs["cs_reached"] == 0 and np.isnan(ds.attrs["p_cs"])
        assert "shorter than the critical-state window" in ds.attrs["cs_status"]


def test_a_failed_write_leaves_no_output(tmp_path):
    s = tmp_path / "s.txt"
    write_series(s, frame())
    m = tmp_path / "m.json"
    m.write_text(json.dumps(metadata(d50=-1.0)))
    with pytest.raises(ValueError, match="d50"):
        runfile.write_run(s, m, tmp_path / "out.nc", 0.05, 0.05, 0.005)
    assert sorted(os.listdir(tmp_path)) == ["m.json", "s.txt"]


def test_a_column_outside_the_contract_is_refused(tmp_path):
    cols = frame()
    cols["my_extra"] = np.arange(len(cols["step"])) * 0.5
    write_series(tmp_path / "s.txt", cols)
    (tmp_path / "m.json").write_text(json.dumps(metadata()))
    with pytest.raises(ValueError, match="my_extra.*not in the series contract"):
        runfile.write_run(tmp_path / "s.txt", tmp_path / "m.json", tmp_path / "o.nc",
                          0.05, 0.05, 0.005)


def test_atomic_output_removes_the_temporary_file_on_error(tmp_path):
    with pytest.raises(RuntimeError):
        with files.atomic_output(tmp_path / "x.nc") as tmp:
            tmp.write_text("partial")
            raise RuntimeError("boom")
    assert os.listdir(tmp_path) == []


def test_a_truncated_run_file_names_its_run_and_how_to_redo_it(tmp_path):
    out, _ = make_run(tmp_path)
    run_dir = tmp_path / "runs" / "cv-smooth-G2.9e10"
    run_dir.mkdir(parents=True)
    bad = run_dir / "r1.nc"
    data = out.read_bytes()
    bad.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError) as err:
        runfile.load_run(bad)
    text = str(err.value)
    assert "run cv-smooth-G2.9e10, replicate 1" in text
    assert f"rm {bad}" in text and "run the same study command again" in text
