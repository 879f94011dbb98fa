# Validation against Keishing & Hanley (2020) at the scale 2 cores allow: the paper's grading
# (0.1-1.0 mm through its D10..D60, Cu 3.0, Cc 0.57; physics.md section 1), material, stress,
# friction, damping, S_r and roughness, every kind of run of the paper, on K replicates.
#   snakemake -n --configfile configs/validation.yaml     # the cost model's prediction
#   make study CONFIG=configs/validation.yaml CORES=2     # the study (results/validation/)
# The preparations are stationary by the kinetic energy of the force network (the default
# preparation.ke_of: network): at this grading about 45 % of the particles are rattlers,
# which hold almost all the kinetic energy of a static packing (docs/physics.md, Preparation).
# What it trades (the cost model, demtriax.plan.cost):
#   - N = 4,200 instead of 28,309: the smallest count whose cell (4.0 mm) is 4 d_max across
#     with the full grading (fewer particles need the fines cut, as the smoke study does);
#   - I = 9e-4 instead of the paper's limit 1e-4: the rate benchmark (reports/bench-pace/)
#     finds p'_cs, q_cs and e_cs at 9e-4 within its intervals of the 1e-4 reference and M
#     about 2 % high for CV at 29 GPa; at 1e-4 this study would take about 18 core-hours.
study: validation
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
  # shear.overlap_limit stays at its default (1.0): a fine of r = 0.05 mm pinched between
  # the largest particles is squeezed to 30 % of its radius at p' = 46 MPa in a CV run at
  # 29 GPa, and to 60 % at 5.3 MPa in a BM run at 1.46 GPa, at 24.75 % of strain, where the
  # mean overlap was 5.1 % of the mean radius (the paper reports below 5 %).  Hertz is far
  # outside its range there, in this study as in the paper's model.
bm: {}        # the paper's constants and its air-volume criterion
crushing: {}  # the paper's constants: sigma_0 = 760 MPa at d0 = 1.29 mm, r_lim = 50 um
runs:
  undrained:
    methods: [CV, BM]
    contacts: [smooth, rough]
    shear_moduli: [2.9e10, 1.46e9]
  drained:
    sigma3: [1.5e5, 3.0e5, 5.0e5]
  constant_p:
    p: [4.0e7, 4.7e7]
  crushing:
    method: CV
    contact: smooth
    shear_modulus: 2.9e10
