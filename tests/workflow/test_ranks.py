"""A run on 2 MPI ranks gives the same result as on 1 rank (same prepared sample)."""
import numpy as np
import pandas as pd

import tiny_study as tiny
from demtriax import runner, study

PLUGIN = tiny.PLUGIN

# about 2000 shear steps, the span over which the contact-law issue sets 1e-6
CONFIG = tiny.config(
    "ranks", 21, {"undrained": {"methods": ["CV"], "contacts": ["smooth", "rough"],
                                "shear_moduli": [1.0e8]}},
    sample={"n_particles": 300},
    shear={"final_strain": 0.028, "checkpoint_strain": 0.01})


def test_two_ranks_match_one_rank(tmp_path):
    cfg = study.load_config(CONFIG)
    s = tmp_path / "sample"
    runner.make_sample(cfg, s / "loose.data", s / "loose.json")
    runner.prepare(cfg, s / "loose.data", s / "loose.json", PLUGIN, s / "dense.data",
                   s / "dense.json", tmp_path / "prepare.log", ranks=1)
    for rid, run in study.run_table(cfg).items():
        series = {}
        for ranks in (1, 2):
            out = tmp_path / f"r{ranks}"
            meta = runner.shear(cfg, run, s / "dense.data", s / "dense.json", PLUGIN,
                                out / f"{rid}.nc", out / f"{rid}.series.txt",
                                out / f"{rid}.log", ranks=ranks)
            assert meta["ranks"] == ranks
            assert f"on {ranks} procs" in (out / f"{rid}.log").read_text()
            series[ranks] = pd.read_csv(out / f"{rid}.series.txt", sep=r"\s+", comment=None,
                                        skiprows=1, header=None)
        a, b = series[1].to_numpy(), series[2].to_numpy()
        assert a.shape == b.shape and a.shape[0] > 20
        cols = {"axial_strain": 2, "sxx": 5, "syy": 6, "szz": 7, "p_eff": 8, "q": 9}
        scale = np.abs(a[:, cols["p_eff"]]).max()
        for name, c in cols.items():
            ref = scale if name != "axial_strain" else 1.0
            assert np.max(np.abs(a[:, c] - b[:, c])) <= 1e-6 * ref, (rid, name)
        assert a[-1, cols["q"]] > 0.1 * a[0, cols["p_eff"]]        # it was sheared
