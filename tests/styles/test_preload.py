"""The preparation's preload (workflow/lammps/prepare.lmp, preload.lmp): with
preparation.preload_ratio k > 1 a loose packing is first made stationary at k sigma'_0, by
the same criteria, then unloaded and made stationary at sigma'_0; with k = 1 it is
compressed to sigma'_0 alone.  Every stationarity check logs its criteria beside their
limits."""
import re

import pytest

from demtriax.plan import stages, study
from demtriax.run import runner

import tiny_study


def _prepare(tmp_path, plugin, ratio):
    cfg = study.load_config(tiny_study.config(
        "preload", 3, {"undrained": {"methods": ["CV"], "contacts": ["smooth"],
                                     "shear_moduli": [1.0e8]}},
        preparation={"preload_ratio": ratio}))
    sample = runner.make_sample(stages.sample_settings(cfg, 0), tmp_path / "loose.data",
                                tmp_path / "loose.json")
    prep = next(iter(study.preparations(cfg)))
    s = stages.prepare_settings(cfg, prep)
    log = tmp_path / "prepare.log"
    info = runner.prepare(s, tmp_path / "loose.data", tmp_path / "loose.json", plugin,
                          tmp_path / "prep.restart", tmp_path / "prep.data",
                          tmp_path / "prep.json", log)
    return cfg, sample, info, log.read_text()


@pytest.mark.parametrize("ratio", [1.0, 10.0])
def test_a_preparation_ends_stationary_at_sigma0_after_its_preload(tmp_path, triax_plugin,
                                                                   ratio):
    cfg, sample, info, log = _prepare(tmp_path, triax_plugin, ratio)
    sigma0 = cfg["preparation"]["confining_stress"]
    tol = cfg["preparation"]["tolerance"]
    stationary = re.findall(r"^STATIONARY at (\S+) Pa: stress error (\S+),", log, re.M)
    assert info["p_eff"] == pytest.approx(sigma0, rel=tol)
    assert info["preload_ratio"] == ratio
    if ratio > 1.0:
        # two stages: stationary at k sigma'_0, then at sigma'_0
        assert [float(s) for s, _ in stationary] == pytest.approx([ratio * sigma0, sigma0])
        pre = re.search(r"^PRELOADED e=(\S+) p=(\S+) Z=(\S+) steps=(\d+)", log, re.M)
        assert float(pre.group(2)) == pytest.approx(ratio * sigma0, rel=tol)
        assert info["preload_stress"] == pytest.approx(ratio * sigma0)
        assert 0 < info["preload_steps"] == int(pre.group(4)) < info["preparation_steps"]
        # unloaded from the higher stress: the overlaps shrink, e rises
        assert info["e0"] > info["preload_e"]
    else:
        assert [float(s) for s, _ in stationary] == pytest.approx([sigma0])
        assert "PRELOADED" not in log.replace('print "PRELOADED', "")
        assert info["preload_steps"] == 0 and info["preload_stress"] is None
    for _, err in stationary:
        assert float(err) < tol
    # every check gives each criterion beside its limit and the step
    checks = re.findall(r"^CHECK \d+ at (\S+) Pa, step (\d+): stress error (\S+) \(limit (\S+)\) "
                        r"\| kinetic energy (\S+) J \(limit (\S+)\) \| creep of e over the "
                        r"shear (.+) \(limit (\S+)\)$", log, re.M)
    assert len(checks) == info["preparation_steps"] // cfg["preparation"]["check_every"]
    assert all(float(c[3]) == tol for c in checks)
    assert int(checks[-1][1]) == info["preparation_steps"]
    assert "not yet measured" in checks[0][6]
