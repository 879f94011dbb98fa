"""The workflow side of particle crushing (demtriax.crushing): config values, the
LAMMPS variables, the crush series and the PSDs a crushing run's netCDF gets."""
import numpy as np
import pytest

from demtriax import crushing, series


from demtriax.config import fill_defaults, schema

PAPER = fill_defaults({}, schema()["properties"]["crushing"])


def crushing_section(**over):
    """A complete `crushing` section: the schema's defaults with `over`."""
    return {**PAPER, **over}


def test_defaults_are_the_papers():
    c = crushing_section()
    assert (c["weibull_modulus"], c["sigma0_Pa"], c["d0_m"], c["survival_at_sigma0"],
            c["comminution_radius_m"]) == (4.2, 7.6e8, 1.29e-3, 0.37, 5.0e-5)


def test_lammps_values():
    v = crushing.lammps_values(crushing_section(insert_strain=0.01, seed=5))
    # fines inserted every 1 % of axial strain, at whatever rate and time step the run has
    assert v["crush_insert_strain"] == 0.01 and v["crush_seed"] == 5
    assert v["crush_every"] == 100 and v["crush_rlim"] == 5.0e-5


def test_psd_by_number():
    before = np.array([1.0, 2.0, 3.0, 4.0])
    after = np.array([0.5, 0.5, 1.0, 2.0, 3.0, 4.0])
    pts, passing = crushing.psd_by_number([before, after], n_points=5)
    assert pts[0] == 0.5 and pts[-1] == 4.0
    assert passing.shape == (2, 5)
    assert passing[0, 0] == 0.0 and passing[1, 0] == pytest.approx(100 * 2 / 6)
    assert np.all(passing[:, -1] == 100.0) and np.all(np.diff(passing, axis=1) >= 0)


def test_crush_series_keeps_the_last_of_repeated_steps(tmp_path):
    f = tmp_path / "crush.txt"
    f.write_text("# step axial_strain n_particles crush_events fines_inserted pool_volume "
                 "solid_volume void_ratio n_at_limit force_capped\n"
                 "0 0 10 0 0 0 1 0.5 0 0\n100 0.1 10 2 0 1e-3 0.999 0.6 0 0\n"
                 "100 0.1 12 2 2 0 1 0.5 2 1\n")
    cs = series.read(f, required=tuple(series.CRUSH_COLUMNS))
    assert list(cs["step"]) == [0, 100] and list(cs["n_particles"]) == [10, 12]
