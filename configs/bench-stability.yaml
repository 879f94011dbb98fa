# Stability stress test of the time step: every run below is sheared (CV, 2 % axial strain)
# with each time-step fraction f, from one prepared sample of the smoke scene; runs that
# fix triax or LAMMPS stops are recorded with the cause.  Report: reports/bench-stability/.
#   snakemake --cores 2 --configfile configs/bench-stability.yaml
study: bench-stability
seed: 20200401
material:
  density: 2675
  poisson_ratio: 0.2
  friction_prep: 0.0
  friction_shear: 0.25
  local_damping: 0.2
sample:
  psd_mm: [[0.1, 0], [0.2264, 10], [0.297, 30], [0.516, 50], [0.680, 60], [1.0, 100]]
  size_range_mm: [0.3, 1.0]
  n_particles: 1000
  loose_solid_fraction: 0.30
preparation:
  confining_stress: 1.5e5
  shear_modulus: 2.9e10
  max_rate: 500.0
  tolerance: 0.005
shear:
  strain_rate: 50.0
  final_strain: 0.02
  timestep_fraction: 0.2      # the default under test, and the preparation's
  output_strain: 0.001
  checkpoint_strain: 0.02
  cs_window: 0.005
runs:
  undrained:
    methods: [CV]
    contacts: [smooth, rough]
    shear_moduli: [2.9e10, 1.46e9]
benchmark:
  stability:
    timestep_fractions: [0.1, 0.2, 0.4, 0.7, 1.0, 1.5, 2.0, 3.0, 5.0]
