"""A user's own inputs (demtriax.plan.inputs): a sieve curve as a CSV and a sample as a LAMMPS
data file, each read into a config, and each kind of bad file refused with its cause."""
import copy

import numpy as np
import pytest

from demtriax.physics.psd import PSD
from demtriax.physics.sample import make_loose_sample, write_lammps_data
from demtriax.plan import inputs, study
from demtriax.plan.config import ConfigError

import tiny_study as tiny

RHO = tiny.BASE["material"]["density"]


def base(**sample):
    cfg = tiny.config("inputs", 3, {"undrained": {"methods": ["CV"], "contacts": ["smooth"],
                                                  "shear_moduli": [1.0e8]}})
    cfg["sample"] = {k: v for k, v in cfg["sample"].items() if k not in sample and k != "psd_mm"}
    cfg["sample"].update({k: v for k, v in sample.items() if v is not None})
    return cfg


def sieve(tmp_path, text, name="sieve.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_sieve_csv_becomes_the_grading(tmp_path):
    path = sieve(tmp_path, "diameter_mm,percent_passing\n0.4,0\n0.5,40\n0.6,100\n")
    cfg = study.load_config(base(psd_csv=str(path)))
    assert cfg["sample"]["psd_mm"] == [[0.4, 0.0], [0.5, 40.0], [0.6, 100.0]]
    assert cfg["sample"]["psd_csv"] == str(path)


@pytest.mark.parametrize("text, message", [
    ("d,p\n0.4,0\n0.6,100\n", "the header must be 'diameter_mm,percent_passing'"),
    ("diameter_mm,percent_passing\n0.4,0\n0.6\n", "line 3: 2 values expected"),
    ("diameter_mm,percent_passing\n0.4,0\nabc,100\n", "line 3: 'abc,100' is not two numbers"),
    ("diameter_mm,percent_passing\n0.6,0\n0.4,100\n", "line 3: diameters must increase"),
    ("diameter_mm,percent_passing\n0.4,0\n0.5,60\n0.6,50\n", "percent passing must not fall"),
    ("diameter_mm,percent_passing\n0.4,0\n0.6,90\n", "from 0 % passing .* to 100 %"),
    ("diameter_mm,percent_passing\n0.4,0\n0.6,120\n", "must be within 0..100"),
    ("diameter_mm,percent_passing\n0.4,0\n", "at least two sieves"),
    ("", "is empty"),
])
def test_bad_sieve_csvs_are_refused_with_their_cause(tmp_path, text, message):
    path = sieve(tmp_path, text)
    with pytest.raises(ConfigError, match="sample.psd_csv: .*" + message):
        study.load_config(base(psd_csv=str(path)))


def own_sample(tmp_path, n=180, seed=5, name="own.data"):
    sample = make_loose_sample(PSD([(0.4e-3, 0.0), (0.6e-3, 100.0)]),
                               np.random.default_rng(seed), n_particles=n,
                               loose_solid_fraction=0.3)
    path = tmp_path / name
    write_lammps_data(path, sample, RHO)
    return path, sample


def test_a_data_file_becomes_the_sample(tmp_path):
    path, sample = own_sample(tmp_path)
    cfg = study.load_config(base(data_file=str(path), n_particles=None,
                                 loose_solid_fraction=None))
    smp = cfg["sample"]
    assert smp["n_particles"] == 180
    assert smp["loose_solid_fraction"] == pytest.approx(sample.solid_fraction, rel=1e-12)
    pts = np.array(smp["psd_mm"])
    assert pts[0, 1] == 0 and pts[-1, 1] == 100 and np.all(np.diff(pts[:, 0]) > 0)
    assert pts[0, 0] < sample.diameters.min() * 1e3 and \
        pts[-1, 0] == pytest.approx(sample.diameters.max() * 1e3)
    got = inputs.read_data_file(path, RHO, 0.05)
    np.testing.assert_allclose(np.sort(got.diameters), np.sort(sample.diameters), rtol=1e-15)


def edit_atoms(path, fn):
    """The data file with its Atoms lines passed through fn(list of word lists)."""
    lines = path.read_text().splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith("Atoms")) + 2
    atoms = [line.split() for line in lines[start:] if line.strip()]
    atoms = fn(atoms)
    path.write_text("\n".join(lines[:start] + [" ".join(a) for a in atoms]) + "\n")


def test_bad_data_files_are_refused_with_their_cause(tmp_path):
    path, sample = own_sample(tmp_path)
    good = path.read_text()

    def refused(message, max_overlap=0.05):
        with pytest.raises(ConfigError, match="sample.data_file: .*" + message):
            inputs.read_data_file(path, RHO, max_overlap)
        path.write_text(good)

    lines = good.splitlines()
    zline = next(k for k, line in enumerate(lines) if line.endswith("zlo zhi"))
    path.write_text("\n".join(lines[:zline + 1] + ["1e-4 0 0 xy xz yz"] + lines[zline + 1:]))
    refused("triclinic")
    path.write_text(good.replace(lines[zline], f"0 {1.5 * sample.cell_size!r} zlo zhi"))
    refused("must be a cube")
    edit_atoms(path, lambda a: [w[:2] + w[3:] if k == 4 else w for k, w in enumerate(a)])
    refused("line .*: an atom_style sphere line has 7 values .* missing radius")
    edit_atoms(path, lambda a: [w[:2] + ["0"] + w[3:] if k == 7 else w for k, w in enumerate(a)])
    refused("1 atom.* have no radius .* atom id 8")
    edit_atoms(path, lambda a: [w[:3] + ["2000"] + w[4:] if k == 2 else w
                                for k, w in enumerate(a)])
    refused("atom id 3 has density 2000")
    edit_atoms(path, lambda a: [w[:4] + [repr(-1e-3)] + w[5:] if k == 0 else w
                                for k, w in enumerate(a)])
    refused("1 atom centre.* outside the box, the first atom id 1")
    # atom 2 moved onto atom 1, 0.1 radius apart: a deep overlap
    edit_atoms(path, lambda a: [a[1][:4] + a[0][4:] if k == 1 else w for k, w in enumerate(a)])
    refused("atoms 1 and 2 overlap by .* limit is sample.data_file_max_overlap = 5 %")
    path.write_text(good.replace("Atoms # sphere", "Atoms # atomic"))
    refused("atom_style 'atomic'")
    path.write_text(good.replace("180 atoms", "181 atoms"))
    refused("the Atoms section has 180 lines, the header says 181 atoms")
    inputs.read_data_file(path, RHO, 0.05)          # the good file is accepted


def test_a_data_file_excludes_what_it_gives(tmp_path):
    path, _ = own_sample(tmp_path)
    with pytest.raises(ConfigError, match="n_particles.* come.* from the data file"):
        study.load_config(base(data_file=str(path), loose_solid_fraction=None))
    with pytest.raises(ConfigError, match="replicates: 2 .* must be 1"):
        cfg = base(data_file=str(path), n_particles=None, loose_solid_fraction=None)
        cfg["sample"]["replicates"] = 2
        study.load_config(cfg)
    both = copy.deepcopy(base(data_file=str(path), n_particles=None, loose_solid_fraction=None))
    both["sample"]["psd_mm"] = [[0.4, 0], [0.6, 100]]
    with pytest.raises(ConfigError, match="exactly one of psd_mm, psd_csv .* got psd_mm, "
                                          "data_file"):
        study.load_config(both)
    with pytest.raises(ConfigError, match="sample.data_file: no file"):
        study.load_config(base(data_file=str(tmp_path / "none.data"), n_particles=None,
                               loose_solid_fraction=None))
