"""The BM sensitivity benchmark's plan (demtriax/bench/bm.py): its variants, their configs
and the summary of a variant's study.nc."""

import numpy as np
import pytest

from demtriax.bench import bm as bench_bm
from demtriax.core.paths import REPO
from demtriax.plan import config, study

import synthetic_study as syn

RAW = config.read_yaml(REPO / "configs" / "bench-bm.yaml")


def test_the_default_first_then_the_variants_that_rerun_only_bm_runs():
    names = list(bench_bm.variants(RAW))
    assert names[0] == "default"
    given = RAW["benchmark"]["bm"]["variants"]
    bm_only = [all(k.startswith("bm.") for k in given[n]) for n in names[1:]]
    assert bm_only == sorted(bm_only, reverse=True)          # bm-only ones come first
    assert set(names[1:]) == set(given)


def test_every_variant_is_a_valid_study_of_the_same_name():
    for name, overrides in bench_bm.variants(RAW).items():
        cfg = study.load_config(bench_bm.variant_config(RAW, overrides))
        assert cfg["study"] == RAW["study"] and "benchmark" not in cfg
        for key, value in overrides.items():
            assert config.get_dotted(cfg, key) == value, (name, key)


def test_a_bad_override_names_the_field():
    with pytest.raises(config.ConfigError, match="bm.S_r"):
        bench_bm.variant_config(RAW, {"bm.S_r": 1.5})


def test_summary_of_a_study(tmp_path):
    nc = syn.make_study(tmp_path)
    rows = bench_bm.summarise("x", {"bm.S_r": 0.9}, nc)
    assert rows and all(r["run"].startswith("bm") for r in rows)
    import xarray as xr
    with xr.open_dataset(nc) as ds:
        runs = [str(r) for r in ds["run"].values]
        for r in rows:
            i = runs.index(r["run"])
            assert r["variant"] == "x"
            assert r["p_cs_mean"] == float(ds["p_cs_mean"].values[i])
            assert r["vol_strain_cs_values"] == [float(v) for v in ds["vol_strain_cs"].values[i]]
            assert r["exceeds_air"] == int(np.nanmax(ds["bm_beyond_air"].values[i]) == 1)
