# Run time against error at a fixed rate and time step (single realizations; the rate that
# holds an inertial number and the stiffness time step: configs/bench-pace.yaml, on
# ensembles): how far each setting that makes the smoke study cheap moves its
# critical-state results (M_cs, p'_cs, q_peak, e_cs) from a conservative reference, and what
# it saves.  Every case runs the study's two runs (undrained CV and drained, below) with its
# overrides on top of the study's own settings, which are the smoke defaults (case
# `baseline`); each knob is varied alone.  Report: reports/bench-accuracy/.
#   snakemake --cores 2 --configfile configs/bench-accuracy.yaml
study: bench-accuracy
seed: 20200401
lammps:
  ranks: 1
  neighbor: bin
# the smoke scene (configs/smoke.yaml) at 1000 particles, one sample per case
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
shear:                     # the smoke study's shearing, with the default stop at critical state
  strain_rate: 50.0
  final_strain: 0.25
  timestep_fraction: 0.2
  output_strain: 0.0025
  cs_window: 0.05
  cs_rate_tol: 0.02
  cs_e_tol: 0.002
  stop_at_cs: true
  cs_min_strain: 0.15
runs:
  undrained:               # p'_cs, q_peak and q/p' at critical state
    methods: [CV]
    contacts: [smooth]
    shear_moduli: [2.9e10]
  drained:                 # e_cs and q/p' at critical state
    sigma3: [1.5e5]
benchmark:
  accuracy:
    # f = 0.1, a strain rate as low as the budget allows (about 20 CPU-minutes for its two
    # runs) and the full 25 % of axial strain: the undrained run's inertial number falls
    # below 1e-4 once p' has risen; the drained run stays near 150 kPa and above it (the
    # report says where)
    reference:
      shear.strain_rate: 8.0
      shear.timestep_fraction: 0.1
      shear.stop_at_cs: false
    cases:
      baseline: {}                                  # the smoke defaults
      rate-10: {shear.strain_rate: 10.0}            # inertial number
      rate-25: {shear.strain_rate: 25.0}
      rate-100: {shear.strain_rate: 100.0}
      f-0.1: {shear.timestep_fraction: 0.1}         # time step
      f-0.4: {shear.timestep_fraction: 0.4}
      f-0.7: {shear.timestep_fraction: 0.7}
      N-600: {sample.n_particles: 600}              # the smallest N the 4 d_max cell allows is 536
      N-2000: {sample.n_particles: 2000}
      neighbor-multi: {lammps.neighbor: multi}
      skin-0.1: {lammps.skin_fraction: 0.1}
      skin-1.0: {lammps.skin_fraction: 1.0}
      # output interval; 0.01 would leave 5 outputs in the 0.05 window (too few for its trend)
      output-0.001: {shear.output_strain: 0.001}
      output-0.005: {shear.output_strain: 0.005}
      no-stop: {shear.stop_at_cs: false}            # the full 25 % of axial strain
      seed-2: {seed: 20200402}                      # the noise floor: other samples
      seed-3: {seed: 20200403}
      combined:                                     # the cheap settings together
        lammps.neighbor: multi
        shear.output_strain: 0.005
    chosen: [baseline, combined]
