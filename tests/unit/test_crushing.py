"""The workflow side of particle crushing (demtriax.physics.crushing): config values, the
LAMMPS variables, the crush series and the PSDs a crushing run's netCDF gets."""
import numpy as np
import pytest

from demtriax.data import series
from demtriax.physics import crushing
from demtriax.plan.config import fill_defaults, schema

PAPER = fill_defaults({}, schema()["properties"]["crushing"])


def crushing_section(**over):
    """A complete `crushing` section: the schema's defaults with `over`."""
    return {**PAPER, **over}


def test_defaults_are_the_papers():
    c = crushing_section()
    assert (c["weibull_modulus"], c["sigma0_Pa"], c["d0_m"], c["survival_at_sigma0"],
            c["comminution_radius_m"]) == (4.2, 7.6e8, 1.29e-3, 0.37, 5.0e-5)
    # the Aio sand line of the authors' code family (the paper gives no a and b)
    assert (c["survival_slope"], c["survival_intercept"]) == (-0.5882, 1.0)


def test_lammps_values():
    v = crushing.lammps_values(crushing_section(insert_strain=0.01, seed=5))
    # fines inserted every 1 % of axial strain, at whatever rate and time step the run has
    assert v["crush_insert_strain"] == 0.01 and v["crush_seed"] == 5
    assert v["crush_every"] == 100 and v["crush_rlim"] == 5.0e-5
    # the default: the Aio sand line and the paper's max-force criterion
    assert (v["crush_line_a"], v["crush_line_b"]) == (-0.5882, 1.0)
    assert v["crush_criterion"] == "max_force"
    # the earlier line by name; Christensen's constants
    old = crushing.lammps_values(crushing_section(survival_slope="weibull_fit",
                                                  survival_intercept="weibull_fit",
                                                  criterion="christensen",
                                                  christensen_chi=10.0))
    assert (old["crush_line_a"], old["crush_line_b"]) == pytest.approx((-1.29919, 1.66919),
                                                                        abs=1e-5)
    assert old["crush_criterion"] == "christensen" and old["crush_chi"] == 10.0
    assert old["crush_alpha"] == 0.001


def test_the_survival_line_is_both_numbers_or_both_weibull_fit():
    import copy

    from demtriax.plan import study
    from demtriax.plan.config import ConfigError

    import tiny_study
    cfg = tiny_study.config("crush", 1, {"crushing": {"method": "CV", "contact": "smooth",
                                                      "shear_modulus": 1e8}})
    cfg = copy.deepcopy(cfg)
    cfg["crushing"] = {"survival_slope": "weibull_fit"}
    with pytest.raises(ConfigError, match="crushing.survival_slope, crushing.survival_intercept"):
        study.load_config(cfg)
    cfg["crushing"] = {"survival_slope": 0.5}
    with pytest.raises(ConfigError, match="survival_slope"):
        study.load_config(cfg)
    cfg["crushing"] = {"survival_slope": "weibull_fit", "survival_intercept": "weibull_fit"}
    assert study.load_config(cfg)["crushing"]["survival_intercept"] == "weibull_fit"


def test_psd_by_mass():
    before = np.array([1.0, 2.0])
    pts, by_number, by_mass = crushing.psd_stages([before], n_points=3)
    assert list(pts) == pytest.approx([1.0, 2 ** 0.5, 2.0])
    assert list(by_number[0]) == [50.0, 50.0, 100.0]
    assert by_mass[0, 0] == pytest.approx(100.0 / 9.0) and by_mass[0, -1] == 100.0


def test_events_are_read_and_cleaned_after_a_checkpoint(tmp_path):
    f = tmp_path / crushing.EVENTS_FILE
    f.write_text("# step axial_strain id diameter_before diameter_after criterion_value "
                 "volume_to_pool\n"
                 "100 0.01 5 1e-3 9e-4 1.2 1e-11\n100 0.01 7 8e-4 7e-4 1.01 2e-11\n"
                 "300 0.03 5 9e-4 8e-4 1.5 3e-11\n")
    ev = crushing.read_events(f)
    assert list(ev["id"]) == [5, 7, 5] and ev["criterion_value"][2] == 1.5
    crushing.clean_events(f, up_to_step=200)
    ev = crushing.read_events(f)
    assert list(ev["step"]) == [100, 100]          # both events of step 100 stay
    f.write_text("# only the header\n")
    assert crushing.read_events(f)["step"].size == 0


def test_crush_summary_counts_and_conservation():
    from demtriax.data.runfile import crush_summary

    cs = {"axial_strain": np.array([0.0, 0.1, 0.2]), "n_particles": np.array([100, 150, 200]),
          "fines_inserted": np.array([0, 40, 80]),
          "solid_volume": np.array([1.0, 0.9, 0.95]), "pool_volume": np.array([0.0, 0.1, 0.05])}
    events = {"step": np.array([1, 2, 3, 4])}
    out = crush_summary(cs, events)
    assert out["crush_events_total"] == 4 and out["crush_fines_total"] == 80
    assert out["crush_n_ratio_15pct"] == pytest.approx(1.75)
    assert out["crush_n_ratio_end"] == 2.0
    assert out["crush_solid_volume_error"] == pytest.approx(0.0, abs=1e-15)
    cs["pool_volume"] = np.array([0.0, 0.1, 0.0])           # 5 % of the solid lost
    assert crush_summary(cs, events)["crush_solid_volume_error"] == pytest.approx(0.05)
    short = {k: v[:2] for k, v in cs.items()}
    assert np.isnan(crush_summary(short, events)["crush_n_ratio_15pct"])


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
