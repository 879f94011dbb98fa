# The rate benchmark on the drained path (python -m demtriax.bench.pace --config this file): the
# paper study's drained runs (configs/paper.yaml: sigma3 150-500 kPa at G = 29 GPa, 55 % of
# its predicted cost) hold I = 1e-4 with the time step from the contact stiffness.  The
# study below is their reference: a drained run at sigma3 = 150 kPa on 12 replicates of 600
# particles, quasi-static throughout (I = 1e-4 from start to end) at the fixed step
# 0.2 dt_Rayleigh.  [choice] At G = 1.46 GPa, not the paper's 29 GPa: its Rayleigh step is
# 4.5x longer, so the cost model predicts 1.6 million steps per reference run instead of
# 7.0 million (about 16 CPU-min per run at 29 GPa, 2 CPU-h for 8 replicates), which this
# benchmark's budget does not hold (configs/bench-pace-drained-g29.yaml runs it at 29 GPa on 4
# replicates).  Its variants are the paper study's drained mode, the stiffness step, alone
# and at I = 2e-4 and 4e-4 (the preparations are stationary for 9.5 /s in every variant).
#   .venv/bin/python -m demtriax.bench.pace --config configs/bench-pace-drained.yaml \
#       --out reports/bench-pace-drained
study: bench-pace-drained
seed: 20200401
lammps:
  ranks: 1
  neighbor: bin
material:
  density: 2675
  poisson_ratio: 0.2
  friction_prep: 0.0
  friction_shear: 0.25
  local_damping: 0.2
sample:
  psd_mm: [[0.1, 0], [0.2264, 10], [0.297, 30], [0.516, 50], [0.680, 60], [1.0, 100]]
  size_range_mm: [0.3, 1.0]
  n_particles: 600
  loose_solid_fraction: 0.30
  replicates: 12
preparation:
  confining_stress: 1.5e5
  shear_modulus: 2.9e10
  max_rate: 500.0
  tolerance: 0.005
  # every variant shears from the same prepared states: stationary as the smoke study's
  # (the rate that holds I = 9e-4 at 150 kPa in these samples, 9.5 /s)
  stationary_rate: 9.5
shear:
  inertial_number: 1.0e-4
  strain_rate: 0.5
  max_strain_rate: 1000.0
  timestep: rayleigh
  timestep_fraction: 0.2
  final_strain: 0.25
  output_strain: 0.0025
  cs_window: 0.10
  cs_rate_tol: 0.05
  cs_e_tol: 0.002
  stop_at_cs: false
bm: {}
runs:
  drained:
    sigma3: [1.5e5]
    shear_modulus: 1.46e9
benchmark:
  pace:
    # a knob is harmless when the 95 % interval of its paired error contains zero and its
    # half-width is at most this (relative to the reference's mean)
    tolerance: 0.05
    variants:
      # the paper study's drained runs
      stiffness: {shear.timestep: stiffness, shear.timestep_safety: 1.0}
      # the same at a faster rate: I = 2e-4 and 4e-4 (the undrained runs' benchmark found
      # 2e-4 harmless; the drained paths had none above 1e-4)
      stiffness-i2e-4: {shear.timestep: stiffness, shear.timestep_safety: 1.0, shear.inertial_number: 2.0e-4}
      stiffness-i4e-4: {shear.timestep: stiffness, shear.timestep_safety: 1.0, shear.inertial_number: 4.0e-4}
