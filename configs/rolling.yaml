# Rolling resistance and M (physics.md section 10): the validation study's scene (N = 4,200,
# the paper's grading, K = 3 replicates, the same samples and preparations), drained runs at
# sigma'_3 = 300 kPa for mu_roll in {0, 0.05, 0.1, 0.2, 0.3}, and CV runs of smooth spheres
# at G = 29 and 1.46 GPa without rolling and at mu_roll = 0.2 and 0.3 (about where phi_cs
# reaches 30 degrees); M with its interval per
# mu_roll and the mu_roll at phi_cs = 30 degrees go to the report (rolling_* attributes of
# study.nc, Fig. S5 and its table) and docs/validation.md.
# [choice] One drained stress, not three: the three cost 5.5 core-hours predicted (2.7 h on
# 2 cores), one 1.9 (M is a ratio, the same at each stress in the paper's runs; add 1.5e5
# and 5.0e5 to sigma3 to test that).
#   snakemake -n --configfile configs/rolling.yaml      # the cost model's prediction
#   make study CONFIG=configs/rolling.yaml CORES=2      # results/rolling, reports/rolling
# The rolling spring is k_roll = 1.0 k_t (incremental, as the tangential spring), with no
# dashpot; rolling acts only while shearing (never in the preparation or a consolidation).
# The runs at mu_roll = 0 are the validation study's drained runs (same settings).
study: rolling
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
  rolling:            # the rolling sweep's other constants (physics.md section 10)
    stiffness: 1.0    # k_roll = 1.0 k_t of the contact
    stiffness_of: tangential
    damping: 0.0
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
    rolling_frictions: [0.0, 0.2, 0.3]
  drained:
    sigma3: [3.0e5]
    rolling_frictions: [0.0, 0.05, 0.1, 0.2, 0.3]
