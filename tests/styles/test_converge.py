"""The stationarity test of the isotropic stages (workflow/lammps/converge.lmp): whose
kinetic energy it counts.

A small packing is compressed by the preparation's own scripts (setup.lmp, fix triax iso);
then every particle is stopped, one particle is shrunk so that it touches nothing (a
rattler) and set moving.  With `preparation.ke_of: network` the test's kinetic energy is
that of the particles with two or more contacts, which stays near zero; with `all` it is
every particle's, the rattler's ½mv² included.
"""
import numpy as np
import pytest
from lammps import LMP_STYLE_ATOM, LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR, LMP_TYPE_VECTOR, lammps

from demtriax.plan import stages, study
from demtriax.run import runner

import tiny_study

V_RATTLER = 20.0      # [m/s]: 0.02 mm in the one step it moves


@pytest.fixture(scope="module")
def scene(triax_plugin, tmp_path_factory):
    """(variables of the preparation's scripts, a compressed data file) for a tiny study."""
    work = tmp_path_factory.mktemp("converge")
    cfg = study.load_config(tiny_study.config("conv", 5, {"drained": {"sigma3": [1.0e5]}}))
    sample = runner.make_sample(stages.sample_settings(cfg, 0), work / "loose.data",
                                work / "loose.json")
    s = stages.prepare_settings(cfg, next(iter(study.preparations(cfg))))
    g = s["preparation_of"]["shear_modulus"]
    dt = study.run_timestep(s, sample["d_min"], g,
                            fraction=s["preparation"]["timestep_fraction"])
    base = {**runner._common_vars(s, work / "loose.data", triax_plugin, sample, g, "smooth", dt),
            **runner.stationary_vars(s, sample, s["preparation_of"]["stress"])}
    dense = work / "dense.data"
    lmp = _lammps(base)
    lmp.command(f"include {base['lmpdir']}/setup.lmp")
    lmp.command(_iso(base))
    lmp.command("run 15000")
    lmp.command(f"write_data {dense} nocoeff nofix")
    lmp.close()
    return base, dense


def _lammps(variables):
    return lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite",
                           *runner.lammps_vars(variables)])


def _iso(v):
    return (f"fix iso all triax path iso target {v['sigma_iso']} alpha {v['alpha']} "
            f"maxrate {v['maxrate']} stiffness {v['G']} {v['nu']} creep_window 1")


@pytest.mark.parametrize("ke_of", ["network", "all"])
def test_stationarity_counts_the_kinetic_energy_of_the_network(scene, ke_of):
    base, dense = scene
    # one check of one step, every other criterion out of the way: converge.lmp stops at
    # its first check and prints what it measured
    v = {**base, "data": str(dense), "tol": 1.0e300, "ke_max": 1.0e300, "creep_tol": 1.0e308,
         "check_every": 1, "max_checks": 1,
         "ke_min_contacts": runner.KE_MIN_CONTACTS[ke_of]}
    lmp = _lammps(v)
    lmp.command(f"include {v['lmpdir']}/setup.lmp")
    lmp.command(_iso(v))
    lmp.command("velocity all set 0.0 0.0 0.0")
    lmp.command("set atom 1 diameter 1.0e-4")            # touches nothing: a rattler
    lmp.command(f"set atom 1 vx {V_RATTLER}")
    lmp.command(f"variable conv_stress equal {v['sigma_iso']}")
    lmp.command(f"include {v['lmpdir']}/converge.lmp")
    counted = lmp.extract_compute("conv_ke", LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)
    total = lmp.get_thermo("ke")
    n = lmp.get_natoms()
    ids = lmp.numpy.extract_atom("id")[:n]
    contacts = lmp.numpy.extract_compute("conv_contacts", LMP_STYLE_ATOM, LMP_TYPE_VECTOR)[:n]
    ke = 0.5 * lmp.numpy.extract_atom("rmass")[:n] * np.sum(
        lmp.numpy.extract_atom("v")[:n] ** 2, axis=1)
    lmp.close()
    rattler = ids == 1
    assert contacts[rattler][0] == 0 and ke[rattler][0] > 0.5 * total   # the rattler moves
    assert total == pytest.approx(ke.sum(), rel=1e-12)
    if ke_of == "network":
        assert counted == pytest.approx(ke[contacts >= 2].sum(), rel=1e-10, abs=1e-300)
        assert counted < 0.5 * total
    else:
        assert counted == pytest.approx(total, rel=1e-12)


def test_the_default_counts_the_network():
    cfg = study.load_config(tiny_study.config("conv", 5, {"drained": {"sigma3": [1.0e5]}}))
    assert cfg["preparation"]["ke_of"] == "network"
    s = stages.prepare_settings(cfg, next(iter(study.preparations(cfg))))
    sample = {"d_min": 4e-4, "d_max": 6e-4, "d50": 5e-4, "solid_volume": 1e-8}
    assert runner.stationary_vars(s, sample, 1.0e5)["ke_min_contacts"] == 2
