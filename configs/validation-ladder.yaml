# The N-convergence ladder of the validation study (configs/validation.yaml): four of its runs
# at three particle counts, K replicates each, to show how the ensemble means and intervals of
# p'_cs, the three paired ratios (reduced G/G, BM/CV, rough/smooth) and M move with N toward
# the paper's cell (N = 28,309).
#   make ladder CORES=2           # every rung, then reports/validation-ladder/
# Each rung is a study of its own: the base config with the rung's N, replicates and runs
# (results/validation-n<N>/, resumable like any study); the rung whose N, replicates and runs
# the base study already has is the base study itself (results/validation/).
# What it trades: N starts at 4,200, the smallest count whose cell is 4 d_max across with the
# paper's grading (demtriax.plan.study); 8,400 doubles it (a cell 1.26x wider) and costs about
# twice as much per step.  The paper's 28,309 is beyond 2 cores (see docs/validation.md).
ladder: validation-ladder
base: validation.yaml            # relative to this file
n_particles: [4200, 6000, 8400]
replicates: 3
runs:
  undrained:
    - {methods: [CV], contacts: [smooth, rough], shear_moduli: [2.9e10]}
    - {methods: [BM], contacts: [smooth], shear_moduli: [2.9e10]}
    - {methods: [CV], contacts: [smooth], shear_moduli: [1.46e9]}
