"""The project's LAMMPS styles from Python: the LAMMPS environment (env: the wheel, MPICH,
the launcher), building the plugin from lammps_styles/ into its cache (build; `python -m
demtriax.styles --out <so>` builds one), and loading it in-process (plugin_lib), where the
laws' own functions are called directly.  Imports only demtriax.core.
"""
