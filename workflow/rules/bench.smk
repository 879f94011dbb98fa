# Benchmarks of the workflow itself (a config's `benchmark:` section), e.g.
#   snakemake --cores 2 --configfile configs/bench-stability.yaml

if BENCH_STABILITY:
    from demtriax import bench as dtx_bench

    # case (run, knob, value) -> the job it comes from; a run's default value is its
    # baseline job <run>-default, run once (demtriax/bench.py)
    STABILITY_CASES = dtx_bench.stability_cases(CFG, RUNS)
    STABILITY_JOBS = dtx_bench.stability_jobs(STABILITY_CASES)
    STABILITY_KNOBS = [k for k in dtx_bench.KNOBS
                       if any(c["knob"] == k for c in STABILITY_CASES.values())]
    STABILITY_DIR = f"{RES}/bench/stability"

    localrules: bench_stability_config, bench_stability_report

    # the validated config the case jobs read (all but `benchmark`: a new sweep value
    # reruns no other case)
    rule bench_stability_config:
        output:
            f"{STABILITY_DIR}/config.json",
        params:
            cfg=dtx_bench.case_config(CFG),
        run:
            from demtriax import runner
            runner.write_json(Path(output[0]), params.cfg)

    # a shell job (a thread of this Snakemake, one Python process) costs less than a
    # spawned `run:` job: most cases take a few seconds
    rule bench_stability_case:
        input:
            data=rules.prepare.output.data,
            info=rules.prepare.output.info,
            plugin=PLUGIN,
            cfg=rules.bench_stability_config.output[0],
        output:
            f"{STABILITY_DIR}/{{case}}.json",
        log:
            lmp=f"{RES}/logs/bench/{{case}}.log",
            py=f"{RES}/logs/bench/{{case}}.py.log",
        params:
            run=lambda wc: STABILITY_JOBS[wc.case]["run"],
            knob=lambda wc: (f"--knob {STABILITY_JOBS[wc.case]['knob']} "
                             f"--value {STABILITY_JOBS[wc.case]['value']!r}"
                             if STABILITY_JOBS[wc.case]["knob"] else ""),
        wildcard_constraints:
            case="|".join(re.escape(c) for c in STABILITY_JOBS),
        shell:
            "{sys.executable} -m demtriax.bench case --config {input.cfg} --run {params.run}"
            " {params.knob} --dense {input.data} --info {input.info} --plugin {input.plugin}"
            " --out {output} --log {log.lmp} > {log.py} 2>&1 || {{ cat {log.py} >&2; exit 1; }}"

    rule bench_stability_report:
        input:
            expand(f"{STABILITY_DIR}/{{case}}.json", case=sorted(STABILITY_JOBS)),
        output:
            f"{REPORTS}/index.md",
            f"{REPORTS}/stability.csv",
            f"{REPORTS}/stability_summary.csv",
            *[f"{REPORTS}/stability_{k}.png" for k in STABILITY_KNOBS],
        params:
            cases=STABILITY_CASES,
        run:
            dtx_bench.stability_report(STABILITY_CASES, [Path(p) for p in input],
                                       Path(output[0]).parent)
