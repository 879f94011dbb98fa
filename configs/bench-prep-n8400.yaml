# The preparation benchmark at N = 8,400 (configs/bench-prep.yaml at twice the particles, on
# 3 replicates): how the steps of each preparation grow with N.  Run with
# configs/bench-prep.yaml (demtriax/bench/prep.py takes both; one report).
study: bench-prep-n8400
seed: 20200401
lammps:
  ranks: 1
  neighbor: multi
material:
  density: 2675
  poisson_ratio: 0.2
  friction_prep: 0.0
  friction_shear: 0.25
  local_damping: 0.2
sample:
  psd_mm: [[0.1, 0], [0.2264, 10], [0.297, 30], [0.516, 50], [0.680, 60], [1.0, 100]]
  n_particles: 8400
  loose_solid_fraction: 0.30
  replicates: 3
preparation:
  confining_stress: 1.5e5
  shear_modulus: 2.9e10
  # the reference: no preload (whatever the schema's default)
  preload_ratio: 1.0
shear:
  inertial_number: 9.0e-4
  strain_rate: 5.0
  max_strain_rate: 1000.0
  final_strain: 0.25
  timestep: stiffness
  timestep_fraction: 0.2
  output_strain: 0.0025
  cs_window: 0.05
bm: {}
runs:
  undrained:
    methods: [CV]
    contacts: [smooth]
    shear_moduli: [2.9e10, 1.46e9]
benchmark:
  prep:
    tolerance: 0.05
    e0_tolerance: 0.005
    fabric_tolerance: 0.01
    variants:
      preload10: {preparation.preload_ratio: 10.0}
