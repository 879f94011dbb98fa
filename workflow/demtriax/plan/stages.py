"""What each stage of a study reads from the config: its settings.

A stage's settings are the complete config restricted to the fields the stage
reads, in the same nested shape (so that functions taking a config take them),
plus the stage's own parameters (a run).  They are the one hand-over between the
workflow and the stage:

- the Snakemake rule passes them, as canonical JSON (`config.canonical`), as its
  `params`: a change to any field a stage reads reruns exactly the stages that
  read it, and a config with its keys reordered reruns nothing;
- the runner receives nothing else from the config: a field it reads that is not
  in its settings raises KeyError, so nothing a stage reads can be left out;
- a shear run's checkpoint fingerprint is their digest.

The `slurm` section says where jobs run, not what they compute: no stage reads it
for its results (the runner gets it apart, to start MPI ranks).
"""

from __future__ import annotations

import copy

from demtriax.plan import registry
from demtriax.plan.config import canonical, get_dotted, set_dotted

# the LAMMPS every stage runs with, and how
LAMMPS_FIELDS = ("lammps.executable", "lammps.ranks", "lammps.threads", "lammps.neighbor",
                 "lammps.skin_fraction")
# a replicate's sample: every sample field but the number of replicates (and its own seed)
SAMPLE_FIELDS = ("sample.psd_mm", "sample.size_range_mm", "sample.n_particles",
                 "sample.cell_size", "sample.loose_solid_fraction", "sample.data_file",
                 "sample.data_file_max_overlap", "material.density")
# compressing to a stationary state (the stress of a preparation is preparation's own
# confining_stress; a drained or constant-p' run consolidates to its stress with the same)
STATIONARY_FIELDS = tuple(f"preparation.{k}" for k in (
    "timestep_fraction", "max_rate", "gain", "tolerance", "stationary_rate", "ke_tolerance",
    "ke_of", "creep_tolerance", "creep_checks", "check_every", "max_steps"))
# the stationarity criteria are scaled by the shear (its rate where it starts, unless
# preparation.stationary_rate is given, and its duration)
SHEAR_RATE_FIELDS = ("shear.strain_rate", "shear.inertial_number", "shear.max_strain_rate")
# the material but its rolling resistance, which only a shear run with mu_roll > 0 reads
# (material.rolling then; a run without it has the settings it had before rolling existed)
MATERIAL_FIELDS = ("material.density", "material.poisson_ratio", "material.friction_prep",
                   "material.friction_shear", "material.local_damping")
# the preload of a preparation (consolidations of drained and constant-p' runs have none)
PREPARE_FIELDS = (*MATERIAL_FIELDS, *STATIONARY_FIELDS, "preparation.preload_ratio",
                  *SHEAR_RATE_FIELDS, "shear.final_strain", *LAMMPS_FIELDS)
SHEAR_FIELDS = ("study", *MATERIAL_FIELDS, "shear", *STATIONARY_FIELDS, *LAMMPS_FIELDS)
PLUGIN_FIELDS = ("lammps.prefix", "lammps.executable")
# not part of any stage's results
WHERE_ONLY = ("slurm",)
# the form of the run files a shear run writes (a new form reruns the runs)
RUN_FILE_FORMAT = 5


def restrict(cfg: dict, fields) -> dict:
    """The config restricted to `fields` (dotted names of fields or whole sections)."""
    out: dict = {}
    for name in fields:
        set_dotted(out, name, get_dotted(cfg, name))
    return out


def sample_settings(cfg: dict, replicate: int) -> dict:
    """What a replicate's loose packing reads: the sample fields and its own seed."""
    from demtriax.plan.study import replicate_seed  # noqa: PLC0415

    out = restrict(cfg, SAMPLE_FIELDS)
    if cfg["sample"]["data_file"] is not None:     # its contents, not only its name
        from demtriax.plan.inputs import file_digest  # noqa: PLC0415

        out["data_file_sha256"] = file_digest(cfg["sample"]["data_file"])
    out["seed"] = replicate_seed(cfg, replicate)
    out["replicate"] = int(replicate)
    return out


def prepare_settings(cfg: dict, prep_id: str) -> dict:
    """What a preparation reads: the stationarity settings, the material, its contact law's
    section, its own law, G and stress (demtriax.plan.study.preparations)."""
    from demtriax.plan.study import preparations  # noqa: PLC0415

    prep = preparations(cfg)[prep_id]
    fields = [*PREPARE_FIELDS, *registry.contact(prep["contact"]).reads]
    if cfg["preparation"]["stationary_rate"] is not None:
        fields = [f for f in fields if f not in SHEAR_RATE_FIELDS]
    out = restrict(cfg, fields)
    out["preparation_of"] = {"id": prep_id, **prep}
    return out


def shear_settings(cfg: dict, run: dict, replicate: int = 0) -> dict:
    """What one shear run of one replicate reads: the common fields, those of its stress
    path and contact law (registry: `reads`), crushing for a crushing run, the run (its
    preparation named in it) and its replicate.  What its preparation did comes in with the
    preparation's files (a run at another stress, law or G consolidates from it)."""
    from demtriax.plan.study import replicate_seed, run_shear  # noqa: PLC0415

    p, c = registry.path(run["method"]), registry.contact(run["contact"])
    fields = [*SHEAR_FIELDS, *p.reads, *c.reads]
    if run["crushing"]:
        fields.append("crushing")
    rolling = run["rolling_friction"] > 0
    if rolling:
        fields.append("material.rolling")
    out = restrict(cfg, fields)
    out["shear"] = copy.deepcopy(run_shear(cfg, run))   # with its set's inertial number
    out["run"] = copy.deepcopy(run)
    if not rolling:     # (the runner reads no rolling resistance then: registry.rolling_words)
        del out["run"]["rolling_friction"]
    out["replicate"] = int(replicate)
    out["seed"] = replicate_seed(cfg, replicate)         # of its sample, for the record
    out["run_file_format"] = RUN_FILE_FORMAT
    return out


def gather_settings(cfg: dict) -> dict:
    """gather writes the whole config into study.nc (all but where jobs ran)."""
    return {k: copy.deepcopy(v) for k, v in cfg.items() if k not in WHERE_ONLY}


def plugin_settings(cfg: dict) -> dict:
    return restrict(cfg, PLUGIN_FIELDS)


def as_param(settings: dict) -> str:
    """Settings as a rule's `params` value: canonical JSON text."""
    return canonical(settings)
