"""demtriax: undrained triaxial DEM parameter studies around LAMMPS.

The package stands in floors, a folder each, and a module imports only from its own floor
and those below it (tests/unit/test_layers.py holds it; demtriax.core.imports.LAYERS):

    core      paths, atomic files, the package's import graph
    styles    the LAMMPS environment, building and loading the plugin
    physics   the laws, a small function each (time step, grading, packing, K_f, crushing, ...)
    plan      the config, the run table, each stage's settings, the cost model, resources
    data      the series contract, run files, study.nc, statistics, the critical-state line
    run       the stages that run LAMMPS (demtriax.run.runner)
    report    figures, tables and report pages, beside the paper's values
    bench     the benchmarks and the N-convergence ladder

This file is the package's face, which no module of the package imports: `open_study`
(demtriax.data.results), the version (demtriax.core.version), and
the two modules the workflow's rules call by these names, `runner` and `gather` (a rule's
code is part of what Snakemake compares to decide a rerun, so they keep their names
however the package is arranged).  Loading it loads demtriax.core.version alone.
"""

import importlib

from demtriax.core.version import __version__  # noqa: F401  (the package's version)

# name -> module, imported when first asked for (`from demtriax import runner`)
_ENTRY_POINTS = {"runner": "demtriax.run.runner", "gather": "demtriax.data.gather"}


def open_study(path):
    """A study's results (results/<study>/study.nc) as an xarray dataset whose runs can be
    selected by path, contact law, G, confining stress and crushing:
    ``open_study(p).sel(stress_path="CV", contact="rough")`` (see demtriax.data.results)."""
    from demtriax.data.results import open_study as _open  # noqa: PLC0415  (xarray when asked)

    return _open(path)


def __getattr__(name):
    if name in _ENTRY_POINTS:
        return importlib.import_module(_ENTRY_POINTS[name])
    raise AttributeError(f"module 'demtriax' has no attribute {name!r}")
