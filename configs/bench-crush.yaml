# The crushing benchmark (python -m demtriax.bench.crush --config this file): the paper's
# crushing run (CV, smooth, G = 29 GPa; its sigma_0 = 760 MPa, m = 4.2, d0 = 1.29 mm,
# r_lim = 50 um) at the validation scale (the paper's grading at N = 4,200, as
# configs/validation.yaml), with its uncrushed twin, on 3 replicate samples.  The study
# itself is the default variant: the schema's crushing defaults (the Aio sand line and the
# paper's max-force criterion).  The variants change crushing.* only, so only the crushing
# run reruns: each criterion with the Aio line and with the earlier Weibull-fitted line,
# Christensen's criterion with a weaker strength factor than the code family's example,
# and sigma_0 swept below the paper's; and the defaults again on 6 samples (the first 3
# shared), where 3 leave the crushed/uncrushed p' at 15 % unresolved.
#   .venv/bin/python -m demtriax.bench.crush --config configs/bench-crush.yaml \
#       --out reports/bench-crush
study: bench-crush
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
crushing: {}
runs:
  undrained:
    methods: [CV]
    contacts: [smooth]
    shear_moduli: [2.9e10]
  crushing:
    method: CV
    contact: smooth
    shear_modulus: 2.9e10
benchmark:
  crush:
    variants:
      max-force-fitted-line: {crushing.survival_slope: weibull_fit, crushing.survival_intercept: weibull_fit}
      christensen: {crushing.criterion: christensen}
      christensen-fitted-line: {crushing.criterion: christensen, crushing.survival_slope: weibull_fit, crushing.survival_intercept: weibull_fit}
      christensen-alpha0.01: {crushing.criterion: christensen, crushing.christensen_alpha: 0.01}
      sigma0-380MPa: {crushing.sigma0_Pa: 3.8e8}
      sigma0-190MPa: {crushing.sigma0_Pa: 1.9e8}
      sigma0-95MPa: {crushing.sigma0_Pa: 9.5e7}
      default-6-samples: {sample.replicates: 6}
