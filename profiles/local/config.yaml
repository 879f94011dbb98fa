# A workstation: all local cores, keep going past a failed run, rerun half-finished jobs.
#   snakemake --profile profiles/local --configfile configs/smoke.yaml
cores: all
keep-going: true
rerun-incomplete: true
printshellcmds: true
show-failed-logs: true
