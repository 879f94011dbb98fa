# Cyclic undrained loading (docs/physics.md, "Cyclic undrained loading"; beyond the paper):
# CSR-N_L curves by CV and by BM at S_r = 1.0, 0.98, 0.95 and 0.90, on K = 3 replicate samples,
# and the CRR at 15 cycles with its interval: does the BM method show liquefaction resistance
# rising as S_r falls below 1, as partly saturated sand does in the laboratory?
#   .venv/bin/snakemake -n --configfile configs/cyclic.yaml     # runs and predicted core-hours
#   make study CONFIG=configs/cyclic.yaml CORES=2               # results/cyclic, reports/cyclic
# The scale 2 cores allow: the smoke study's grading (the paper's curve cut to 0.3-1.0 mm),
# N = 600, at the paper's sigma'_0 = 150 kPa and G = 29 GPa.  The samples are prepared with
# friction 0.12 (runs.cyclic.friction_prep; frictionless preparation gives a dense sample whose
# pore pressure hardly rises in 30 cycles, friction 0.25 one that flows in the first cycle).
study: cyclic
seed: 20201224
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
  replicates: 3
preparation:
  confining_stress: 1.5e5
  shear_modulus: 2.9e10
  max_rate: 500.0
  tolerance: 0.005
shear:
  # I = 2e-4: a leg of the smallest cycles takes about 1,000 steps, some ten wave transits of
  # the cell (at I = 1e-3 it took about two); the rate floor (strain_rate) sets the pace of a
  # liquefied sample's runaway strain, where p' ~ 0
  inertial_number: 2.0e-4
  strain_rate: 2.0
  max_strain_rate: 1000.0
  final_strain: 0.25
  timestep: stiffness
  timestep_fraction: 0.2
  output_strain: 0.0025
bm: {}   # the paper's constants; runs.cyclic sets S_r per run
runs:
  cyclic:
    methods: [CV, BM]
    contacts: [smooth]
    shear_moduli: [2.9e10]
    csr: [0.12, 0.15, 0.2, 0.3]
    saturations: [1.0, 0.98, 0.95, 0.9]
    friction_prep: 0.12
    n_max: 30
