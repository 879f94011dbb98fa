"""A study from a user's own inputs runs: a sieve curve as a CSV, and a sample as a LAMMPS
data file (tiny scenes, to a short strain)."""
import json

import numpy as np
import xarray as xr

from demtriax.physics.psd import PSD
from demtriax.physics.sample import make_loose_sample, write_lammps_data

import tiny_study as tiny

RUNS = {"undrained": {"methods": ["CV"], "contacts": ["smooth"], "shear_moduli": [1.0e8]}}
RUN = "results/{study}/runs/cv-smooth-G1e8/r0.nc"


def own_study(root, name, **sample):
    cfg = tiny.config(name, 11, RUNS, shear={"final_strain": 0.004, "output_strain": 0.001})
    cfg["sample"] = {**{k: v for k, v in cfg["sample"].items() if k not in sample},
                     **sample}
    cfg["sample"] = {k: v for k, v in cfg["sample"].items() if v is not None}
    return tiny.study_dir(root, cfg)


def test_a_sieve_csv_and_a_data_file_each_make_a_study_that_runs(tmp_path):
    # the sieve curve (path relative to the study's working directory)
    work = tmp_path / "csv"
    work.mkdir()
    (work / "sieve.csv").write_text("diameter_mm,percent_passing\n0.40,0\n0.50,35\n0.60,100\n")
    own_study(work, "own-csv", psd_mm=None, psd_csv="sieve.csv")
    tiny.snakemake(work, "--cores", "1", RUN.format(study="own-csv"))
    info = json.loads((work / "results/own-csv/samples/r0/loose.json").read_text())
    assert info["psd_points_m"] == [[0.4e-3, 0.0], [0.5e-3, 35.0], [0.6e-3, 100.0]]
    assert 0.4e-3 <= info["d_min"] and info["d_max"] <= 0.6e-3
    with xr.open_dataset(work / RUN.format(study="own-csv")) as ds:
        assert float(ds["axial_strain"].max()) >= 0.004 - 1e-9

    # the user's own sample
    work = tmp_path / "data"
    work.mkdir()
    sample = make_loose_sample(PSD([(0.35e-3, 0.0), (0.6e-3, 100.0)]),
                               np.random.default_rng(2), n_particles=220,
                               loose_solid_fraction=0.3)
    write_lammps_data(work / "mine.data", sample, tiny.BASE["material"]["density"])
    own_study(work, "own-data", psd_mm=None, n_particles=None, loose_solid_fraction=None,
              data_file="mine.data")
    tiny.snakemake(work, "--cores", "1", RUN.format(study="own-data"))
    info = json.loads((work / "results/own-data/samples/r0/loose.json").read_text())
    assert info["n"] == 220
    assert info["d_min"] == sample.diameters.min() and info["d_max"] == sample.diameters.max()
    assert info["loose_cell_size"] == sample.cell_size
    with xr.open_dataset(work / RUN.format(study="own-data")) as ds:
        assert float(ds["axial_strain"].max()) >= 0.004 - 1e-9
        assert int(ds["n_particles"].values[0]) == 220
