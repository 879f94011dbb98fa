# The fan-out: every run of the run table starts from the one prepared sample.
# A run's job gets its settings (demtriax.stages.shear_settings: the run and the fields
# of the config it reads) as its params, and nothing else from the config.

rule shear:
    input:
        data=rules.prepare.output.data,
        info=rules.prepare.output.info,
        plugin=PLUGIN,
    output:
        nc=f"{RES}/runs/{{run}}.nc",
        meta=f"{RES}/runs/{{run}}.json",
        series=f"{RES}/runs/{{run}}.series.txt",
    params:
        settings=lambda wc: settings_param(dtx_stages.shear_settings(CFG, RUNS[wc.run])),
    log:
        f"{RES}/logs/{{run}}.log",
    threads: CFG["lammps"]["ranks"]
    resources:
        # ranks, CPUs, memory, wall time (per run), partition/account (demtriax/resources.py)
        **dtx_resources.rule_resources(CFG, "shear", RUNS),
    run:
        from demtriax import runner
        runner.shear(settings_of(params), Path(input.data), Path(input.info),
                     Path(input.plugin), Path(output.nc), Path(output.series), Path(log[0]),
                     ranks=threads, slurm=SLURM)
