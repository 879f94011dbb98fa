# demtriax: undrained triaxial DEM parameter studies around LAMMPS.
#
#   snakemake --cores 2 --configfile configs/smoke.yaml      # the default study
#   snakemake -n --configfile configs/paper.yaml             # dry run of the full study
#
# The stages are in workflow/rules/*.smk; the code they call is the Python
# package workflow/demtriax (importable without Snakemake, tested on its own).

import sys
from pathlib import Path

sys.path.insert(0, str(Path(workflow.basedir) / "workflow"))

include: "workflow/rules/common.smk"
include: "workflow/rules/styles.smk"
include: "workflow/rules/sample.smk"
include: "workflow/rules/shear.smk"
include: "workflow/rules/gather.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/bench.smk"
include: "workflow/rules/bench_accuracy.smk"

# Under a cluster executor (profiles/slurm) these cheap steps run on the submitting
# host; only the LAMMPS jobs (prepare, shear) are submitted.
localrules: all, build_styles, make_sample, gather, report


rule all:
    default_target: True
    input:
        # a benchmark config's product is its benchmark report; a study's, its study.nc and report
        [f"{REPORTS}/index.md"] if BENCH_STABILITY or BENCH_ACCURACY else [STUDY_NC, REPORT_INDEX],


onerror:
    # the runs that finished are still gathered: study.nc lists the others as
    # missing, with the cause from each one's log
    from demtriax import runner
    try:
        nc = runner.gather_available(sorted(RUNS), REPLICATES, Path(RES), {
            **_study_attrs(), "incomplete": "yes: some runs failed or did not run"})
        if nc:
            print(f"gathered the finished runs into {nc}; missing runs and causes are in its "
                  "attributes missing_runs and missing_run_causes")
    except Exception as exc:  # never hide the original failure
        print(f"could not gather the finished runs: {exc}")
