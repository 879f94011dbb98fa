"""preparation.preload_ratio: a number as given, or auto (k = max(1, c E*/sigma'_0))."""
import pytest

from demtriax.core.paths import REPO
from demtriax.physics.preparation import PRELOAD_STRESS_OVER_ESTAR, preload_ratio
from demtriax.plan import study
from demtriax.plan.config import read_yaml


def test_auto_preloads_the_stiff_grains_tenfold_and_the_soft_ones_not():
    assert preload_ratio("auto", 29e9, 0.2, 1.5e5) == pytest.approx(10.0, rel=1e-3)
    assert preload_ratio("auto", 1.46e9, 0.2, 1.5e5) == 1.0
    # by hand: E* = G/(1-nu); k is the preload stress c E* over sigma'_0
    assert preload_ratio("auto", 10e9, 0.25, 1e5) == pytest.approx(
        PRELOAD_STRESS_OVER_ESTAR * 10e9 / 0.75 / 1e5)
    # a higher sigma'_0 needs less preload
    assert preload_ratio("auto", 29e9, 0.2, 1e6) == pytest.approx(1.5, rel=1e-3)


def test_a_number_is_kept():
    assert preload_ratio(1, 29e9, 0.2, 1.5e5) == 1.0
    assert preload_ratio(30.0, 1.46e9, 0.2, 1.5e5) == 30.0


@pytest.mark.parametrize("bad", [0.5, "tenfold", None, True])
def test_bad_values_name_the_field(bad):
    with pytest.raises(ValueError, match="preparation.preload_ratio"):
        preload_ratio(bad, 29e9, 0.2, 1.5e5)


def test_schema_takes_auto_and_numbers_and_refuses_the_rest():
    base = read_yaml(REPO / "configs" / "smoke.yaml")
    for good in ("auto", 1, 12.5):
        cfg = {**base, "preparation": {**base.get("preparation", {}), "preload_ratio": good}}
        assert study.load_config(cfg)["preparation"]["preload_ratio"] == good
    for bad in (0.5, "never", 5000):
        cfg = {**base, "preparation": {**base.get("preparation", {}), "preload_ratio": bad}}
        with pytest.raises(Exception, match="preload_ratio"):
            study.load_config(cfg)
