# Run time against error (a config's `benchmark.accuracy`), e.g.
#   snakemake --cores 2 --configfile configs/bench-accuracy.yaml
# One sample per distinct sample and prepare settings, one job per (case, run), one
# report.  demtriax/bench/accuracy.py has the details.

if BENCH_ACCURACY:
    from demtriax.bench import accuracy as dtx_acc
    from demtriax.plan import resources as dtx_res

    ACC = dtx_acc.plan(config)           # every case config validated; stops on a bad override
    ACC_DIR = f"{RES}/bench/accuracy"
    ACC_CASES = ACC["cases"]
    ACC_RUNS = ACC["runs"]
    ACC_SAMPLE_USERS = {k: sorted(c for c, v in ACC_CASES.items() if k in v["samples"].values())
                        for k in ACC["samples"]}

    # a dry run shows the predicted cost of every case (full final strain; a run that stops
    # at critical state costs less)
    if workflow.dryrun or {"-n", "--dry-run", "--dryrun"} & set(sys.argv):
        print(dtx_acc.cost_table(ACC), file=sys.stderr)

    localrules: bench_accuracy_report

    # a sample's key is the digest of its settings (the params), shared by every case
    # that makes the same sample
    rule bench_accuracy_sample:
        input:
            plugin=PLUGIN,
        output:
            restart=f"{ACC_DIR}/samples/{{sample}}/prepared.restart",
            data=f"{ACC_DIR}/samples/{{sample}}/prepared.data",
            info=f"{ACC_DIR}/samples/{{sample}}/prepared.json",
            record=f"{ACC_DIR}/samples/{{sample}}/sample.json",
        params:
            settings=lambda wc: settings_param(ACC["samples"][wc.sample]),
        log:
            f"{RES}/logs/bench-accuracy/sample-{{sample}}.log",
        wildcard_constraints:
            sample="|".join(re.escape(s) for s in ACC["samples"]),
        threads: dtx_res.cpus(CFG)
        resources:
            **dtx_res.job_resources(CFG, "prepare"),
        run:
            dtx_acc.prepare_sample(settings_of(params), wildcards.sample, Path(input.plugin),
                                   Path(output.record).parent, Path(log[0]),
                                   ACC_SAMPLE_USERS[wildcards.sample])

    def _acc_run(wildcards, input, output, params, log):
        c = ACC_CASES[wildcards.case]
        dtx_acc.run_case(settings_of(params), wildcards.case, c["overrides"], c["knob"],
                         c["samples"][wildcards.run], Path(input.restart), Path(input.info),
                         Path(input.plugin),
                         Path(output.json), Path(output.series), Path(log[0]))

    # the reference's two runs are the longest: a rule of their own, to start them first
    for _name, _cases, _priority in (("bench_accuracy_reference_run", [dtx_acc.REFERENCE], 10),
                                     ("bench_accuracy_run",
                                      [c for c in ACC_CASES if c != dtx_acc.REFERENCE], 0)):
        rule:
            name: _name
            input:
                restart=lambda wc: (f"{ACC_DIR}/samples/"
                                    f"{ACC_CASES[wc.case]['samples'][wc.run]}/prepared.restart"),
                info=lambda wc: (f"{ACC_DIR}/samples/"
                                 f"{ACC_CASES[wc.case]['samples'][wc.run]}/prepared.json"),
                plugin=PLUGIN,
            output:
                json=f"{ACC_DIR}/runs/{{case}}/{{run}}.json",
                series=f"{ACC_DIR}/runs/{{case}}/{{run}}.series.txt",
            params:
                # what the run runs with: a change to a case's settings reruns that case alone
                settings=lambda wc: settings_param(dtx_stages.shear_settings(
                    ACC_CASES[wc.case]["config"], ACC_RUNS[wc.run])),
            log:
                f"{RES}/logs/bench-accuracy/{{case}}/{{run}}.log",
            wildcard_constraints:
                case="|".join(re.escape(c) for c in _cases),
                run="|".join(re.escape(r) for r in ACC_RUNS),
            priority: _priority
            threads: dtx_res.cpus(CFG)
            resources:
                mem_mb=lambda wc: dtx_res.job_resources(ACC_CASES[wc.case]["config"], "shear",
                                                        ACC_RUNS[wc.run])["mem_mb"],
                runtime=lambda wc: dtx_res.job_resources(ACC_CASES[wc.case]["config"], "shear",
                                                         ACC_RUNS[wc.run])["runtime"],
            run:
                _acc_run(wildcards, input, output, params, log)

    rule bench_accuracy_report:
        input:
            runs=expand(f"{ACC_DIR}/runs/{{case}}/{{run}}.json", case=sorted(ACC_CASES),
                        run=sorted(ACC_RUNS)),
            samples=expand(f"{ACC_DIR}/samples/{{sample}}/sample.json",
                           sample=sorted(ACC["samples"])),
        output:
            f"{REPORTS}/index.md",
            f"{REPORTS}/cases.csv",
            f"{REPORTS}/all_cases.png",
            f"{REPORTS}/series.png",
            expand(f"{REPORTS}/knobs_{{m}}.png", m=list(dtx_acc.MEASURES)),
        run:
            dtx_acc.accuracy_report([Path(p) for p in input.runs],
                                    [Path(p) for p in input.samples], Path(output[0]).parent,
                                    ACC["undrained"], ACC["drained"], ACC["chosen"])
