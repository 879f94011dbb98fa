# Stability stress test: runs of the study below are sheared (2 % axial strain, the smoke
# scene, 1000 particles) from one prepared sample with one knob moved from its default at a
# time: the time-step fraction f, the servo gain, the BM cap, the strain rate, the stiffness
# step (safety, growth, cap), the inertial number and its rate's change per update, G and the
# confining stress.  Runs that fix triax or LAMMPS stops are recorded with the cause; the
# report gives per sweep and run the stable range, the first instability and the margin of
# the default (demtriax/bench/stability.py).  Report: reports/bench-stability/.
#   snakemake --cores 2 --configfile configs/bench-stability.yaml
# (130 LAMMPS runs, about 7 CPU-minutes in all)
study: bench-stability
seed: 20200401
material:
  density: 2675
  poisson_ratio: 0.2
  friction_prep: 0.0
  friction_shear: 0.25
  local_damping: 0.2
sample:
  psd_mm: [[0.1, 0], [0.2264, 10], [0.297, 30], [0.516, 50], [0.680, 60], [1.0, 100]]
  size_range_mm: [0.3, 1.0]
  n_particles: 1000
  loose_solid_fraction: 0.30
preparation:
  confining_stress: 1.5e5
  shear_modulus: 2.9e10
  max_rate: 500.0
  tolerance: 0.005
shear:
  strain_rate: 50.0
  final_strain: 0.02
  timestep_fraction: 0.2      # the default under test, and the preparation's
  output_strain: 0.001
  checkpoint_strain: 0.02
  cs_window: 0.005
runs:
  undrained:
    methods: [CV, BM]
    contacts: [smooth, rough]
    shear_moduli: [2.9e10, 1.46e9]
  constant_p:
    p: [1.5e5]                # G of the preparation (2.9e10): 12697 shear steps, so the
                              # servo check (error > 50 % for 5000 steps) can act
benchmark:
  stability:
    # each list is a sweep; `runs` names the runs it shears (default: every run)
    timestep_fractions: [0.1, 0.2, 0.4, 1.0, 1.5, 2.0]
    gains: [0.05, 0.2, 0.5, 1.0]
    bm_dilatancy_rates: [0.05, 0.22, 1.0, 10.0, 100.0]
    strain_rates: [5, 50, 500, 5000, 50000]
    shear_moduli: [1.0e7, 2.0e7, 3.0e7, 1.0e8, 1.46e9, 1.0e10, 1.0e11]
    confining_stresses: [1.5e5, 1.0e7, 3.0e7, 3.0e8, 1.0e9]
    timestep_safeties: [0.35, 0.7, 1.0, 1.4, 2.0, 2.8]
    inertial_numbers: [1.0e-4, 1.0e-3, 1.0e-2, 5.0e-2]
    timestep_growths: [0.001, 0.01, 0.1, 0.5, 0.9]
    timestep_max_fractions: [0.5, 1.0, 1.5, 2.0]
    rate_changes: [0.0001, 0.0005, 0.002, 0.02, 0.2, 0.5, 0.9]
    # the study shears at a fixed rate: the inertial number's margin is that of the smoke
    # study's 9e-4 (configs/smoke.yaml)
    defaults: {inertial_numbers: 9.0e-4}
    runs:
      timestep_fractions: [cv-smooth-G2.9e10, cv-smooth-G1.46e9, cv-rough-G2.9e10,
                           cv-rough-G1.46e9, bm-smooth-G1.46e9]
      gains: [cv-smooth-G2.9e10, constp-p1.5e5]
      bm_dilatancy_rates: [bm-smooth-G1.46e9]
      strain_rates: [cv-smooth-G1.46e9]
      shear_moduli: [cv-smooth-G1.46e9, cv-rough-G1.46e9]
      confining_stresses: [cv-smooth-G1.46e9, constp-p1.5e5]
      timestep_safeties: [cv-smooth-G2.9e10, cv-smooth-G1.46e9, cv-rough-G2.9e10, bm-smooth-G2.9e10]
      inertial_numbers: [cv-smooth-G2.9e10, bm-smooth-G2.9e10]
      timestep_growths: [cv-smooth-G2.9e10, cv-smooth-G1.46e9]
      timestep_max_fractions: [cv-smooth-G2.9e10, cv-smooth-G1.46e9]
      rate_changes: [cv-smooth-G2.9e10, bm-smooth-G2.9e10]
