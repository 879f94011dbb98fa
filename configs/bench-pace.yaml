# Fewer steps at the same accuracy: how far the rate that holds an inertial number and the
# time step from the contact stiffness move the critical state, on replicate ensembles.
# The study below is the reference (variant `reference`): the smoke scene's undrained runs
# (CV and BM, smooth, both G; 600 particles on 16 replicates) quasi-static throughout, the
# axial rate holding I = 1e-4 from start to end, at the fixed step 0.2 dt_Rayleigh.  Each
# variant runs it again with its overrides (demtriax/bench/pace.py); its errors are
# paired differences from the reference, replicate by replicate (the same samples).
#   .venv/bin/python -m demtriax.bench.pace           (report: reports/bench-pace/)
study: bench-pace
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
  replicates: 16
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
  undrained:
    methods: [CV, BM]
    contacts: [smooth]
    shear_moduli: [2.9e10, 1.46e9]
benchmark:
  pace:
    # a knob is harmless when the 95 % interval of its paired error contains zero and its
    # half-width is at most this (relative to the reference's mean)
    tolerance: 0.05
    variants:
      # the smoke study's defaults (configs/smoke.yaml): both devices at once
      smoke-defaults: {shear.inertial_number: 9.0e-4, shear.strain_rate: 5.0,
                       shear.timestep: stiffness, shear.timestep_safety: 1.0}
      # twice and three times the reference's I, with the stiffness step (2e-4: the paper
      # study's undrained runs)
      I2e-4-stiffness: {shear.inertial_number: 2.0e-4, shear.strain_rate: 1.0,
                        shear.timestep: stiffness, shear.timestep_safety: 1.0}
      I3e-4-stiffness: {shear.inertial_number: 3.0e-4, shear.strain_rate: 1.5,
                        shear.timestep: stiffness, shear.timestep_safety: 1.0}
      # each device alone; the stiffness step at I = 1e-4 is the paper study's drained,
      # constant-p' and crushing runs.  Its report's realisation ran with the overlap limit
      # at 1.0, now the default (the other variants ran at the earlier 0.3, which stopped none
      # of their runs): at 0.3 one of its runs stopped at eps_a = 0.23 on a fine pinched
      # quasi-statically to 30 % of its radius (docs/performance.md)
      I9e-4: {shear.inertial_number: 9.0e-4, shear.strain_rate: 5.0}
      stiffness: {shear.timestep: stiffness, shear.timestep_safety: 1.0,
                  shear.overlap_limit: 1.0}
