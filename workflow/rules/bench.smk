# Benchmarks of the workflow itself (a config's `benchmark:` section), e.g.
#   snakemake --cores 2 --configfile configs/bench-stability.yaml

if BENCH_STABILITY:
    from demtriax import bench as dtx_bench

    STABILITY_CASES = dtx_bench.stability_cases(CFG, RUNS)

    rule bench_stability_case:
        input:
            data=rules.prepare.output.data,
            info=rules.prepare.output.info,
            plugin=PLUGIN,
        output:
            f"{RES}/bench/stability/{{case}}.json",
        log:
            f"{RES}/logs/bench/{{case}}.log",
        wildcard_constraints:
            case="|".join(re.escape(c) for c in STABILITY_CASES),
        run:
            c = STABILITY_CASES[wildcards.case]
            dtx_bench.run_stability_case(CFG, RUNS[c["run"]], c["f"], Path(input.data),
                                         Path(input.info), Path(input.plugin), Path(output[0]),
                                         Path(log[0]))

    rule bench_stability_report:
        input:
            expand(f"{RES}/bench/stability/{{case}}.json", case=sorted(STABILITY_CASES)),
        output:
            f"{REPORTS}/index.md",
            f"{REPORTS}/stability.png",
            f"{REPORTS}/stability.csv",
            f"{REPORTS}/stability_summary.csv",
        run:
            dtx_bench.stability_report([Path(p) for p in input], Path(output[0]).parent,
                                       CFG["shear"]["timestep_fraction"])
