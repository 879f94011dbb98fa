# All runs -> results/<study>/study.nc and cs_summary.csv.
# study.nc also carries the config used (config_yaml), the BM constants (bm_*) for the
# report's Fig. 1 and the critical-state-line fit (csl_*, computed by netcdf_io.gather).

import yaml as _yaml


def _study_attrs():
    from demtriax import bm as dtx_bm
    attrs = {"study": STUDY, "config_hash": dtx_study.config_hash(CFG),
             "config_yaml": _yaml.safe_dump(CFG, sort_keys=False, allow_unicode=True,
                                            default_flow_style=None, width=100)}
    bm_cfg = {**dtx_bm.DEFAULTS, **(CFG.get("bm") or {})}
    for key in ("K_w", "S_r", "P_atm", "min_pressure_factor"):
        if isinstance(bm_cfg.get(key), (int, float)):
            attrs[f"bm_{key}"] = float(bm_cfg[key])
    return attrs


rule gather:
    input:
        expand(f"{RES}/runs/{{run}}.nc", run=sorted(RUNS)),
    output:
        nc=STUDY_NC,
        csv=CS_CSV,
    params:
        config_hash=dtx_study.config_hash(CFG),   # the config (written into study.nc) changed
    run:
        from demtriax import netcdf_io
        netcdf_io.gather([Path(p) for p in input], Path(output.nc), Path(output.csv),
                         expected_runs=sorted(RUNS), study_attrs=_study_attrs())
