# The validation's CV smooth 29 GPa run at the paper's rate limit, I = 1e-4 (the validation
# study runs at 9e-4): does the run reach critical state by 25 % when it is sheared nine
# times slower?  The same sample settings as configs/validation.yaml (the paper's grading,
# N = 4,200, K = 3), its own preparations.
#   make study CONFIG=configs/validation-slow.yaml CORES=2     # results/validation-slow/
study: validation-slow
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
  inertial_number: 1.0e-4
  strain_rate: 5.0
  max_strain_rate: 1000.0
  final_strain: 0.25
  timestep: stiffness
  timestep_fraction: 0.2
  output_strain: 0.0025
  cs_window: 0.05
runs:
  undrained:
    methods: [CV]
    contacts: [smooth]
    shear_moduli: [2.9e10]
