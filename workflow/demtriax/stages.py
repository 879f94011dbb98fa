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

from . import registry
from .config import canonical, get_dotted, set_dotted

# the LAMMPS every stage runs with, and how
LAMMPS_FIELDS = ("lammps.executable", "lammps.ranks", "lammps.neighbor", "lammps.skin_fraction")
SAMPLE_FIELDS = ("seed", "sample", "material.density")
PREPARE_FIELDS = ("material", "preparation", "shear.timestep_fraction", *LAMMPS_FIELDS)
# a shear run consolidates to its own stress with the preparation's servo settings
SHEAR_FIELDS = ("study", "seed", "material", "shear", *LAMMPS_FIELDS,
                *(f"preparation.{k}" for k in ("gain", "max_rate", "tolerance", "ke_tolerance",
                                              "check_every", "max_steps")))
PLUGIN_FIELDS = ("lammps.prefix", "lammps.executable")
# not part of any stage's results
WHERE_ONLY = ("slurm",)
# the form of the run files a shear run writes (a new form reruns the runs)
RUN_FILE_FORMAT = 2


def restrict(cfg: dict, fields) -> dict:
    """The config restricted to `fields` (dotted names of fields or whole sections)."""
    out: dict = {}
    for name in fields:
        set_dotted(out, name, get_dotted(cfg, name))
    return out


def sample_settings(cfg: dict) -> dict:
    return restrict(cfg, SAMPLE_FIELDS)


def prepare_settings(cfg: dict) -> dict:
    return restrict(cfg, PREPARE_FIELDS)


def shear_settings(cfg: dict, run: dict) -> dict:
    """What one shear run reads: the common fields, those of its stress path and contact
    law (registry: `reads`), crushing for a crushing run, and the run itself."""
    p, c = registry.path(run["method"]), registry.contact(run["contact"])
    fields = [*SHEAR_FIELDS, *p.reads, *c.reads]
    if run["crushing"]:
        fields.append("crushing")
    out = restrict(cfg, fields)
    out["run"] = copy.deepcopy(run)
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
