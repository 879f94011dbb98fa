# One sample per study: the loose random packing, then its isotropic compression.

rule make_sample:
    output:
        data=f"{RES}/sample/loose.data",
        info=f"{RES}/sample/loose.json",
    params:
        cfg=CFG["sample"] | {"seed": CFG["seed"], "density": CFG["material"]["density"]},
    run:
        from demtriax import runner
        runner.make_sample(CFG, Path(output.data), Path(output.info))


rule prepare:
    input:
        data=rules.make_sample.output.data,
        info=rules.make_sample.output.info,
        plugin=PLUGIN,
    output:
        data=f"{RES}/sample/dense.data",
        info=f"{RES}/sample/dense.json",
    params:
        cfg=CFG["preparation"] | {"material": CFG["material"], "lammps": CFG["lammps"]},
    log:
        f"{RES}/logs/prepare.log",
    threads: CFG["lammps"]["ranks"]
    resources:
        # ranks, CPUs, memory, wall time, partition/account (demtriax/resources.py)
        **dtx_resources.rule_resources(CFG, "prepare"),
    run:
        from demtriax import runner
        runner.prepare(CFG, Path(input.data), Path(input.info), Path(input.plugin),
                       Path(output.data), Path(output.info), Path(log[0]), ranks=threads)
