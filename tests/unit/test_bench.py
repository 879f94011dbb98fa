"""The stability benchmark's cases and report (demtriax.bench), on made-up case results."""
import json

import pandas as pd

from demtriax import bench, study
from demtriax.study import REPO


def test_cases_cover_every_run_and_fraction():
    cfg = study.load_config(REPO / "configs" / "bench-stability.yaml")
    runs = study.run_table(cfg)
    cases = bench.stability_cases(cfg, runs)
    fs = cfg["benchmark"]["stability"]["timestep_fractions"]
    assert len(cases) == len(runs) * len(fs)
    assert cases["cv-smooth-G2.9e10-f1.5e0"] == {"run": "cv-smooth-G2.9e10", "f": 1.5}


def test_report_finds_the_first_instability_and_the_margin(tmp_path):
    paths = []
    for f, stable in [(0.1, True), (0.2, True), (0.5, True), (0.8, False), (1.0, True), (2.0, False)]:
        r = {"run": "cv-smooth-G1e9", "contact": "smooth", "method": "CV", "shear_modulus": 1e9,
             "f": f, "stable": stable, "cause": "" if stable else f"ERROR: overlap at f={f}",
             "q_end": 100.0 * (1 + f) if stable else float("nan")}
        p = tmp_path / f"case{f}.json"
        p.write_text(json.dumps(r))
        paths.append(p)
    out = tmp_path / "report"
    written = bench.stability_report(paths, out, default_f=0.2)
    assert {p.name for p in written} == {"stability.csv", "stability_summary.csv", "stability.png",
                                        "index.md"}
    s = pd.read_csv(out / "stability_summary.csv").iloc[0]
    # a stable run above the first instability does not widen the stable range
    assert s.first_unstable_f == 0.8 and s.largest_stable_f == 0.5
    assert s.margin == 4.0 and s.cause == "ERROR: overlap at f=0.8"
    assert abs(s.q_end_dev_at_default - (1.2 / 1.1 - 1)) < 1e-12
    assert "| smooth | 1 | 0.5 | 0.8 | 4.00x |" in (out / "index.md").read_text()
