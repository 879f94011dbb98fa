# study.nc -> reports/<study>/: the paper's figure set (PNG + SVG), the tables beside the
# paper's values (CSV), one self-contained report.html, report.md and index.html.
# Every figure is an output: a figure whose runs are absent is a placeholder image that
# states why (and the page says so). The PNGs, tables and report.html are report() outputs,
# so `snakemake --report report.html` collects them with their captions (workflow/report/).

from demtriax.report import figures as dtx_figures
from demtriax.core import imports as dtx_imports
from demtriax.report import page as dtx_report

report: "../report/workflow.rst"

REFERENCE_VALUES = str(Path(workflow.basedir) / "configs" / "reference" / "keishing2020.yaml")
# the report reruns when any of its code changes: every module of the package it imports,
# at any depth (read from the source, demtriax/core/imports.py), and its page template
REPORT_CODE = dtx_imports.code_files("demtriax.report.page") + sorted(
    str(p) for p in (Path(workflow.basedir) / "workflow" / "demtriax" / "report" / "templates").iterdir())

_FIGURE_OUTPUTS = {}
for _spec in dtx_figures.FIGURES:
    _FIGURE_OUTPUTS[f"png_{_spec.key}"] = report(
        f"{REPORTS}/{_spec.stem}.png", caption=f"../report/{_spec.key}.rst",
        category=_spec.category, labels={"figure": f"Fig. {_spec.number}", "title": _spec.title})
    _FIGURE_OUTPUTS[f"svg_{_spec.key}"] = f"{REPORTS}/{_spec.stem}.svg"
_TABLE_OUTPUTS = {
    f"table_{_key}": report(f"{REPORTS}/table_{_key}.csv", caption=f"../report/table_{_key}.rst",
                            category="Tables", labels={"table": _key})
    for _key in dtx_report.TABLE_KEYS
}


rule report:
    input:
        nc=STUDY_NC,
        reference=REFERENCE_VALUES,
        code=REPORT_CODE,
        # Fig. 1 draws the K_f law from the study's own plugin build
        plugin=PLUGIN,
    output:
        **_FIGURE_OUTPUTS,
        **_TABLE_OUTPUTS,
        html=report(f"{REPORTS}/report.html", caption="../report/report_html.rst",
                    category="Study report", labels={"page": "report.html"}),
        md=f"{REPORTS}/report.md",
        index=REPORT_INDEX,
    run:
        dtx_report.make_report(Path(input.nc), Path(output.index).parent,
                               reference=Path(input.reference), plugin=Path(input.plugin))
