# All runs -> results/<study>/study.nc and cs_summary.csv.
# study.nc also carries the config used (config_yaml), the BM constants (bm_*) for the
# report's Fig. 1 and the critical-state-line fit (csl_*, computed by demtriax.data.gather).

import yaml as _yaml


def _study_attrs():
    settings = dtx_stages.gather_settings(CFG)
    attrs = {"study": STUDY, "config_hash": dtx_config.digest(settings),
             "config_yaml": _yaml.safe_dump(settings, sort_keys=True, allow_unicode=True,
                                            default_flow_style=None, width=100)}
    for key in ("K_w", "S_r", "P_atm", "min_pressure_factor"):
        attrs[f"bm_{key}"] = float(CFG["bm"][key])
    return attrs


rule gather:
    input:
        run_files("nc"),
    output:
        nc=STUDY_NC,
        csv=CS_CSV,
        ensemble=ENSEMBLE_CSV,
    params:
        # gather writes the whole config into study.nc
        settings=settings_param(dtx_stages.gather_settings(CFG)),
    run:
        from demtriax import gather
        gather.gather([Path(p) for p in input], Path(output.nc), Path(output.csv),
                      Path(output.ensemble), expected_runs=sorted(RUNS),
                      replicates=REPLICATES, study_attrs=_study_attrs(),
                      final_strain=CFG["shear"]["final_strain"])
