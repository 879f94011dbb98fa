"""The stages that run LAMMPS (runner: make a sample, prepare it, consolidate and shear one
run, resumably), as the workflow's rules call them.  Imports every floor below it.
"""
