"""1 vs 2 MPI ranks: the parallel path computes what the serial one does.

A dense sheared packing is chaotic, so two runs that differ only in the rounding of their
force sums (the order in which each rank adds up contacts) drift apart exponentially, at
a rate that depends on the CPU and the scene; a fixed bound on the 1-vs-2-rank difference
of a long run is either loose enough to hide a bug or tight enough to fail on a correct
code. So the two tests compare what does not depend on chaos:

(a) One step from the same state with contact history (a restart file written after a few
    hundred steps of shear, every atom then moved by a fixed fraction of the box so that
    about half of them change rank with their history, and a neighbour-list rebuild at the
    step): the force and torque on every particle, the stress tensor and the tangential
    force of every contact agree between 1 and 2 ranks to 1e-12 relative, the same
    contacts exist, and no contact lost its history.
(b) Over a few thousand steps from that state, the 1-vs-2-rank divergence of the stress is
    no larger than ENVELOPE_FACTOR times the chaos envelope: the largest divergence of a
    1-rank run from itself after a 1-2 ulp change of one coordinate of one atom (four such
    runs, four atoms).

Measured on the 2-core development machine (300 particles, G = 0.1 GPa, 3000 steps): one
step agrees to about 1e-13 (forces, relative to the largest contact force) and 2e-15
(stress); over 3000 steps the 1-vs-2-rank divergence grows to 1e-12 - 3e-11 of p', 0.9 to
1.7 times the envelope. A bug in the parallel handling of the contact history moves the
stress by 1e-4 or more within the first step.
"""
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest

from demtriax.core.paths import LMPDIR
from demtriax.data import series
from demtriax.plan import stages, study
from demtriax.run import runner

import tiny_study as tiny

# $TRIAX_PLUGIN: test another build of the plugin (as tests/styles do)
PLUGIN = Path(os.environ.get("TRIAX_PLUGIN") or tiny.PLUGIN)
CONTINUE = Path(__file__).with_name("continue_shear.lmp")

RUNS = {"undrained": {"methods": ["CV", "BM"], "contacts": ["smooth", "rough"],
                      "shear_moduli": [1.0e8]},
        "drained": {"sigma3": [1.0e5]}}
CONFIG = tiny.config("ranks", 21, RUNS, sample={"n_particles": 300})
SHEAR_STEPS = 300            # steps of shear before the restart the tests start from
ENVELOPE_STEPS = 3000
PERTURBED_ATOMS = (5, 77, 150, 222)
ENVELOPE_FACTOR = 10.0
ONE_STEP_TOL = 1e-12


@pytest.fixture(scope="module")
def cfg():
    return study.load_config(CONFIG)


@pytest.fixture(scope="module")
def preparations(cfg, tmp_path_factory):
    """The first replicate's preparations (1 rank): prep id -> (restart file, record)."""
    s = tmp_path_factory.mktemp("sample")
    runner.make_sample(stages.sample_settings(cfg, 0), s / "loose.data", s / "loose.json")
    out = {}
    for prep in study.preparations(cfg):
        runner.prepare(stages.prepare_settings(cfg, prep), s / "loose.data", s / "loose.json",
                       PLUGIN, s / f"{prep}.restart", s / f"{prep}.data", s / f"{prep}.json",
                       s / f"prepare-{prep}.log", ranks=1)
        out[prep] = s / f"{prep}.restart", json.loads((s / f"{prep}.json").read_text())
    return out


@pytest.fixture(scope="module", params=sorted(study.run_table(study.load_config(CONFIG))))
def sheared(request, cfg, preparations, tmp_path_factory):
    """(run's shear variables, restart file) after SHEAR_STEPS steps of shear on 1 rank."""
    run = study.run_table(cfg)[request.param]
    prep_restart, record = preparations[run["preparation"]]
    work = tmp_path_factory.mktemp(request.param)
    settings = stages.shear_settings(cfg, run, 0)
    variables = runner.shear_variables(settings, record, prep_restart, PLUGIN, work)
    series.write_lammps_snippets(work, bool(run["crushing"]))
    # shear (at the config's fixed rate and time step) to the strain of SHEAR_STEPS steps,
    # with one checkpoint at its end
    strain = SHEAR_STEPS * settings["shear"]["strain_rate"] * variables["dt"]
    variables.update(final_strain=strain * (1 - 1e-9), out_strain=strain, ckpt_outputs=1,
                     stop_at_cs=0)
    runner.run_lammps(LMPDIR / "shear.lmp", variables, work / "shear.log", settings["lammps"],
                      ranks=1)
    found = sorted(work.glob("ckpt.*.restart"))
    assert len(found) == 1, (work / "shear.log").read_text()[-2000:]
    restart = found[0]
    return request.param, variables, restart, settings


def continue_run(cfg, sheared, ranks: int, tag: str, nsteps: int, rebuild: int = 0,
                 shift: int = 0, perturb: int = 0, out_every: int = 20) -> dict:
    """Continue the sheared run from its restart on `ranks` ranks; its outputs."""
    _, variables, restart, settings = sheared
    out = restart.parent / tag
    out.mkdir()
    runner.run_lammps(CONTINUE, {
        **variables, "restart": str(restart), "nsteps": nsteps, "rebuild_every_step": rebuild,
        "shift": shift, "perturb_id": perturb, "out_every": out_every,
        "stress_out": str(out / "stress.txt"), "atoms_out": str(out / "atoms.dump"),
        "contacts_out": str(out / "contacts.dump")}, out / "log.lammps", settings["lammps"],
        ranks=ranks)
    log = (out / "log.lammps").read_text()
    assert f"on {ranks} procs" in log
    hist = re.search(r"^HISTORY contacts=(\S+) lost=(\S+) migrated=(\S+) rebuilds=(\S+)",
                     log, re.M)
    atoms = np.loadtxt(out / "atoms.dump", skiprows=9)
    contacts = np.loadtxt(out / "contacts.dump", skiprows=9, ndmin=2)
    contacts = contacts[contacts[:, 2] > 0]              # delta > 0: in contact
    i, j = contacts[:, 0].astype(np.int64), contacts[:, 1].astype(np.int64)
    # the tangential force on the lower id from the higher one, sorted by the pair
    sign = np.where(i < j, 1.0, -1.0)[:, None]
    key = np.minimum(i, j) * (1 << 32) + np.maximum(i, j)
    order = np.argsort(key)
    return {"stress": np.loadtxt(out / "stress.txt", ndmin=2),
            "ids": atoms[:, 0], "force": atoms[:, 1:4], "torque": atoms[:, 4:7],
            "pairs": key[order], "fn": contacts[order, 3], "ft": (sign * contacts[:, 4:7])[order],
            "contacts": float(hist.group(1)), "lost": float(hist.group(2)),
            "migrated": float(hist.group(3)), "rebuilds": float(hist.group(4))}


def stress_divergence(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per output: the largest difference of the six stress components, relative to p'."""
    assert a.shape == b.shape and np.array_equal(a[:, 0], b[:, 0])
    return np.abs(a[:, 1:7] - b[:, 1:7]).max(axis=1) / np.abs(a[:, 7])


def test_one_step_agrees_between_one_and_two_ranks(cfg, sheared):
    rid = sheared[0]
    one, two = (continue_run(cfg, sheared, n, f"one_step_{n}", 1, rebuild=1, shift=1,
                             out_every=1) for n in (1, 2))
    assert two["migrated"] > 0.2 * len(two["ids"]), "the shift moved too few atoms across ranks"
    for r in (one, two):
        assert r["lost"] == 0, (rid, "contacts lost their history at a rebuild", r["lost"])
        assert r["rebuilds"] >= 2
    assert np.array_equal(one["ids"], two["ids"])
    assert np.array_equal(one["pairs"], two["pairs"]), (rid, "not the same contacts")
    assert one["contacts"] == two["contacts"]
    # the dump is written after the step's last box change (fix triax), so a contact that
    # closed at the step's force evaluation by less than that change may show as open in it
    assert abs(one["contacts"] - len(one["pairs"])) <= max(2, 0.002 * len(one["pairs"]))
    force_scale = one["fn"].max()                        # the largest contact force
    assert np.abs(one["force"] - two["force"]).max() <= ONE_STEP_TOL * force_scale, rid
    torque_scale = force_scale * 0.5 * study.sample_psd(cfg).d_max
    assert np.abs(one["torque"] - two["torque"]).max() <= ONE_STEP_TOL * torque_scale, rid
    assert np.abs(one["ft"] - two["ft"]).max() <= ONE_STEP_TOL * force_scale, rid
    # every contact that carried history still does (friction is on: none is zero). A
    # contact with no tangential force in the dump is one that opened at the step's force
    # evaluation and closed by the box change after it (the converse of the case above):
    # as few as those, and each barely touching
    fresh = np.abs(one["ft"]).sum(axis=1) == 0
    assert fresh.sum() <= max(2, 0.002 * len(one["pairs"])), (rid, fresh.sum())
    assert np.all(one["fn"][fresh] <= 1e-3 * force_scale), (rid, one["fn"][fresh])
    assert stress_divergence(one["stress"], two["stress"]).max() <= ONE_STEP_TOL, rid


def test_two_rank_divergence_within_chaos_envelope(cfg, sheared):
    rid = sheared[0]
    ref = continue_run(cfg, sheared, 1, "env_1", ENVELOPE_STEPS)
    again = continue_run(cfg, sheared, 1, "env_1_again", ENVELOPE_STEPS)
    # the same rank count reproduces itself bit for bit
    assert np.array_equal(ref["stress"], again["stress"]), rid
    two = continue_run(cfg, sheared, 2, "env_2", ENVELOPE_STEPS)
    assert two["lost"] == 0, (rid, "contacts lost their history at a rebuild", two["lost"])
    d_ranks = stress_divergence(ref["stress"], two["stress"])
    envelope = max(stress_divergence(ref["stress"], continue_run(
        cfg, sheared, 1, f"env_ulp_{k}", ENVELOPE_STEPS, perturb=k)["stress"]).max()
        for k in PERTURBED_ATOMS)
    # the envelope measures chaos, not noise of the output: it grew well above rounding
    assert envelope > 1e-14, (rid, envelope)
    assert d_ranks.max() <= ENVELOPE_FACTOR * envelope, (rid, d_ranks.max(), envelope)
