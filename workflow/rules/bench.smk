# Benchmarks of the workflow itself (a config's `benchmark:` section), e.g.
#   snakemake --cores 2 --configfile configs/bench-stability.yaml

if BENCH_STABILITY:
    from demtriax.bench import stability as dtx_stab

    # case (run, knob, value) -> the job it comes from; a case with the run's own settings
    # is its baseline job <run>-default, run once (demtriax/bench/stability.py)
    STABILITY_CASES = dtx_stab.stability_cases(CFG, RUNS)
    STABILITY_JOBS = dtx_stab.stability_jobs(STABILITY_CASES)
    STABILITY_KNOBS = [k for k in dtx_stab.KNOBS
                       if any(c["knob"] == k for c in STABILITY_CASES.values())]
    STABILITY_DIR = f"{RES}/bench/stability"

    localrules: bench_stability_report

    # a shell job (a thread of this Snakemake, one Python process) costs less than a
    # spawned `run:` job: most cases take a few seconds.  Its params are what the case runs
    # with (the run's shear settings with the knob's overrides): a new sweep value reruns
    # no other case.
    rule bench_stability_case:
        input:
            restart=lambda wc: (f"{RES}/samples/r0/"
                                f"{RUNS[STABILITY_JOBS[wc.case]['run']]['preparation']}.restart"),
            info=lambda wc: (f"{RES}/samples/r0/"
                             f"{RUNS[STABILITY_JOBS[wc.case]['run']]['preparation']}.json"),
            plugin=PLUGIN,
        output:
            f"{STABILITY_DIR}/{{case}}.json",
        log:
            lmp=f"{RES}/logs/bench/{{case}}.log",
            py=f"{RES}/logs/bench/{{case}}.py.log",
        params:
            settings=lambda wc: settings_param(dtx_stab.case_settings(
                CFG, RUNS[STABILITY_JOBS[wc.case]["run"]], STABILITY_JOBS[wc.case]["knob"],
                STABILITY_JOBS[wc.case]["value"])),
            run_g=lambda wc: repr(RUNS[STABILITY_JOBS[wc.case]["run"]]["shear_modulus"]),
            knob=lambda wc: (f"--knob {STABILITY_JOBS[wc.case]['knob']} "
                             f"--value {STABILITY_JOBS[wc.case]['value']!r}"
                             if STABILITY_JOBS[wc.case]["knob"] else ""),
        wildcard_constraints:
            case="|".join(re.escape(c) for c in STABILITY_JOBS),
        shell:
            "{sys.executable} -m demtriax.bench.stability case --settings {params.settings:q}"
            " {params.knob} --run-shear-modulus {params.run_g} --restart {input.restart}"
            " --info {input.info} --plugin {input.plugin} --out {output} --log {log.lmp}"
            " > {log.py} 2>&1 || {{ cat {log.py} >&2; exit 1; }}"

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
            dtx_stab.stability_report(STABILITY_CASES, [Path(p) for p in input],
                                      Path(output[0]).parent)
