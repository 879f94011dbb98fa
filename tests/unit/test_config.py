"""Config loading, validation and the run table (demtriax.plan.study)."""

import pytest
import yaml

from demtriax.bench import ladder
from demtriax.core import paths
from demtriax.core.paths import REPO
from demtriax.plan import config, cost, registry, stages, study
from demtriax.plan.config import ConfigError


def smoke():
    return yaml.safe_load((REPO / "configs" / "smoke.yaml").read_text())


def test_shipped_configs_load_and_fan_out():
    s = study.run_table(study.load_config(REPO / "configs" / "smoke.yaml"))
    assert {"cv-smooth-G2.9e10", "cv-smooth-G1.46e9", "bm-smooth-G2.9e10", "bm-smooth-G1.46e9",
            "drained-s3_1.5e5", "drained-s3_3e5", "drained-s3_5e5", "constp-p4e7",
            "constp-p4.7e7"} <= set(s)
    p = study.run_table(study.load_config(REPO / "configs" / "paper.yaml"))
    assert len(p) == 14           # CV/BM x smooth/rough x 2 G, 3 drained, 2 constant p', crushing
    assert p["crush-cv-smooth-G2.9e10"]["crushing"] == 1
    assert p["bm-rough-G1.46e9"] == {
        "run_id": "bm-rough-G1.46e9", "method": "BM", "contact": "rough",
        "shear_modulus": 1.46e9, "confining_stress": 1.5e5, "consolidation_stress": 1.5e5,
        "target": None, "crushing": 0, "preparation": "rough-G1.46e9",
        "inertial_number": 2.0e-4, "rolling_friction": 0.0}
    assert p["drained-s3_3e5"]["inertial_number"] == 4.0e-4
    assert p["drained-s3_3e5"]["target"] == 3e5


@pytest.mark.parametrize("x, text", [(2.9e10, "2.9e10"), (1.46e9, "1.46e9"), (1.5e5, "1.5e5"),
                                     (3e5, "3e5"), (4.7e7, "4.7e7")])
def test_run_ids_spell_the_values(x, text):
    assert config.fmt_value(x) == text


def test_scientific_notation_strings_are_numbers():
    assert config.coerce_numbers({"a": ["1.5e5", "x1e5", "abc"], "b": "2E-3"}) == {
        "a": [1.5e5, "x1e5", "abc"], "b": 2e-3}


def test_defaults_are_filled():
    cfg = study.load_config(smoke())
    assert cfg["lammps"]["ranks"] == 1 and cfg["shear"]["gain"] == 0.2


def broken(path, value):
    cfg = smoke()
    node = cfg
    *parents, last = path
    for k in parents:
        node = node.setdefault(k, {})
    if value is KeyError:
        del node[last]
    else:
        node[last] = value
    return cfg


@pytest.mark.parametrize("path, value, message", [
    (["sample", "bogus"], 1, "sample: Additional properties are not allowed ('bogus'"),
    (["material", "density"], -1.0, "material.density: -1.0 is less than or equal to the minimum"),
    (["material", "poisson_ratio"], 0.6, "material.poisson_ratio: 0.6 is greater than or equal to"),
    (["bm", "S_r"], 1.2, "bm.S_r: 1.2 is greater than the maximum of 1"),
    (["bm", "S_r"], 0.0, "bm.S_r: 0.0 is less than or equal to the minimum of 0"),
    (["bm", "K_w"], 0.0, "bm.K_w: 0.0 is less than or equal to the minimum of 0"),
    (["bm", "max_dilatancy_rate"], -0.1, "bm.max_dilatancy_rate"),
    (["bm", "max_dilatancy_rate"], "paper", "bm.max_dilatancy_rate"),
    (["bm", "paper_scene", "stored_strain_dissipation"], 1.5,
     "bm.paper_scene.stored_strain_dissipation: 1.5 is greater"),
    (["shear", "strain_rate"], 0.0, "shear.strain_rate: 0.0 is less than or equal"),
    (["shear", "final_strain"], 0.6, "shear.final_strain: 0.6 is greater than the maximum of 0.5"),
    (["runs", "undrained", "methods"], ["XX"], "runs.undrained.methods.0: 'XX' is not one of"),
    (["runs", "undrained", "contacts"], ["velvet"], "runs.undrained.contacts.0: 'velvet' is not one of"),
    (["preparation", "confining_stress"], "high", "preparation.confining_stress: 'high' is not of type 'number'"),
    (["seed"], KeyError, "'seed' is a required property"),
    (["bogus_top"], 1, "(top level): Additional properties are not allowed ('bogus_top'"),
    (["runs", "undrained", "shear_moduli"], [2.9e13], "runs.undrained.shear_moduli.0: 29000000000000.0 is greater than the maximum"),
    (["runs", "undrained", "shear_moduli"], ["29 GPa"], "runs.undrained.shear_moduli.0: '29 GPa' is not of type 'number'"),
    (["material", "friction_shear"], 2.5, "material.friction_shear: 2.5 is greater than the maximum of 2"),
    (["material", "friction_prep"], -0.1, "material.friction_prep: -0.1 is less than the minimum of 0"),
    (["preparation", "confining_stress"], 5.0e9, "preparation.confining_stress: 5000000000.0 is greater than the maximum"),
    (["preparation", "confining_stress"], 0.0, "preparation.confining_stress: 0.0 is less than or equal to the minimum"),
    (["study"], "my study!", "study: 'my study!' does not match"),
    (["shear", "inertial_number"], 0.5, "shear.inertial_number: 0.5 is greater than or equal to"),
    (["shear", "max_strain_rate"], 1.0, "shear.max_strain_rate: 1.0 1/s is below shear.strain_rate"),
    (["shear", "timestep"], "courant", "shear.timestep: 'courant' is not one of"),
    (["shear", "timestep_safety"], 3.0, "shear.timestep_safety: 3.0 is greater than the maximum of 2"),
    (["shear", "rate_change"], 1.0, "shear.rate_change: 1.0 is greater than or equal to"),
    (["preparation", "stationary_rate"], 0.0, "preparation.stationary_rate: 0.0 is less than or equal"),
    (["shear", "small_strain_from"], 0.0025, "shear.small_strain_from: 0.0025 is not below "
                                             "shear.output_strain (0.0025)"),
    (["shear", "small_strain_per_decade"], 0, "shear.small_strain_per_decade: 0 is less than the minimum"),
    (["shear", "overlap_limit"], 1.5, "shear.overlap_limit: 1.5 is greater than the maximum of 1"),
    (["shear", "overlap_limit"], 0.0, "shear.overlap_limit: 0.0 is less than or equal to the minimum"),
    (["preparation", "ke_of"], "rattlers", "preparation.ke_of: 'rattlers' is not one of"),
])
def test_bad_values_name_the_field(path, value, message):
    with pytest.raises(ConfigError) as err:
        study.load_config(broken(path, value))
    assert message in str(err.value)


def test_semantic_checks():
    cfg = smoke()
    cfg["sample"]["psd_mm"] = [[0.1, 0], [0.5, 60], [0.4, 100]]
    with pytest.raises(ConfigError, match="sample.psd_mm: psd: diameters must be strictly increasing"):
        study.load_config(cfg)
    cfg = smoke()
    cfg["sample"]["psd_mm"] = [[0.1, 5], [1.0, 100]]
    with pytest.raises(ConfigError, match="sample.psd_mm: psd: percent passing must start at 0"):
        study.load_config(cfg)
    cfg = smoke()
    cfg["sample"]["size_range_mm"] = [1.0, 0.3]
    with pytest.raises(ConfigError, match="size_range_mm: d_lo must be < d_hi"):
        study.load_config(cfg)
    cfg = smoke()
    del cfg["sample"]["n_particles"]
    cfg["sample"]["cell_size"] = 0.003
    with pytest.raises(ConfigError, match="sample.cell_size: 0.003 m is smaller than 4 d_max"):
        study.load_config(cfg)
    cfg = smoke()
    cfg["sample"]["n_particles"] = 50
    with pytest.raises(ConfigError, match=r"sample.n_particles: 50 particles fill a cell of about .* less than 4 d_max"):
        study.load_config(cfg)
    cfg = smoke()
    cfg["runs"] = {}
    with pytest.raises(ConfigError, match="runs: the study has no runs"):
        study.load_config(cfg)


def test_schema_names_the_registry_paths_and_laws():
    runs = config.schema()["properties"]["runs"]["properties"]
    undrained_set = config.schema()["$defs"]["undrained_set"]["properties"]
    assert undrained_set["methods"]["items"]["enum"] == registry.undrained_paths()
    assert runs["crushing"]["properties"]["method"]["enum"] == registry.undrained_paths()
    contacts = list(registry.CONTACTS)
    assert undrained_set["contacts"]["items"]["enum"] == contacts
    for p in registry.targeted_paths():
        sec = runs[p.runs_section]["properties"]
        assert p.target_key in sec and sec["contact"]["enum"] == contacts
    # every section a path or law reads exists
    top = config.schema()["properties"]
    for p in registry.PATHS.values():
        assert all(r in top for r in p.reads)
    for c in registry.CONTACTS.values():
        assert all(r in top for r in c.reads)
    # the sections of runs are the registry's (and crushing, cyclic)
    assert set(runs) == {"undrained", "crushing", "cyclic",
                         *(p.runs_section for p in registry.targeted_paths())}
    cyclic = runs["cyclic"]["properties"]
    assert cyclic["methods"]["items"]["enum"] == registry.undrained_paths()
    assert cyclic["contacts"]["items"]["enum"] == contacts


def test_every_default_is_in_the_loaded_config():
    cfg = study.load_config(smoke())
    for key in config.leaf_keys():
        try:
            default = config.schema_default(key)
        except KeyError:
            continue
        section = key.split(".")[0]
        if section in ("runs", "benchmark"):
            continue
        assert config.get_dotted(cfg, key) is not None or default is None, key
    # no section fills its own defaults afterwards: the loaded config already has them
    assert cfg["bm"]["S_r"] == 0.95 and cfg["crushing"]["seed"] == 20150901
    assert cfg["slurm"]["launcher"] == "auto" and cfg["rough"]["sigma"] == "sqrt2"
    # a default that follows from another field is written in
    assert cfg["runs"]["drained"]["shear_modulus"] == cfg["preparation"]["shear_modulus"]


def test_reordered_config_is_the_same_config():
    a = study.load_config(smoke())
    raw = smoke()

    def reorder(node):
        if isinstance(node, dict):
            return {k: reorder(node[k]) for k in sorted(node, reverse=True)}
        return node

    b = study.load_config(reorder(raw))
    assert list(a) != list(b)
    assert config.digest(a) == config.digest(b) and config.canonical(a) == config.canonical(b)


def test_the_overlap_limit_reaches_fix_triax():
    raw = yaml.safe_load((REPO / "configs" / "smoke.yaml").read_text())
    scene = {"strain_rate": 10.0, "timestep_max": 1e-8, "d50": 5e-4, "r_min": 5e-5}

    def limit(cfg):
        words = registry.triax_words(study.run_table(cfg)["cv-smooth-G2.9e10"], cfg, scene)
        return words[words.index("overlap_limit") + 1]

    assert "overlap_limit" not in raw["shear"]
    assert limit(study.load_config(raw)) == "1.0"          # the default: 100 % of the radius
    raw["shear"]["overlap_limit"] = 0.3
    assert limit(study.load_config(raw)) == "0.3"


def test_undrained_runs_as_a_list_of_sets():
    """runs.undrained may be a list of sets: the study has their union, once each."""
    cfg = smoke()
    cfg["runs"] = {"undrained": [
        {"methods": ["CV"], "contacts": ["smooth", "rough"], "shear_moduli": [2.9e10]},
        {"methods": ["BM"], "contacts": ["smooth"], "shear_moduli": [2.9e10]},
        {"methods": ["CV"], "contacts": ["smooth"], "shear_moduli": [2.9e10, 1.46e9]}]}
    runs = study.run_table(study.load_config(cfg))
    assert sorted(runs) == ["bm-smooth-G2.9e10", "cv-rough-G2.9e10", "cv-smooth-G1.46e9",
                            "cv-smooth-G2.9e10"]
    # an error in one set names that set's field
    cfg["runs"]["undrained"][1]["methods"] = ["XX"]
    with pytest.raises(ConfigError, match=r"runs.undrained.1.methods.0: 'XX' is not one of"):
        study.load_config(cfg)
    cfg["runs"]["undrained"] = "CV"
    with pytest.raises(ConfigError, match=r"runs.undrained: 'CV' is not valid under any of the "
                                          r"given schemas: it must be one set of runs"):
        study.load_config(cfg)


def test_a_set_of_runs_holds_its_own_inertial_number():
    """runs.<set>.inertial_number sets the I of that set's runs alone: their settings, their
    fix triax words and their predicted steps; every other run and every preparation reads
    exactly what it read without it (so nothing else reruns)."""
    base = study.load_config(smoke())
    raw = smoke()
    raw["runs"]["undrained"]["inertial_number"] = 3.0e-3
    cfg = study.load_config(raw)
    runs, base_runs = study.run_table(cfg), study.run_table(base)
    scene = {"strain_rate": 10.0, "timestep_max": 1e-8, "d50": 5e-4, "r_min": 5e-5}
    for rid, run in runs.items():
        s, s0 = stages.shear_settings(cfg, run), stages.shear_settings(base, base_runs[rid])
        words = registry.triax_words(run, s, scene)
        held = float(words[words.index("inertial") + 1])
        if run["method"] in registry.undrained_paths() and not run["crushing"]:
            assert s["shear"]["inertial_number"] == 3.0e-3 and held == 3.0e-3
            assert (cost.predict_run(cfg, run)["shear_steps"]
                    < cost.predict_run(base, base_runs[rid])["shear_steps"])
        else:
            assert config.canonical(s) == config.canonical(s0)
            assert held == base["shear"]["inertial_number"]
    for prep in study.preparations(cfg):
        assert (config.canonical(stages.prepare_settings(cfg, prep))
                == config.canonical(stages.prepare_settings(base, prep)))
    assert ("rate: I = 0.003 (BM, CV), I = 0.0009 (constant p, crushing, drained);"
            in cost.table(cfg, runs))
    # one run in two sets with different inertial numbers is refused, naming the field
    raw["runs"]["undrained"] = [
        {"methods": ["CV"], "contacts": ["smooth"], "shear_moduli": [2.9e10]},
        {"methods": ["CV"], "contacts": ["smooth"], "shear_moduli": [2.9e10],
         "inertial_number": 3.0e-3}]
    with pytest.raises(ConfigError, match=r"runs.undrained.inertial_number: run "
                                          r"cv-smooth-G2.9e10 is in two sets"):
        study.load_config(raw)
    raw["runs"]["drained"]["inertial_number"] = 0.5
    with pytest.raises(ConfigError, match=r"runs.drained.inertial_number: 0.5"):
        study.load_config(raw)


@pytest.mark.parametrize("path", sorted((REPO / "configs").glob("*.yaml")), ids=lambda p: p.name)
def test_every_shipped_config_and_each_benchmark_variant_loads(path):
    from demtriax.bench import variants

    if path.name == "validation-ladder.yaml":    # a ladder of studies, not a study
        assert ladder.rung_configs(ladder.read_ladder(path))
        return
    raw = config.read_yaml(path)
    assert study.run_table(study.load_config(raw))
    for section in ("pace", "bm"):
        for name, overrides in ((raw.get("benchmark") or {}).get(section, {})
                                .get("variants", {}).items()):
            where = f"{path.name}: benchmark.{section}.variants.{name}"
            assert study.run_table(study.load_config(
                variants.variant_config(raw, overrides, where))), where
    # a report names the config as its command line does, inside the checkout
    assert paths.shown(path) == f"configs/{path.name}"


@pytest.mark.parametrize("path, value, message", [
    (["preparation", "confining_stress"], 150,
     "preparation.confining_stress: 150 Pa is below 1 kPa: stresses are in Pa here "
     "(did you mean 150 kPa = 1.5e+05?)"),
    (["runs", "drained"], {"sigma3": [1.5e5, 300]},
     "runs.drained.sigma3.1: 300 Pa is below 1 kPa"),
    (["preparation", "shear_modulus"], 29,
     "preparation.shear_modulus: 29 Pa is outside 1 MPa to 1 TPa: moduli are in Pa here "
     "(did you mean 29 GPa = 2.9e+10?)"),
    (["runs", "undrained", "shear_moduli"], [2.9e10, 1.46],
     "runs.undrained.shear_moduli.1: 1.46 Pa is outside 1 MPa to 1 TPa"),
    (["shear", "cs_window"], 5, "shear.cs_window: 5 is above 1: strains are a fraction "
                                "(1 = 100 %) here (did you mean 5 % = 0.05?)"),
    (["shear", "dump_strains"], [0.0, 25], "shear.dump_strains.1: 25 is above 1"),
])
def test_unit_slips_are_refused_with_the_unit_meant(path, value, message):
    with pytest.raises(ConfigError) as err:
        study.load_config(broken(path, value))
    assert message in str(err.value)


def test_a_misspelled_key_gets_the_field_it_meant():
    cfg = smoke()
    cfg["preparation"]["confinig_stress"] = cfg["preparation"].pop("confining_stress")
    with pytest.raises(ConfigError) as err:
        study.load_config(cfg)
    assert "did you mean 'confining_stress' for 'confinig_stress'?" in str(err.value)
    cfg = smoke()
    cfg["sample"]["xyzzy"] = 1
    with pytest.raises(ConfigError) as err:
        study.load_config(cfg)
    assert "the fields here are psd_mm, psd_csv" in str(err.value)


def test_every_schema_leaf_has_a_description():
    """Every field a user can set says what it is (and its unit, in brackets, where it
    has one)."""
    from demtriax.plan import config

    root = config.schema()
    missing = []

    def walk(node, where):
        node = config._object_form(node, root)
        if node.get("properties"):
            for key, sub in node["properties"].items():
                walk(sub, f"{where}.{key}" if where else key)
        elif "description" not in node:
            missing.append(where)

    walk(root, "")
    for name, node in root["$defs"].items():
        walk(node, name)
    assert not missing, f"schema fields with no description: {missing}"


def test_a_rolling_sweep_adds_runs_and_changes_no_other_stage():
    """runs.<set>.rolling_frictions fans a set out over mu_roll: a run with mu_roll > 0 has
    -mr<mu_roll> in its id, reads material.rolling and gets its pair style words; the runs
    at mu_roll = 0 and every preparation read exactly what they read without rolling (so
    nothing else reruns), and their pair style has rolling off."""
    base = study.load_config(smoke())
    raw = smoke()
    raw["material"]["rolling"] = {"stiffness": 0.5, "damping": 1e-4}
    raw["runs"]["drained"]["rolling_frictions"] = [0.0, 0.1, 0.25]
    cfg = study.load_config(raw)
    runs, base_runs = study.run_table(cfg), study.run_table(base)
    drained = [r for r in base_runs if r.startswith("drained-")]
    assert set(runs) == set(base_runs) | {f"{r}-mr{m}" for r in drained for m in ("1e-1", "2.5e-1")}
    for rid, run in runs.items():
        s = stages.shear_settings(cfg, run)
        words = registry.rolling_words(s)
        if rid in base_runs:
            assert run["rolling_friction"] == 0.0 and words == ["rolling", "off"]
            assert (config.canonical(s) == config.canonical(
                stages.shear_settings(base, base_runs[rid])))
            assert "rolling" not in s["material"]
        else:
            mr = run["rolling_friction"]
            assert rid.endswith(f"-mr{config.fmt_value(mr)}") and mr in (0.1, 0.25)
            assert words == ["rolling_stiffness", "kt", "rolling", "0.5", "0.0001", repr(mr)]
            assert s["material"]["rolling"]["stiffness_of"] == "tangential"
    for prep in study.preparations(cfg):
        assert (config.canonical(stages.prepare_settings(cfg, prep))
                == config.canonical(stages.prepare_settings(base, prep)))
    # the material's own friction applies to every set without a sweep
    raw["material"]["rolling"]["friction"] = 0.2
    raw["material"]["rolling"]["stiffness_of"] = "absolute"
    runs = study.run_table(study.load_config(raw))
    assert "cv-smooth-G2.9e10-mr2e-1" in runs and "drained-s3_1.5e5-mr1e-1" in runs
    s = stages.shear_settings(study.load_config(raw), runs["cv-smooth-G2.9e10-mr2e-1"])
    assert registry.rolling_words(s)[:2] == ["rolling_stiffness", "absolute"]


@pytest.mark.parametrize("path, value, message", [
    (("material", "rolling", "friction"), -0.1, "material.rolling.friction: -0.1 is less than"),
    (("material", "rolling", "stiffness"), 0.0, "material.rolling.stiffness: 0.0 is less than or "
                                                "equal to the minimum"),
    (("material", "rolling", "stiffness_of"), "normal", "material.rolling.stiffness_of: 'normal' "
                                                        "is not one of"),
    (("material", "rolling", "damping"), -1.0, "material.rolling.damping: -1.0 is less than"),
    (("runs", "drained", "rolling_frictions"), [], "runs.drained.rolling_frictions"),
    (("runs", "drained", "rolling_frictions"), [0.1, 0.1], "runs.drained.rolling_frictions"),
])
def test_bad_rolling_input_names_the_field(path, value, message):
    with pytest.raises(ConfigError, match=message):
        study.load_config(broken(path, value))
