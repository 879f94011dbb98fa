"""The series a run writes while it shears: its columns, and its one reader and writer.

`COLUMNS` is the contract of a run's series: for every column, in file order, the LAMMPS
expression it prints, its units and its long name.  `CRUSH_COLUMNS` is the same for a
crushing run's crush series.  The LAMMPS input that writes them (the variables, the title
line, the row) is generated from these tables (`lammps_snippets`) into each run's work
folder, where shear_stage.lmp, crush_stage.lmp and shear_row.lmp include it: the contract
is written here alone.  A unit test checks the f_triax[N] indices against fix triax's own
list of its outputs (lammps_styles/fix_triax.h).

The rule for repeated steps, the same for every series: rows are ordered by step, and of
the rows of one step the last one written is kept.  A run prints the first step of each
segment again; a resumed run writes again the rows after its checkpoint; a crushing
run's row after an insertion of fines supersedes the one before it.

This module needs numpy alone (the critical-state check imports it between segments of a
run).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

OVERLAP_UNITS = "1"   # divided by the mean particle radius (the long name says so)

# name: (LAMMPS expression, units, long name)
COLUMNS: dict[str, tuple[str, str, str]] = {
    "step": ("step", "1", "LAMMPS time step number"),
    "time_s": ("time", "s", "simulated time"),
    "axial_strain": ("f_triax[9]", "1", "axial strain (logarithmic, compression positive)"),
    "vol_strain": ("f_triax[11]", "1", "volumetric strain -ln(V/V0) (compression positive)"),
    "shear_strain": ("f_triax[12]", "1", "triaxial shear strain (2/3)(eps_a - eps_r)"),
    "sxx": ("f_triax[1]", "Pa", "normal stress sigma_xx (compression positive)"),
    "syy": ("f_triax[2]", "Pa", "normal stress sigma_yy (compression positive)"),
    "szz": ("f_triax[3]", "Pa", "normal stress sigma_zz (compression positive)"),
    "p_eff": ("f_triax[7]", "Pa", "mean effective stress p'"),
    "q": ("f_triax[8]", "Pa", "deviator stress q"),
    "excess_pore_pressure": ("f_triax[15]", "Pa", "excess pore pressure"),
    "void_ratio": ("f_triax[14]", "1", "void ratio e"),
    "volume": ("f_triax[13]", "m3", "cell volume"),
    "servo_error": ("f_triax[16]", "1", "servo-control error (relative)"),
    "coordination": ("c_stats[1]", "1", "coordination number Z"),
    "mech_coordination": ("c_stats[2]", "1",
                          "mechanical coordination number Z_m (rattlers excluded)"),
    "fabric_dev": ("c_stats[3]", "1", "deviatoric fabric (contact-normal anisotropy)"),
    "overlap_mean": ("c_stats[4]", OVERLAP_UNITS, "mean contact overlap / mean particle radius"),
    "overlap_max": ("c_stats[5]", OVERLAP_UNITS,
                    "largest contact overlap / mean particle radius"),
    "rattler_fraction": ("c_stats[6]", "1", "fraction of particles that are rattlers"),
    "n_contacts": ("c_stats[7]", "1", "number of contacts"),
    "n_particles": ("c_stats[8]", "1", "number of particles"),
    "ke": ("ke", "J", "kinetic energy"),
    # the BM path's pore fluid (NaN on other paths for P_a and K_f)
    "fluid_pressure_abs": ("f_triax[22]", "Pa", "absolute pore-fluid pressure P_a (BM method)"),
    "fluid_bulk_modulus": ("f_triax[23]", "Pa", "pore-fluid bulk modulus K_f (BM method, Eq. 7)"),
    "bm_stored_strain": ("f_triax[24]", "1",
                         "stored excess volumetric strain carried to the next step (BM method)"),
    "bm_bound_active": ("f_triax[25]", "1",
                        "bound on the volume change active (1) or not (0) this step (BM method)"),
    "pore_volume": ("f_triax[26]", "m3", "pore volume V - V_s"),
    "bm_bound_active_share": ("f_triax[28]", "1",
                              "share of the steps so far with the bound active (BM method)"),
    "bm_air_volume": ("f_triax[29]", "1",
                      "air volume (1 - S_r) n0 as a fraction of the volume (BM method)"),
    "bm_dilatancy_bound": ("f_triax[30]", "1",
                           "bound of the step on |d eps_v / d eps_a| (BM method)"),
    "bm_air_bound_share": ("f_triax[31]", "1",
                           "share of the steps so far where the air-volume criterion set the "
                           "bound (BM method)"),
    # (names of their own: a run's scalars strain_rate and timestep_s are its settings)
    "axial_strain_rate": ("f_triax[32]", "s-1", "applied axial compressive strain rate"),
    "dt_s": ("f_triax[33]", "s", "time step"),
    "particle_step_min_s": ("f_triax[34]", "s",
                            "smallest particle step sqrt(m/K) from the contact stiffness"),
}

# a cyclic run's series has these too (fix triax's cyclic outputs, NaN on monotonic runs)
CYCLIC_COLUMNS: dict[str, tuple[str, str, str]] = {
    "cycle": ("f_triax[35]", "1", "cycle number N"),
    "q_aim": ("f_triax[36]", "Pa", "the deviator the cyclic loading heads for"),
    "double_amplitude": ("f_triax[37]", "1",
                         "double-amplitude axial strain (range over the last two legs)"),
    "pore_pressure_ratio": ("f_triax[38]", "1", "pore-pressure ratio r_u = 1 - p'/p'_0"),
    "n_liq_strain": ("f_triax[39]", "1",
                     "cycle number at which the double-amplitude strain first reached its "
                     "threshold (-1 before)"),
    "n_liq_ru": ("f_triax[40]", "1",
                 "cycle number at which r_u first reached its threshold (-1 before)"),
    "legs": ("f_triax[41]", "1", "legs of cyclic loading begun (reversals + 1)"),
}

CRUSH_COLUMNS: dict[str, tuple[str, str, str]] = {
    "step": ("step", "1", "LAMMPS time step number"),
    "axial_strain": ("f_triax[9]", "1", "axial strain (logarithmic, compression positive)"),
    "n_particles": ("f_crush[1]", "1", "number of particles"),
    "crush_events": ("f_crush[2]", "1", "crushing events so far"),
    "fines_inserted": ("f_crush[3]", "1", "fines inserted so far"),
    "pool_volume": ("f_crush[4]", "m3", "crushed-off solid volume not yet inserted as fines"),
    "solid_volume": ("f_crush[5]", "m3", "solid volume of the particles"),
    "void_ratio": ("f_crush[7]", "1", "void ratio e (pool counted as solid)"),
    "n_at_limit": ("f_crush[8]", "1", "particles at the comminution limit"),
    "force_capped": ("f_crush[11]", "1", "crushing events so far whose new strength could not "
                     "raise the crushing force (the new size's strongest particle is weaker)"),
}

# counts: stored as integers when every value is one
INTEGER_COLUMNS = ("step", "n_contacts", "n_particles", "crush_events", "fines_inserted",
                   "n_at_limit", "force_capped")


def small_strain_outputs(shear: dict) -> list[float]:
    """The axial strains of the log-spaced outputs below the first regular output.

    From shear.small_strain_from, shear.small_strain_per_decade per decade, every one below
    shear.output_strain (and the final strain); [] when small_strain_from is null.  The
    run writes a row at the first step at or past each (shear_stage.lmp) and gather adds
    them to its common grid, so that the secant modulus is resolved at small strain.
    """
    start = shear["small_strain_from"]
    if start is None:
        return []
    top = min(float(shear["output_strain"]), float(shear["final_strain"]))
    per = int(shear["small_strain_per_decade"])
    n = int(np.ceil(per * np.log10(top / float(start)) - 1e-9)) if top > start else 0
    strains = float(start) * 10.0 ** (np.arange(n) / per)
    return [float(f"{e:.6g}") for e in strains if e < top * (1.0 - 1e-6)]


def lammps_snippets(columns: dict, prefix: str, file_var: str) -> tuple[str, str]:
    """The LAMMPS input that writes a series of `columns`, generated from the contract so
    that it is written once: (the definitions, the row).  The definitions are one equal-style
    variable <prefix>_<column> per column and the title line (`# name name ...`, printed
    into the file ${file_var} when ${series_mode} is `file`); the row prints every variable,
    in order, appended to ${file_var}.  The runner writes both into a run's work folder for
    shear_stage.lmp, crush_stage.lmp and shear_row.lmp to include."""
    head = ("# generated by demtriax.data.series.lammps_snippets from its contract (do not edit)\n")
    names = list(columns)
    defs = [f"variable {prefix}_{name} equal {expr}" for name, (expr, _, _) in columns.items()]
    title = " ".join(names)
    defs.append(f"if \"${{series_mode}} == file\" then \"print '# {title}' file "
                f"${{{file_var}}} screen no\"")
    row = " ".join(f"${{{prefix}_{name}}}" for name in names)
    return (head + "\n".join(defs) + "\n",
            head + f"print \"{row}\" append ${{{file_var}}} screen no\n")


def _snippet_parts(crushing: bool, cyclic: bool = False):
    parts = [("series", {**COLUMNS, **CYCLIC_COLUMNS} if cyclic else COLUMNS, "s", "series")]
    if crushing:
        parts.append(("crush_series", CRUSH_COLUMNS, "c", "crush_series"))
    return parts


def snippet_paths(workdir, crushing: bool) -> dict[str, str]:
    """The LAMMPS variables that name a run's series snippets in `workdir` (its series and,
    crushing, its crush series), which write_lammps_snippets writes there."""
    return {f"{key}_{kind}": str(Path(workdir) / f"{key}_{kind}.lmp")
            for key, *_ in _snippet_parts(crushing) for kind in ("define", "row")}


def write_lammps_snippets(workdir, crushing: bool, cyclic: bool = False) -> dict[str, str]:
    """Write the series snippets (`lammps_snippets`) of a run into `workdir` (a cyclic run's
    series with CYCLIC_COLUMNS); their variables (snippet_paths)."""
    from demtriax.core.files import write_text  # noqa: PLC0415

    Path(workdir).mkdir(parents=True, exist_ok=True)
    out = snippet_paths(workdir, crushing)
    for key, columns, prefix, file_var in _snippet_parts(crushing, cyclic):
        defs, row = lammps_snippets(columns, prefix, file_var)
        for kind, text in (("define", defs), ("row", row)):
            write_text(Path(out[f"{key}_{kind}"]), text)
    return out


def _column(name: str) -> tuple[str, str, str]:
    return COLUMNS.get(name) or CYCLIC_COLUMNS.get(name) or CRUSH_COLUMNS[name]


def units(name: str) -> str:
    return _column(name)[1]


def long_name(name: str) -> str:
    return _column(name)[2]


def _rows(path: Path) -> tuple[list[str], list[str]]:
    """(column names, the data lines by the rule for repeated steps) of a series file."""
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise FileNotFoundError(f"series file not found: {path}") from None
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if not lines or not lines[0].lstrip().startswith("#"):
        raise ValueError(f"{path}: the first line must be the '# step ...' title written by "
                         "fix print")
    names = lines[0].lstrip()[1:].split()
    by_step: dict[int, str] = {}
    for ln in lines[1:]:
        if ln.lstrip().startswith("#"):
            continue
        try:
            step = float(ln.split()[0])
        except ValueError:
            raise ValueError(f"{path}: a row starts with {ln.split()[0]!r}, not a step") from None
        if step != int(step):
            raise ValueError(f"{path}: column 'step' has non-integer values")
        by_step[int(step)] = ln          # the last row of a step wins
    return names, [by_step[k] for k in sorted(by_step)]


def read(path, required=tuple(COLUMNS)) -> dict[str, np.ndarray]:
    """A series file (title line `# name name ...`) as column name -> values.

    Rows are ordered by step; of repeated steps the last row written is kept.  A
    missing required column, a repeated name, a row of another length or a
    non-numeric value is a ValueError naming the file.  LAMMPS's nan/inf are kept.
    """
    path = Path(path)
    names, rows = _rows(path)
    dups = sorted({n for n in names if names.count(n) > 1})
    if dups:
        raise ValueError(f"{path}: repeated column name(s) in the title: {', '.join(dups)}")
    missing = [c for c in required if c not in names]
    if missing:
        raise ValueError(f"{path}: missing column(s): {', '.join(missing)}")
    if not rows:
        raise ValueError(f"{path}: the series has a title but no rows")
    try:
        data = np.loadtxt(rows, ndmin=2)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    if data.shape[1] != len(names):
        raise ValueError(f"{path}: {data.shape[1]} fields per row but the title names "
                         f"{len(names)} columns")
    out = {}
    for j, name in enumerate(names):
        col = data[:, j]
        if name in INTEGER_COLUMNS and np.isfinite(col).all() and (col == np.round(col)).all():
            col = col.astype(np.int64)
        out[name] = col
    return out


def clean(path, up_to_step: int | None = None) -> None:
    """Rewrite a series file by the rule for repeated steps, without the rows after
    `up_to_step` (a run resumed from the checkpoint at that step); rows keep their text."""
    from demtriax.core.files import write_text  # noqa: PLC0415

    path = Path(path)
    names, rows = _rows(path)
    if up_to_step is not None:
        rows = [r for r in rows if int(float(r.split()[0])) <= up_to_step]
    write_text(path, "\n".join(["# " + " ".join(names), *rows]) + "\n")
