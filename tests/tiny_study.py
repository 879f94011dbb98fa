"""Tiny studies for the workflow and cluster tests: a config builder and a Snakemake runner."""
import copy
import shutil
import subprocess
import sys
from pathlib import Path

import yaml

from demtriax.styles import env

REPO = Path(__file__).resolve().parents[1]
PLUGIN = REPO / "build" / "styles" / "triaxstyles.so"

# 180 soft spheres (G = 0.1 GPa: large time steps), 0.4-0.6 mm, at 100 kPa
BASE = {
    "material": {"density": 2675, "poisson_ratio": 0.2, "friction_prep": 0.0,
                 "friction_shear": 0.25, "local_damping": 0.2},
    "sample": {"psd_mm": [[0.4, 0], [0.6, 100]], "n_particles": 180,
               "loose_solid_fraction": 0.3},
    "preparation": {"confining_stress": 1.0e5, "shear_modulus": 1.0e8, "max_rate": 200.0,
                    "tolerance": 0.01, "check_every": 1000},
    "shear": {"strain_rate": 20.0, "final_strain": 0.03, "output_strain": 0.001,
              "cs_window": 0.01},
}


def config(study: str, seed: int, runs: dict, **sections) -> dict:
    """A tiny study: BASE with the given runs and any section updated key by key."""
    cfg = copy.deepcopy(BASE)
    for name, values in sections.items():
        cfg[name] = {**cfg.get(name, {}), **values}
    return {"study": study, "seed": seed, "runs": runs, **cfg}


def study_dir(root: Path, cfg: dict) -> Path:
    """A working directory with the config (study.yaml).

    The study's build_styles job copies the plugin from the checkout's plugin cache
    (`make plugin` fills it), which takes well under a second.
    """
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    (root / "study.yaml").write_text(yaml.safe_dump(cfg))
    return root


def checkout_copy(root: Path) -> Path:
    """A copy of the checkout's workflow under `root` (its Snakefile, workflow/ with the
    package, configs/, lammps_styles/ and the plugin cache build/styles/), for a test that
    edits the workflow's code: it edits the copy, never a tracked file.  A study run with
    the copy's Snakefile imports the copy's package (the Snakefile puts it first)."""
    out = Path(root) / "checkout"
    out.mkdir(parents=True)
    shutil.copy2(REPO / "Snakefile", out / "Snakefile")
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info")
    for folder in ("workflow", "configs", "lammps_styles", "build/styles"):
        shutil.copytree(REPO / folder, out / folder, ignore=ignore, symlinks=True)
    return out


def snakemake_cmd(work: Path, *args, config_file: Path | None = None,
                  checkout: Path = REPO) -> list[str]:
    return [str(Path(sys.executable).parent / "snakemake"),
            "--snakefile", str(Path(checkout) / "Snakefile"),
            "--directory", str(work), "--configfile", str(config_file or work / "study.yaml"),
            *args]


def snakemake(work: Path, *args, config_file: Path | None = None, check: bool = True,
              checkout: Path = REPO):
    """Run Snakemake on the study in `work` (with the workflow of `checkout`); with check,
    fail the test if it fails."""
    proc = subprocess.run(snakemake_cmd(work, *args, config_file=config_file,
                                        checkout=checkout),
                          capture_output=True, text=True, env=env.runtime_env())
    if check:
        assert proc.returncode == 0, (proc.stdout + proc.stderr)[-4000:]
    return proc
