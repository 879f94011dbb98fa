# The validation's CV smooth runs (29 and 1.46 GPa) sheared on to 50 % with stop_at_cs: at what
# strain does each replicate pass the critical-state test, if at all?  The sample settings of
# configs/validation.yaml (the paper's grading, N = 4,200, K = 3, I = 9e-4); its own
# preparations (final_strain 0.5 halves the creep the stationarity test allows).
#   make study CONFIG=configs/validation-cs50.yaml CORES=2     # results/validation-cs50/
study: validation-cs50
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
  final_strain: 0.5
  stop_at_cs: true
  timestep: stiffness
  timestep_fraction: 0.2
  output_strain: 0.0025
  cs_window: 0.05
  # shear.overlap_limit stays at its default (1.0): a fine of r = 0.05 mm pinched between
  # the largest particles is squeezed to 30 % of its radius at p' = 46 MPa in a CV run at
  # 29 GPa, and to 60 % at 5.3 MPa in a BM run at 1.46 GPa, at 24.75 % of strain, where the
  # mean overlap was 5.1 % of the mean radius (the paper reports below 5 %).  Hertz is far
  # outside its range there, in this study as in the paper's model.
bm: {}        # the paper's constants and its air-volume criterion
crushing: {}  # the paper's constants: sigma_0 = 760 MPa at d0 = 1.29 mm, r_lim = 50 um
runs:
  undrained:
    methods: [CV]
    contacts: [smooth]
    shear_moduli: [2.9e10, 1.46e9]
