# The fan-out: every run of the run table, once per replicate, from that replicate's
# preparation of the run's contact law and G.  A job gets its settings
# (demtriax.plan.stages.shear_settings: the run, its replicate and the fields of the config it
# reads) as its params, and nothing else from the config.

rule shear:
    input:
        restart=lambda wc: f"{RES}/samples/r{wc.replicate}/{RUNS[wc.run]['preparation']}.restart",
        info=lambda wc: f"{RES}/samples/r{wc.replicate}/{RUNS[wc.run]['preparation']}.json",
        plugin=PLUGIN,
    output:
        nc=f"{RES}/runs/{{run}}/r{{replicate}}.nc",
        meta=f"{RES}/runs/{{run}}/r{{replicate}}.json",
        series=f"{RES}/runs/{{run}}/r{{replicate}}.series.txt",
    params:
        settings=lambda wc: settings_param(
            dtx_stages.shear_settings(CFG, RUNS[wc.run], int(wc.replicate))),
    log:
        f"{RES}/logs/r{{replicate}}/{{run}}.log",
    threads: dtx_resources.cpus(CFG)
    resources:
        # ranks, CPUs, memory, wall time (per run), partition/account (demtriax/plan/resources.py)
        **dtx_resources.rule_resources(CFG, "shear", RUNS),
    run:
        from demtriax import runner
        runner.shear(settings_of(params), Path(input.restart), Path(input.info),
                     Path(input.plugin), Path(output.nc), Path(output.series), Path(log[0]),
                     ranks=dtx_resources.ranks_for(CFG, threads), slurm=SLURM)
