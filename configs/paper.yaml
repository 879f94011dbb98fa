# The full-scale study of Keishing & Hanley (2020): cluster work (tens of core-hours a run).
#   snakemake -n --configfile configs/paper.yaml            # what would run
#   snakemake --profile profiles/slurm --configfile configs/paper.yaml
# Sample: 28,309 spheres, 0.1-1.0 mm, D50 = 0.516 mm, Cu = 3.004, Cc = 0.573.
# [choice] The PSD through the paper's statistics gives about 60k spheres in a 10 mm
# cube, so the particle count is fixed at the paper's 28,309 and the cell follows
# (the generated cell size and grading are reported in results/paper/samples/r<k>/).
study: paper
seed: 20200401
lammps:
  ranks: 4
  neighbor: multi
material:
  density: 2675
  poisson_ratio: 0.2
  friction_prep: 0.0
  friction_shear: 0.25
  local_damping: 0.2
sample:
  psd_mm: [[0.1, 0], [0.2264, 10], [0.297, 30], [0.516, 50], [0.680, 60], [1.0, 100]]
  n_particles: 28309
  loose_solid_fraction: 0.30
  replicates: 3           # every run on 3 samples: means with 95 % intervals (the paper: one)
preparation:
  confining_stress: 1.5e5
  shear_modulus: 2.9e10
shear:
  # [choice] the axial rate holds I = 1e-4, the quasi-static limit (the paper's 1 /s is
  # I = 6.9e-5 at 150 kPa and less as p' rises); it is the reference of the rate and time
  # step benchmark (reports/bench-pace/).  0.5-100 /s.
  inertial_number: 1.0e-4
  strain_rate: 0.5
  max_strain_rate: 100.0
  final_strain: 0.25
  # the time step from the contact stiffness (1.0 x min sqrt(m/K), at most dt_Rayleigh); it
  # starts from timestep_fraction x dt_Rayleigh
  timestep: stiffness
  timestep_fraction: 0.2
  output_strain: 0.001
  cs_window: 0.05
bm: {}   # the paper's constants and its air-volume criterion (workflow/schemas/config.schema.yaml)
crushing: {}   # the paper's constants (Hanley et al. 2015; demtriax/physics/crushing.py DEFAULTS)
runs:
  undrained:
    methods: [CV, BM]
    contacts: [smooth, rough]
    shear_moduli: [2.9e10, 1.46e9]
    # [choice] twice the reference's I on the undrained runs, which the rate benchmark
    # covers (CV and BM at both G: harmless on p'_cs, q_cs, M_cs, e_cs; reports/bench-pace/);
    # the drained, constant-p' and crushing runs, on whose paths no faster I is benchmarked,
    # stay at shear.inertial_number (the stiffness step there: reports/bench-pace-drained*/)
    inertial_number: 2.0e-4
  drained:
    sigma3: [1.5e5, 3.0e5, 5.0e5]
    # [choice] the highest I the drained rate benchmark found harmless: at 1.46 GPa on 12
    # replicates harmless on p'_cs, q_cs, M_cs and e_cs (8.4x fewer steps than I = 1e-4 at
    # 0.2 dt_R); at 29 GPa on 4 replicates harmless on p'_cs and e_cs, q_cs and M_cs
    # unresolved, as they are for the earlier I = 1e-4 with the stiffness step
    # (reports/bench-pace-drained*/, docs/performance.md)
    inertial_number: 4.0e-4
  constant_p:
    p: [4.0e7, 4.7e7]
  crushing:
    method: CV
    contact: smooth
    shear_modulus: 2.9e10
