# The preparation at the paper's N = 28,309 (configs/bench-prep.yaml with the paper's
# particle count, one sample, on 2 ranks, and the default preparation, its preload
# included): the steps and wall time of a preparation at each G beside the cost model's
# prediction (docs/performance.md, "Preparation: the preload"). The preparations alone:
#   .venv/bin/snakemake --cores 2 results/bench-prep-n28309/samples/r0/smooth-G2.9e10.json \
#       results/bench-prep-n28309/samples/r0/smooth-G1.46e9.json \
#       --configfile configs/bench-prep-n28309.yaml
# and the CV shear from each (one sample: no interval; not run yet):
#   make study CONFIG=configs/bench-prep-n28309.yaml CORES=2
study: bench-prep-n28309
seed: 20200401
lammps:
  ranks: 2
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
  replicates: 1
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
runs:
  undrained:
    methods: [CV]
    contacts: [smooth]
    shear_moduli: [2.9e10, 1.46e9]
