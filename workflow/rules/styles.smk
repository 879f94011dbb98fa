# The project's LAMMPS plugin, compiled against the installed LAMMPS into the cache of the
# checkout (build/styles/<key>/, keyed by the sources, LAMMPS and the compiler; compiled once
# under a lock, however many studies need it at once), then copied to this study's PLUGIN.

rule build_styles:
    input:
        sources=sorted(str(p) for p in (Path(workflow.basedir) / "lammps_styles").iterdir()
                       if p.is_file()),
    output:
        PLUGIN,
    params:
        settings=settings_param(dtx_stages.plugin_settings(CFG)),
        prefix=CFG["lammps"]["prefix"] or "",
        lmp=CFG["lammps"]["executable"] or "",
    log:
        f"{RES}/logs/build_styles.log",
    shell:
        "{sys.executable} -m demtriax.styles --out {output}"
        " $( [ -n '{params.prefix}' ] && echo --lammps-dir '{params.prefix}' )"
        " $( [ -n '{params.lmp}' ] && echo --lmp '{params.lmp}' ) > {log} 2>&1"
