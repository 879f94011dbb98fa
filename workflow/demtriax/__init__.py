"""demtriax: undrained triaxial DEM parameter studies around LAMMPS.

The physics formulas live one per module (psd, timestep, critical_state, ...)
and are imported wherever they are needed.
"""

__version__ = "0.1.0"


def open_study(path):
    """A study's results (results/<study>/study.nc) as an xarray dataset whose runs can be
    selected by path, contact law, G, confining stress and crushing:
    ``open_study(p).sel(stress_path="CV", contact="rough")`` (see demtriax.results)."""
    from .results import open_study as _open   # noqa: PLC0415  (xarray only when asked)

    return _open(path)
