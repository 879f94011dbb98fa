# The default study: the same kinds of run as paper.yaml at reduced scale, so that
# `snakemake --cores 2` finishes it in minutes on a 2-core laptop.
# What it trades away (see docs/smoke-study.md):
#   - N = 600 particles instead of 28,309 (a cell about 4.2 d_max across), on 3 replicate
#     samples: what fits in 10 minutes on 2 cores (docs/smoke-study.md);
#   - sizes 0.3-1.0 mm instead of 0.1-1.0 mm (the fines below 0.3 mm are cut, so
#     the smallest particle, and with it the time step, is 3x larger);
#   - an inertial number of 9e-4 instead of the paper's ~7e-5 at 150 kPa (the quasi-static
#     limit it keeps to is 7.9e-5), held while p' changes (docs/performance.md "Fewer steps");
#   - final axial strain 0.25 as in the paper, every run to the end: at this N the trend
#     test cannot tell a stationary window from a drifting one before then (docs/performance.md
#     "Stopping at critical state"), and a 10 % window instead of 5 %.
study: smoke
seed: 20200401
lammps:
  ranks: 1
  neighbor: bin
material:
  density: 2675          # kg/m3
  poisson_ratio: 0.2
  friction_prep: 0.0     # dense sample
  friction_shear: 0.25
  local_damping: 0.2
sample:
  # (diameter mm, % passing by mass): the curve through the paper's D10..D60, Cu, Cc
  psd_mm: [[0.1, 0], [0.2264, 10], [0.297, 30], [0.516, 50], [0.680, 60], [1.0, 100]]
  size_range_mm: [0.3, 1.0]
  n_particles: 600
  loose_solid_fraction: 0.30
  replicates: 3           # every run on 3 samples (seeds 20200401, +1, +2): means with intervals
preparation:
  confining_stress: 1.5e5   # sigma'_0 [Pa]
  shear_modulus: 2.9e10     # G of the drained and constant-p' runs [Pa]
  max_rate: 500.0
  tolerance: 0.005
shear:
  # the axial rate holds the inertial number at 9e-4 (under the 1e-3 this scale keeps to;
  # about 11 /s at 150 kPa, 250 /s at 50 MPa), between 5 and 1000 /s
  inertial_number: 9.0e-4
  strain_rate: 5.0
  max_strain_rate: 1000.0
  final_strain: 0.25
  # the time step from the contact stiffness (1.0 x min sqrt(m/K)), never above the
  # Rayleigh step; it starts from timestep_fraction x dt_Rayleigh
  timestep: stiffness
  timestep_fraction: 0.2
  output_strain: 0.0025
  # critical state: the means over the last 10 % of axial strain; reached when the 95 %
  # interval of the trend of p' and q over that window lies within 5 % per 1 % of strain
  # (of e within 0.002 per 1 %, on the paths whose volume moves). The defaults (5 %, 2 %)
  # are for samples large enough to resolve them; 600 particles fluctuate too much.
  cs_window: 0.10
  cs_rate_tol: 0.05
  cs_e_tol: 0.002
  stop_at_cs: false
  cs_min_strain: 0.15     # with stop_at_cs: the crushing comparison is at 15 %
bm: {}   # the paper's constants and its air-volume criterion (workflow/schemas/config.schema.yaml)
# Crushing at reduced scale (physics.md section 5; defaults in demtriax/physics/crushing.py). With the
# paper's sigma_0 = 760 MPa (at d0 = 1.29 mm) this sample hardly crushes: its p' stays near
# 50 MPa (paper ~95 MPa) and contact forces scale with p' d^2, on smaller particles. So
# sigma_0 is cut to 1/10 here so that crushing actually happens. The fines are r_lim = 0.15 mm,
# the sample's smallest radius, as the paper's 50 um is its smallest radius: the time step
# stays that of the sample (50 um would cut it 3x).
crushing:
  sigma0_Pa: 7.6e7
  comminution_radius_m: 1.5e-4
runs:
  undrained:
    methods: [CV, BM]
    contacts: [smooth, rough]
    shear_moduli: [2.9e10, 1.46e9]
  drained:
    sigma3: [1.5e5, 3.0e5, 5.0e5]
  constant_p:
    p: [4.0e7, 4.7e7]
  crushing:               # beside its uncrushed twin cv-smooth-G2.9e10
    method: CV
    contact: smooth
    shear_modulus: 2.9e10
