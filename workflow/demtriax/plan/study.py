"""A study: its complete config and its run table.

One study = one config file.  `load_config` returns the complete config: the
schema's defaults filled in (demtriax.plan.config), the defaults that follow from
other fields written in, everything validated once, and the semantic checks a
schema cannot express.  No module fills in defaults after it.

`run_table` spells out every run of the study as run_id -> parameters; the run
id names every parameter that sets the run, so a change to a run's parameters
reruns that run alone.  The stress paths and contact laws come from
demtriax.plan.registry.

Every run exists once per replicate (sample.replicates: K samples, placement seeds
seed, seed + 1, ...).  A run starts from its replicate's preparation: the loose
packing compressed to sigma'_0 with the run's contact law and G (`preparations`);
the runs with the same law and G share it, and a drained or constant-p' run then
consolidates to its own stress.
"""

from __future__ import annotations

import math
from pathlib import Path

from demtriax.plan import registry
from demtriax.plan.config import ConfigError, complete, fmt_value, read_yaml

__all__ = ["ConfigError", "load_config", "run_table", "preparations", "replicates",
           "replicate_seed", "sample_psd", "run_timestep", "r_min"]


def sample_psd(cfg: dict):
    """The study's PSD in metres, truncated to sample.size_range_mm if given."""
    from demtriax.physics.psd import PSD  # noqa: PLC0415

    smp = cfg["sample"]
    psd = PSD.from_mm(smp["psd_mm"])
    if smp.get("size_range_mm"):
        lo, hi = smp["size_range_mm"]
        psd = psd.truncated(lo * 1e-3, hi * 1e-3)
    return psd


def _user_inputs(cfg: dict) -> None:
    """The grading from psd_csv or data_file (demtriax.plan.inputs), written into psd_mm; with
    data_file also the particle count and the file's solid fraction."""
    from demtriax.plan import inputs  # noqa: PLC0415

    smp = cfg["sample"]
    given = [k for k in ("psd_mm", "psd_csv", "data_file") if smp[k] is not None]
    if len(given) != 1:
        raise ConfigError("sample: give exactly one of psd_mm, psd_csv (a sieve-curve CSV) or "
                          f"data_file (your own sample), got {', '.join(given) or 'none'}")
    if smp["psd_csv"] is not None:
        smp["psd_mm"] = inputs.read_sieve_csv(smp["psd_csv"])
    elif smp["data_file"] is not None:
        clash = [k for k in ("n_particles", "cell_size", "loose_solid_fraction",
                             "size_range_mm") if smp[k] is not None]
        if clash:
            raise ConfigError(f"sample.data_file: {', '.join(clash)} come(s) from the data file; "
                              "leave them out")
        if smp["replicates"] != 1:
            raise ConfigError(f"sample.replicates: {smp['replicates']} replicates of one data "
                              "file would be the same sample; with data_file it must be 1")
        own = inputs.read_data_file(smp["data_file"], cfg["material"]["density"],
                                    smp["data_file_max_overlap"])
        smp["psd_mm"] = inputs.psd_points(own.diameters)
        smp["n_particles"] = own.n
        smp["loose_solid_fraction"] = own.solid_fraction
    if smp["loose_solid_fraction"] is None:
        raise ConfigError("sample.loose_solid_fraction: required (the solid fraction of the "
                          "generated loose packing, at most 0.45)")


def _derived_defaults(cfg: dict) -> None:
    """Defaults that follow from other fields (the schema says which), written in."""
    for p in registry.targeted_paths():
        sec = cfg["runs"].get(p.runs_section)
        if sec is not None and sec.get("shear_modulus") is None:
            sec["shear_modulus"] = cfg["preparation"]["shear_modulus"]


def _check_semantics(cfg: dict) -> None:
    """Checks the schema cannot express."""
    smp = cfg["sample"]
    rng = smp["size_range_mm"]
    if rng is not None and not rng[0] < rng[1]:
        raise ConfigError(f"sample.size_range_mm: d_lo must be < d_hi (got {rng})")
    try:
        sample_psd({"sample": {**smp, "size_range_mm": None}})
    except ValueError as exc:
        raise ConfigError(f"sample.psd_mm: {exc}") from exc
    try:
        psd = sample_psd(cfg)
    except ValueError as exc:
        raise ConfigError(f"sample.size_range_mm: {exc}") from exc
    if (smp["n_particles"] is None) == (smp["cell_size"] is None):
        raise ConfigError("sample: give exactly one of n_particles or cell_size")
    if smp["cell_size"] is not None and smp["cell_size"] < 4 * psd.d_max:
        raise ConfigError(f"sample.cell_size: {smp['cell_size']} m is smaller than 4 d_max = "
                          f"{4 * psd.d_max:.4g} m; give a larger cell")
    if smp["n_particles"] is not None:
        # the dense cell these particles fill (porosity ~0.37 after compression)
        from demtriax.physics.sample import DENSE_POROSITY_GUESS  # noqa: PLC0415

        solid = smp["n_particles"] / psd.number_per_solid_volume()
        side = (solid / (1.0 - DENSE_POROSITY_GUESS)) ** (1.0 / 3.0)
        if side < 4 * psd.d_max:
            raise ConfigError(
                f"sample.n_particles: {smp['n_particles']} particles fill a cell of about "
                f"{side:.3g} m, less than 4 d_max = {4 * psd.d_max:.3g} m across; give more "
                f"particles (about {math.ceil(smp['n_particles'] * (4 * psd.d_max / side) ** 3)}) "
                "or a narrower size range")
    sh = cfg["shear"]
    runs = run_table(cfg)
    held = sh["inertial_number"] is not None or any("inertial_number" in r for r in runs.values())
    if (held and sh["max_strain_rate"] is not None
            and sh["max_strain_rate"] < sh["strain_rate"]):
        raise ConfigError(f"shear.max_strain_rate: {sh['max_strain_rate']} 1/s is below "
                          f"shear.strain_rate ({sh['strain_rate']} 1/s), the lowest rate the "
                          "inertial number may set; give max_strain_rate >= strain_rate")
    if sh["small_strain_from"] is not None and sh["small_strain_from"] >= sh["output_strain"]:
        raise ConfigError(f"shear.small_strain_from: {sh['small_strain_from']} is not below "
                          f"shear.output_strain ({sh['output_strain']}), where the regular "
                          "outputs start; give a smaller strain, or null for no small-strain "
                          "outputs")
    if sh["stop_at_cs"] and sh["cs_min_strain"] > sh["final_strain"]:
        raise ConfigError(f"shear.cs_min_strain: {sh['cs_min_strain']} is beyond shear.final_strain "
                          f"{sh['final_strain']}, so stop_at_cs could never stop a run; give a "
                          "smaller cs_min_strain or set stop_at_cs: false")
    line = [cfg["crushing"][k] == "weibull_fit" for k in ("survival_slope", "survival_intercept")]
    if line[0] != line[1]:
        raise ConfigError("crushing.survival_slope, crushing.survival_intercept: give both as "
                          "numbers (the line P_s = a sigma/sigma_0,d + b) or both as weibull_fit "
                          f"(got {cfg['crushing']['survival_slope']!r} and "
                          f"{cfg['crushing']['survival_intercept']!r})")
    if not runs:
        raise ConfigError("runs: the study has no runs; give at least one of runs.undrained, "
                          + ", ".join(f"runs.{p.runs_section}" for p in registry.targeted_paths())
                          + ", runs.crushing, runs.cyclic")
    cyc = cfg["runs"].get("cyclic")
    if cyc:
        if (cyc["waveform"] == "sine") != (cyc["period"] is not None):
            raise ConfigError(f"runs.cyclic.period: {cyc['period']!r} with waveform "
                              f"{cyc['waveform']}; the sine needs its period [s] (> 0), the "
                              "triangle takes none (null)")
        if cyc["saturations"] is not None and "BM" not in cyc["methods"]:
            raise ConfigError("runs.cyclic.saturations: only BM runs have a degree of "
                              "saturation; add BM to runs.cyclic.methods or leave "
                              "saturations out")
        if cyc["max_strain"] <= 0.5 * cyc["double_amplitude_strain"]:
            raise ConfigError(f"runs.cyclic.max_strain: {cyc['max_strain']} would end a run "
                              "before the double-amplitude threshold "
                              f"({cyc['double_amplitude_strain']}) could be reached; give "
                              "more than half of it")
    if sh["stop_at_cs"] and any(r["crushing"] for r in runs.values()):
        last = max(cfg["crushing"]["psd_strains"])
        if sh["cs_min_strain"] < last:
            raise ConfigError(
                f"shear.cs_min_strain: {sh['cs_min_strain']} is below {last}, the last grading "
                "stage of the crushing run (crushing.psd_strains), which the crushing figures "
                "compare with its uncrushed twin at that strain; with stop_at_cs give a "
                f"cs_min_strain of at least {last}")


def load_config(source: dict | str | Path) -> dict:
    """Read (if a path), fill every default, validate; returns the complete config."""
    raw = read_yaml(source) if isinstance(source, (str, Path)) else source
    cfg = complete(raw)
    _user_inputs(cfg)
    _derived_defaults(cfg)
    _check_semantics(cfg)
    return cfg


def run_table(cfg: dict) -> dict[str, dict]:
    """Every run of the study: run_id -> parameters (method, contact, G, stresses, crushing)."""
    runs: dict[str, dict] = {}
    sigma0 = cfg["preparation"]["confining_stress"]
    spec = cfg["runs"]

    def add(run_id, section, sec, **kw):
        kw.setdefault("crushing", 0)
        # a set's own inertial number (null: the shear section's, and the run has none)
        if sec.get("inertial_number") is not None:
            kw["inertial_number"] = sec["inertial_number"]
        if run_id in runs and runs[run_id].get("inertial_number") != kw.get("inertial_number"):
            raise ConfigError(f"runs.{section}.inertial_number: run {run_id} is in two sets "
                              "with different inertial numbers; give it one")
        runs[run_id] = {"run_id": run_id, **kw}

    default_roll = cfg["material"]["rolling"]["friction"]

    def rolling(sec):
        """The set's rolling frictions, each with its run-id suffix (none for 0)."""
        for mr in sec.get("rolling_frictions") or [default_roll]:
            yield mr, (f"-mr{fmt_value(mr)}" if mr > 0 else "")

    und = spec.get("undrained")
    for und in (und if isinstance(und, list) else [und] if und else []):
        for method in und["methods"]:
            for contact in und["contacts"]:
                for g in und["shear_moduli"]:
                    for mr, tag in rolling(und):
                        add(f"{registry.path(method).prefix}-{contact}-G{fmt_value(g)}{tag}",
                            "undrained", und, method=method, contact=contact, shear_modulus=g,
                            confining_stress=sigma0, consolidation_stress=sigma0, target=None,
                            rolling_friction=mr)
    for p in registry.targeted_paths():
        sec = spec.get(p.runs_section)
        if sec:
            for target in sec[p.target_key]:
                for mr, tag in rolling(sec):
                    add(f"{p.prefix}-{p.target_tag}{fmt_value(target)}{tag}", p.runs_section,
                        sec, method=p.name, contact=sec["contact"],
                        shear_modulus=sec["shear_modulus"], confining_stress=target,
                        consolidation_stress=target, target=target, rolling_friction=mr)
    cr = spec.get("crushing")
    if cr:
        m = cr["method"]
        add(f"crush-{registry.path(m).prefix}-{cr['contact']}-G{fmt_value(cr['shear_modulus'])}"
            + next(rolling({}))[1], "crushing", cr, method=m, contact=cr["contact"],
            shear_modulus=cr["shear_modulus"], confining_stress=sigma0,
            consolidation_stress=sigma0, target=None, crushing=1, rolling_friction=default_roll)
    cyc = spec.get("cyclic")
    if cyc:
        _cyclic_runs(cfg, cyc, add)
    for run in runs.values():
        run["preparation"] = preparation_id(run["contact"], run["shear_modulus"],
                                            run.get("friction_prep"))
    return runs


# the run ids of cyclic runs begin with it (gather puts them in study.nc's cyclic part)
CYCLIC_PREFIX = "cyc-"
# the settings of runs.cyclic every cyclic run carries (its run id names CSR and S_r)
CYCLIC_SETTINGS = ("waveform", "period", "n_max", "double_amplitude_strain",
                   "pore_pressure_ratio", "stop_when", "max_strain", "outputs_per_cycle",
                   "checkpoint_cycles", "dilatancy")


def _cyclic_runs(cfg: dict, cyc: dict, add) -> None:
    """The runs of runs.cyclic: method x contact x G x CSR, and x S_r for BM (run ids
    cyc-cv-smooth-G2.9e10-csr0.15, cyc-bm-smooth-G2.9e10-sr0.95-csr0.15, with -mr<mu_roll>
    for the study's rolling resistance, material.rolling.friction, and -mp<mu> for a set's
    own preparation friction)."""
    sigma0 = cfg["preparation"]["confining_stress"]
    mp = cyc["friction_prep"]
    mr = cfg["material"]["rolling"]["friction"]      # the study's rolling resistance
    tag = (f"-mr{fmt_value(mr)}" if mr > 0 else "") + (f"-mp{mp:g}" if mp is not None else "")
    for method in cyc["methods"]:
        sats = (cyc["saturations"] or [cfg["bm"]["S_r"]]) if method == "BM" else [None]
        for contact in cyc["contacts"]:
            for g in cyc["shear_moduli"]:
                for sr in sats:
                    for csr in cyc["csr"]:
                        sr_tag = f"-sr{sr:g}" if sr is not None else ""
                        settings = {k: cyc[k] for k in CYCLIC_SETTINGS}
                        add(f"{CYCLIC_PREFIX}{registry.path(method).prefix}-{contact}-G{fmt_value(g)}"
                            f"{sr_tag}-csr{csr:g}{tag}", "cyclic", cyc,
                            method=method, contact=contact, shear_modulus=g,
                            confining_stress=sigma0, consolidation_stress=sigma0, target=None,
                            rolling_friction=mr,
                            cyclic={"csr": csr, "q_cyc": 2.0 * csr * sigma0, "saturation": sr,
                                    **settings},
                            **({"friction_prep": mp} if mp is not None else {}))


def run_shear(cfg: dict, run: dict) -> dict:
    """The shear section as one run reads it: the study's, with the inertial number of the
    run's set if it has one (runs.<set>.inertial_number)."""
    if run.get("inertial_number") is None:
        return cfg["shear"]
    return {**cfg["shear"], "inertial_number": run["inertial_number"]}


def preparation_id(contact: str, shear_modulus: float, friction: float | None = None) -> str:
    """The id of the preparation of the runs with this contact law and G: smooth-G2.9e10;
    with a set's own preparation friction (runs.cyclic.friction_prep) smooth-G2.9e10-mp0.3."""
    tag = f"-mp{friction:g}" if friction is not None else ""
    return f"{contact}-G{fmt_value(shear_modulus)}{tag}"


def preparations(cfg: dict) -> dict[str, dict]:
    """Every preparation the study's runs need: id -> contact, shear_modulus, stress (the
    loose packing compressed to sigma'_0 with that law and G, to a stationary state)."""
    out = {}
    for run in run_table(cfg).values():
        out[run["preparation"]] = {"contact": run["contact"],
                                   "shear_modulus": run["shear_modulus"],
                                   "stress": cfg["preparation"]["confining_stress"],
                                   **({"friction": run["friction_prep"]}
                                      if "friction_prep" in run else {})}
    return dict(sorted(out.items()))


def replicates(cfg: dict) -> list[int]:
    """The replicate indices 0 .. K-1 (sample.replicates)."""
    return list(range(cfg["sample"]["replicates"]))


def replicate_seed(cfg: dict, replicate: int) -> int:
    """The placement seed of a replicate's sample: seed + replicate."""
    return int(cfg["seed"]) + int(replicate)


def r_min(cfg: dict, d_min: float, crushing: bool = False) -> float:
    """The smallest radius a stage's time step is set by [m]: the sample's, or for a
    crushing run its fines' (crushing.comminution_radius_m) if smaller."""
    r = d_min / 2.0
    if crushing:
        r = min(r, cfg["crushing"]["comminution_radius_m"])
    return r


def run_timestep(cfg: dict, d_min: float, shear_modulus: float, crushing: bool = False,
                 fraction: float | None = None) -> float:
    """The time step of a stage [s]: f dt_Rayleigh for the smallest particle and this G,
    f = shear.timestep_fraction unless given (a preparation's is its own)."""
    from demtriax.physics.timestep import timestep  # noqa: PLC0415

    mat = cfg["material"]
    f = cfg["shear"]["timestep_fraction"] if fraction is None else fraction
    return timestep(r_min(cfg, d_min, crushing), mat["density"], shear_modulus,
                    mat["poisson_ratio"], f)
