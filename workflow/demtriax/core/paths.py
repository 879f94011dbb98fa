"""Where the project's own files are (the checkout holding this package)."""

from pathlib import Path

REPO = Path(__file__).resolve().parents[3]   # workflow/demtriax/core/paths.py
SCHEMA = REPO / "workflow" / "schemas" / "config.schema.yaml"
LMPDIR = REPO / "workflow" / "lammps"
STYLES_SOURCE = REPO / "lammps_styles"
REFERENCE_VALUES = REPO / "configs" / "reference" / "keishing2020.yaml"
CHECKOUT_PLUGIN = REPO / "build" / "styles" / "triaxstyles.so"


def shown(path) -> str:
    """A path as messages and reports show it: relative to the checkout if inside it."""
    try:
        return Path(path).relative_to(REPO).as_posix()
    except ValueError:
        return str(path)
