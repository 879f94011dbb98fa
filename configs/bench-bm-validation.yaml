# BM dilation at the validation scale: how BM/CV p'_cs (paired per replicate) follows the
# volume change at critical state, on the validation study's sample (the paper's grading,
# N = 4,200, K = 3, I = 9e-4; configs/validation.yaml), BM smooth 29 GPa beside its CV
# twin.  The variant `default` is the paper's constants with its air-volume criterion; the
# D variants switch the criterion off and bound the dilatancy rate |d eps_v/d eps_a| by D,
# chosen so that eps_v at critical state spans about 1 to 2.5 % (at N = 600, D = 0.05 and
# 0.1 gave 0.95 and 1.86 %: reports/bench-bm/); Sr0.9 keeps the criterion with 10 % air.
#   .venv/bin/python -m demtriax.bench.bm --config configs/bench-bm-validation.yaml \
#       --out reports/bench-bm-validation
study: bench-bm-validation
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
  n_particles: 4200
  loose_solid_fraction: 0.30
  replicates: 3
preparation:
  confining_stress: 1.5e5
  shear_modulus: 2.9e10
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
    methods: [CV, BM]
    contacts: [smooth]
    shear_moduli: [2.9e10]
benchmark:
  bm:
    variants:
      D0.05: {bm.max_dilatancy_rate: 0.05, bm.air_volume_criterion: false}
      D0.08: {bm.max_dilatancy_rate: 0.08, bm.air_volume_criterion: false}
      D0.11: {bm.max_dilatancy_rate: 0.11, bm.air_volume_criterion: false}
      D0.14: {bm.max_dilatancy_rate: 0.14, bm.air_volume_criterion: false}
      Sr0.9: {bm.S_r: 0.9}
