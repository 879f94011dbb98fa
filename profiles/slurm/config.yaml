# A SLURM cluster, through snakemake-executor-plugin-slurm (pinned in requirements.txt).
#   snakemake --profile profiles/slurm --configfile configs/paper.yaml
#   snakemake -n --profile profiles/slurm --configfile configs/paper.yaml   # jobs + resources
# Each LAMMPS job (prepare, one per shear run) is one sbatch job; its resources come
# from workflow/demtriax/plan/resources.py: tasks = lammps.ranks (MPI ranks, 1 CPU each, one
# node), mem_mb, runtime [min], and slurm_partition / slurm_account from the config's
# `slurm:` section.  Without them in the config, give them here or on the command line:
#   --default-resources slurm_partition=compute slurm_account=myproject
# The cheap steps (plugin build, sample, gather, report) run on the submitting host.
# docs/cluster.md says more, also for clusters without accounting (slurmdbd).
executor: slurm
jobs: 100
# the submitting host runs the local rules one at a time (the plugin build is one of them)
local-cores: 1
keep-going: true
rerun-incomplete: true
printshellcmds: true
show-failed-logs: true
# outputs written on a compute node may show up late on the shared file system
latency-wait: 60
# Accounting on (slurmdbd, `sacct` works): the plugin's default status command, sacct.
# Accounting off: uncomment (and give no slurm_account: it cannot be checked then).
# slurm-status-command: squeue
# default-resources:
#   - slurm_partition=compute
#   - slurm_account=myproject
