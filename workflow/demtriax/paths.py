"""Where the project's own files are (the checkout holding this package)."""

from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow" / "schemas" / "config.schema.yaml"
LMPDIR = REPO / "workflow" / "lammps"
STYLES_SOURCE = REPO / "lammps_styles"
REFERENCE_VALUES = REPO / "configs" / "reference" / "keishing2020.yaml"
CHECKOUT_PLUGIN = REPO / "build" / "styles" / "triaxstyles.so"
