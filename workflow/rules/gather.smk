# All runs -> results/<study>/study.nc and cs_summary.csv.

rule gather:
    input:
        expand(f"{RES}/runs/{{run}}.nc", run=sorted(RUNS)),
    output:
        nc=STUDY_NC,
        csv=CS_CSV,
    run:
        from demtriax import netcdf_io, study
        netcdf_io.gather([Path(p) for p in input], Path(output.nc), Path(output.csv),
                         expected_runs=sorted(RUNS),
                         study_attrs={"study": STUDY, "config_hash": study.config_hash(CFG)})
