# The preparation benchmark (python -m demtriax.bench.prep --config this file): the paper's
# grading at N = 4,200 (configs/validation.yaml's sample, material and shear) on 10 replicate
# samples.  The study itself is the reference preparation, the one every study used before
# preparation.preload_ratio (compression to sigma'_0 alone); each variant prepares the same
# loose samples with its overrides.  From each start a CV smooth shear at G = 29 GPa and at
# 1.46 GPa (the preparations of both G are timed), to 25 % as the validation study shears.
# Every comparison is paired, sample by sample: e0, Z0, Z_m0, the deviatoric fabric and the
# mean overlap at the start, p'_cs, q_cs, M_cs of the shear, and the steps and CPU time of
# the preparations.
# The default preparation.preload_ratio, auto, is the variant preload10 at 29 GPa (k = 10.0)
# and the reference at 1.46 GPa (no preload).
#   .venv/bin/python -m demtriax.bench.prep --config configs/bench-prep.yaml \
#       --out reports/bench-prep
# (with --config configs/bench-prep-n8400.yaml as well for the steps' growth with N)
study: bench-prep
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
  replicates: 10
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
