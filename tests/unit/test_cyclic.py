"""Cyclic undrained runs in the plan and the data layer: the run table of runs.cyclic, its
errors, fix triax's words, the cost model, the measures and the CRR (demtriax.data.cyclic)."""
import math

import numpy as np
import pytest

from demtriax.data import cyclic
from demtriax.plan import cost, registry, study
from demtriax.plan.config import ConfigError

import tiny_study


def cfg_with(**cyc):
    base = {"methods": ["CV", "BM"], "contacts": ["smooth"], "shear_moduli": [1.0e8],
            "csr": [0.1, 0.2], "saturations": [1.0, 0.95]}
    return tiny_study.config("cyc", 3, {"cyclic": {**base, **cyc}})


def test_run_table_spells_csr_and_saturation():
    runs = study.run_table(study.load_config(cfg_with()))
    assert sorted(runs) == sorted(
        ["cyc-cv-smooth-G1e8-csr0.1", "cyc-cv-smooth-G1e8-csr0.2",
         *(f"cyc-bm-smooth-G1e8-sr{sr}-csr{c}" for sr in ("1", "0.95") for c in ("0.1", "0.2"))])
    run = runs["cyc-bm-smooth-G1e8-sr0.95-csr0.2"]
    assert run["cyclic"]["q_cyc"] == pytest.approx(2 * 0.2 * 1.0e5)
    assert run["cyclic"]["saturation"] == 0.95 and run["method"] == "BM"
    assert runs["cyc-cv-smooth-G1e8-csr0.1"]["cyclic"]["saturation"] is None
    assert run["preparation"] == "smooth-G1e8"


def test_cyclic_runs_take_the_studys_rolling_resistance():
    cfg = cfg_with(methods=["CV"], saturations=None)
    cfg["material"]["rolling"] = {"friction": 0.1}
    runs = study.run_table(study.load_config(cfg))
    assert sorted(runs) == ["cyc-cv-smooth-G1e8-csr0.1-mr1e-1", "cyc-cv-smooth-G1e8-csr0.2-mr1e-1"]
    assert all(r["rolling_friction"] == 0.1 for r in runs.values())


def test_a_sets_own_preparation_friction_is_its_own_preparation():
    cfg = study.load_config(cfg_with(methods=["CV"], saturations=None, friction_prep=0.3))
    runs = study.run_table(cfg)
    assert sorted(runs) == ["cyc-cv-smooth-G1e8-csr0.1-mp0.3", "cyc-cv-smooth-G1e8-csr0.2-mp0.3"]
    preps = study.preparations(cfg)
    assert preps == {"smooth-G1e8-mp0.3": {"contact": "smooth", "shear_modulus": 1.0e8,
                                           "stress": 1.0e5, "friction": 0.3}}


@pytest.mark.parametrize("cyc, message", [
    ({"waveform": "sine"}, "runs.cyclic.period: None with waveform sine"),
    ({"period": 0.1}, "runs.cyclic.period: 0.1 with waveform triangle"),
    ({"methods": ["CV"]}, "runs.cyclic.saturations: only BM runs"),
    ({"max_strain": 0.02}, "runs.cyclic.max_strain: 0.02 would end a run"),
    ({"csr": [0.0]}, "runs.cyclic.csr"),
    ({"waveform": "square"}, "runs.cyclic.waveform"),
    ({"stop_when": "first"}, "runs.cyclic.stop_when"),
])
def test_bad_cyclic_settings_name_the_field(cyc, message):
    with pytest.raises(ConfigError) as err:
        study.load_config(cfg_with(**cyc))
    assert message in str(err.value)


def test_fix_triax_words_of_a_cyclic_run():
    cfg = study.load_config(cfg_with(waveform="sine", period=0.05, dilatancy=0.2))
    runs = study.run_table(cfg)
    scene = {"strain_rate": 20.0, "timestep": 1e-7, "r_min": 2e-4, "d50": 5e-4,
             "timestep_max": 1e-6}
    words = registry.triax_words(runs["cyc-cv-smooth-G1e8-csr0.2"], cfg, scene)
    at = words.index("cyclic")
    assert words[at:at + 8] == ["cyclic", repr(4.0e4), "waveform", "sine", repr(0.05),
                                "liquefaction", repr(0.05), repr(0.95)]
    bm = registry.triax_words(runs["cyc-bm-smooth-G1e8-sr0.95-csr0.2"], cfg, scene)
    assert "final" not in bm and bm[bm.index("sr") + 1] == repr(0.95)
    assert bm[bm.index("dilatancy") + 1] == repr(0.2)
    none = study.load_config(cfg_with())
    bm = registry.triax_words(study.run_table(none)["cyc-bm-smooth-G1e8-sr1-csr0.1"], none, scene)
    assert bm[bm.index("dilatancy") + 1] == "inf"
    mono = tiny_study.config("m", 3, {"undrained": {"methods": ["CV"], "contacts": ["smooth"],
                                                    "shear_moduli": [1.0e8]}})
    mono = study.load_config(mono)
    assert "cyclic" not in registry.triax_words(study.run_table(mono)["cv-smooth-G1e8"], mono,
                                                scene)


def test_cost_model_predicts_cyclic_runs():
    cfg = study.load_config(cfg_with(n_max=10))
    runs = study.run_table(cfg)
    lo, hi = (cost.predict_run(cfg, runs[f"cyc-cv-smooth-G1e8-csr{c}"]) for c in ("0.1", "0.2"))
    assert 0 < lo["steps"] < hi["steps"]             # twice the amplitude, more strain
    more = study.load_config(cfg_with(n_max=20))
    run10 = runs["cyc-cv-smooth-G1e8-csr0.1"]
    run20 = study.run_table(more)["cyc-cv-smooth-G1e8-csr0.1"]
    # the cycles' strain path: n_max cycles of 4 q_cyc / E_s
    p10, p20 = (cost.cyclic_strain_path(r, 0.2) for r in (run10, run20))
    assert p20 == pytest.approx(2 * p10, rel=1e-12)
    # and the run to the threshold after liquefaction, whatever n_max
    s10, s20 = lo["steps"], cost.predict_run(more, run20)["steps"]
    sh = cfg["shear"]
    dt_r = study.run_timestep(cfg, study.sample_psd(cfg).d_min, 1.0e8, fraction=1.0)
    runaway = 2 * 0.05 / (sh["strain_rate"] * sh["timestep_max_fraction"] * dt_r)
    assert 2 * s10 - s20 == pytest.approx(runaway, abs=2)     # (each rounded up to a step)
    text = cost.table(cfg, runs)
    assert "cyc-bm-smooth-G1e8-sr0.95-csr0.2" in text and "runs.cyclic.n_max" in text


def test_crr_interpolates_in_log_n_between_the_bracketing_csrs():
    # N_L 30 at 0.1, 10 at 0.2: 15 at 0.1 + 0.1 ln(30/15)/ln(30/10)
    value, status = cyclic.crr([0.2, 0.1, 0.3], [10.0, 30.0, 2.0], [11, 31, 3])
    assert status == "ok"
    assert value == pytest.approx(0.1 + 0.1 * math.log(2.0) / math.log(3.0), rel=1e-12)
    # the lower CSR did not liquefy within its 20 cycles: N_L > 20, the CRR at least ...
    value, status = cyclic.crr([0.1, 0.2], [math.nan, 10.0], [20.0, 11.0])
    assert status == "lower bound"
    assert value == pytest.approx(0.1 + 0.1 * math.log(20 / 15) / math.log(20 / 10), rel=1e-12)
    # every run liquefied within 15 cycles: below the smallest CSR; none in 30: above the largest
    assert cyclic.crr([0.1, 0.2], [5.0, 2.0], [6, 3]) == (0.1, "below")
    assert cyclic.crr([0.1, 0.2], [math.nan, 40.0], [30.0, 41.0]) == (0.2, "above")
    # a run that stopped before 15 cycles without liquefying (n_max 10) says nothing
    assert math.isnan(cyclic.crr([0.1, 0.2], [math.nan, math.nan], [10.0, 10.0])[0])


def _series(n, **cols):
    base = {"cycle": n, "axial_strain": 0.01 * np.sin(2 * np.pi * n), "p_eff": 1e5 * (1 - n / 10),
            "mech_coordination": 5.0 - n / 5, "coordination": 5.5 - n / 5,
            "double_amplitude": np.minimum(n / 50, 0.1), "pore_pressure_ratio": n / 10,
            "void_ratio": np.full(n.size, 0.6), "vol_strain": np.zeros(n.size),
            "servo_error": np.full(n.size, 1e-3), "axial_strain_rate": np.full(n.size, 10.0),
            "n_liq_strain": np.where(n >= 2.5, 2.5, -1.0),
            "n_liq_ru": np.full(n.size, -1.0)}
    base.update(cols)
    return base


def test_measures_from_the_series():
    n = np.arange(0, 161) / 40        # 4 cycles
    m = cyclic.cyclic_measures(_series(n), {"d50": 5e-4, "density": 2675.0})
    assert m["n_liq_strain"] == 2.5 and m["liquefied_strain"] == 1
    assert math.isnan(m["n_liq_ru"]) and m["liquefied_ru"] == 0
    assert math.isnan(m["mech_coordination_at_liq"])
    assert m["cycles_end"] == 4.0 and m["pore_pressure_ratio_max"] == pytest.approx(0.4)
    assert m["mech_coordination_start"] == 5.0
    m = cyclic.cyclic_measures(_series(n, n_liq_ru=np.where(n >= 1.3, 1.3, -1.0)),
                               {"d50": 5e-4, "density": 2675.0})
    # Z_m at the first output at or past N_L = 1.3 (n = 1.3 exactly: output 52)
    assert m["mech_coordination_at_liq"] == pytest.approx(5.0 - 1.3 / 5)
