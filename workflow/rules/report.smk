# study.nc -> reports/<study>/ (figures and a page).

rule report:
    input:
        STUDY_NC,
    output:
        index=REPORT_INDEX,
    run:
        from demtriax import report
        report.make_report(Path(input[0]), Path(output.index).parent)
