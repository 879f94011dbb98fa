# Per replicate: the loose random packing, then its preparations (the packing compressed to
# sigma'_0 with one contact law and G, to a stationary state; the runs with that law and G
# start from it).  Each job gets its stage's settings (demtriax.plan.stages) as its params and
# nothing else from the config.

rule make_sample:
    output:
        data=f"{RES}/samples/r{{replicate}}/loose.data",
        info=f"{RES}/samples/r{{replicate}}/loose.json",
    params:
        settings=lambda wc: settings_param(dtx_stages.sample_settings(CFG, int(wc.replicate))),
    run:
        from demtriax import runner
        runner.make_sample(settings_of(params), Path(output.data), Path(output.info))


rule prepare:
    input:
        data=rules.make_sample.output.data,
        info=rules.make_sample.output.info,
        plugin=PLUGIN,
    output:
        restart=f"{RES}/samples/r{{replicate}}/{{prep}}.restart",
        data=f"{RES}/samples/r{{replicate}}/{{prep}}.data",
        info=f"{RES}/samples/r{{replicate}}/{{prep}}.json",
    params:
        settings=lambda wc: settings_param(dtx_stages.prepare_settings(CFG, wc.prep)),
    log:
        f"{RES}/logs/r{{replicate}}/prepare-{{prep}}.log",
    threads: dtx_resources.cpus(CFG)
    resources:
        # ranks, CPUs, memory, wall time, partition/account (demtriax/plan/resources.py)
        **dtx_resources.rule_resources(CFG, "prepare"),
    run:
        from demtriax import runner
        runner.prepare(settings_of(params), Path(input.data), Path(input.info),
                       Path(input.plugin), Path(output.restart), Path(output.data),
                       Path(output.info), Path(log[0]),
                       ranks=dtx_resources.ranks_for(CFG, threads), slurm=SLURM)
