"""demtriax: undrained triaxial DEM parameter studies around LAMMPS.

The physics formulas live one per module (psd, timestep, critical_state, ...)
and are imported wherever they are needed.
"""

__version__ = "0.1.0"
