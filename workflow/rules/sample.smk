# One sample per study: the loose random packing, then its isotropic compression.
# Each job gets its stage's settings (demtriax.stages) as its params and nothing else
# from the config.

rule make_sample:
    output:
        data=f"{RES}/sample/loose.data",
        info=f"{RES}/sample/loose.json",
    params:
        settings=settings_param(dtx_stages.sample_settings(CFG)),
    run:
        from demtriax import runner
        runner.make_sample(settings_of(params), Path(output.data), Path(output.info))


rule prepare:
    input:
        data=rules.make_sample.output.data,
        info=rules.make_sample.output.info,
        plugin=PLUGIN,
    output:
        data=f"{RES}/sample/dense.data",
        info=f"{RES}/sample/dense.json",
    params:
        settings=settings_param(dtx_stages.prepare_settings(CFG)),
    log:
        f"{RES}/logs/prepare.log",
    threads: CFG["lammps"]["ranks"]
    resources:
        # ranks, CPUs, memory, wall time, partition/account (demtriax/resources.py)
        **dtx_resources.rule_resources(CFG, "prepare"),
    run:
        from demtriax import runner
        runner.prepare(settings_of(params), Path(input.data), Path(input.info),
                       Path(input.plugin), Path(output.data), Path(output.info), Path(log[0]),
                       ranks=threads, slurm=SLURM)
