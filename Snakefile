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


rule all:
    default_target: True
    input:
        STUDY_NC,
        REPORT_INDEX,
