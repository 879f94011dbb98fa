# BM sensitivity: how the BM runs' volume change, p'_cs and BM/CV p'_cs (paired, per
# replicate) move with the bound on the dilatancy rate D, the degree of saturation S_r, the
# air-volume criterion, the 1/2 of Appendix A and the time step.  The study below (the smoke
# scene's CV and BM runs, smooth, both G, 5 replicates) is the variant `default`: the
# paper's constants with its air-volume criterion.  Each variant runs it again with its
# overrides; a variant that changes only bm.* reruns only the BM runs.
#   .venv/bin/python -m demtriax.bench.bm            (report: reports/bench-bm/)
study: bench-bm
seed: 20200401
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
  replicates: 5
preparation:
  confining_stress: 1.5e5
  shear_modulus: 2.9e10
  max_rate: 500.0
  tolerance: 0.005
shear:
  strain_rate: 50.0
  final_strain: 0.25
  timestep_fraction: 0.2
  output_strain: 0.0025
  cs_window: 0.10
  cs_rate_tol: 0.05
  cs_e_tol: 0.002
  stop_at_cs: false
bm: {}
runs:
  undrained:
    methods: [CV, BM]
    contacts: [smooth]
    shear_moduli: [2.9e10, 1.46e9]
benchmark:
  bm:
    variants:
      # the bound alone (no air criterion): D over the issue's range
      D0.05: {bm.max_dilatancy_rate: 0.05, bm.air_volume_criterion: false}
      D0.1: {bm.max_dilatancy_rate: 0.1, bm.air_volume_criterion: false}
      D0.2: {bm.max_dilatancy_rate: 0.2, bm.air_volume_criterion: false}
      D0.3: {bm.max_dilatancy_rate: 0.3, bm.air_volume_criterion: false}
      # where the fluid law takes over: a bound that never acts, with and without the 1/2
      D10: {bm.max_dilatancy_rate: 10.0, bm.air_volume_criterion: false}
      D10-ctf1: {bm.max_dilatancy_rate: 10.0, bm.air_volume_criterion: false,
                 bm.continuous_time_factor: 1.0}
      # S_r and the 1/2 under an active bound: no effect expected
      D0.2-Sr0.9: {bm.max_dilatancy_rate: 0.2, bm.air_volume_criterion: false, bm.S_r: 0.9}
      D0.2-Sr1.0: {bm.max_dilatancy_rate: 0.2, bm.air_volume_criterion: false, bm.S_r: 1.0}
      D0.2-ctf1: {bm.max_dilatancy_rate: 0.2, bm.air_volume_criterion: false,
                  bm.continuous_time_factor: 1.0}
      # S_r with the paper's criterion (the default): the air volume sets the dilation
      Sr0.9: {bm.S_r: 0.9}
      Sr0.98: {bm.S_r: 0.98}
      Sr1.0: {bm.S_r: 1.0}
      # the time step halved and doubled at the default
      f0.1: {shear.timestep_fraction: 0.1}
      f0.4: {shear.timestep_fraction: 0.4}
