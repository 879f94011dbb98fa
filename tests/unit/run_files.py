"""Synthetic run series and metadata for the unit tests of series, runfile and gather."""
from __future__ import annotations

import json

import numpy as np

from demtriax.data import runfile, series


def frame(final=0.3, n=301, p0=300e3, bm=False) -> dict:
    """Every column of the series contract: p' decays from p0 to 150 kPa, q rises."""
    ea = np.linspace(0.0, final, n)
    decay = np.exp(-ea / 0.02)
    p = 150e3 + (p0 - 150e3) * decay
    q = 180e3 * (1 - decay)
    cols = {
        "step": np.arange(n, dtype=np.int64) * 1000, "time_s": ea / 0.1, "axial_strain": ea,
        "vol_strain": np.zeros(n), "shear_strain": ea,
        "sxx": p - q / 3, "syy": p - q / 3, "szz": p + 2 * q / 3, "p_eff": p, "q": q,
        "excess_pore_pressure": p0 - p + q / 3, "void_ratio": 0.6 + 0.0 * ea,
        "volume": np.full(n, 1e-6), "servo_error": np.full(n, 1e-4),
        "coordination": 4.5 - decay, "mech_coordination": 4.7 - decay,
        "fabric_dev": 0.1 * (1 - decay), "overlap_mean": np.full(n, 1e-3),
        "overlap_max": np.full(n, 1e-2), "rattler_fraction": np.full(n, 0.05),
        "n_contacts": np.full(n, 20000, dtype=np.int64),
        "n_particles": np.full(n, 10000, dtype=np.int64), "ke": np.full(n, 1e-9),
        # fix triax gives P_a and K_f on the BM path alone (NaN elsewhere)
        "fluid_pressure_abs": np.full(n, np.nan), "fluid_bulk_modulus": np.full(n, np.nan),
        "bm_stored_strain": np.zeros(n), "bm_bound_active": np.zeros(n),
        "pore_volume": np.full(n, 3.75e-7),
        "bm_bound_active_share": np.full(n, np.nan), "bm_air_volume": np.full(n, np.nan),
        "bm_dilatancy_bound": np.full(n, np.nan), "bm_air_bound_share": np.full(n, np.nan),
        "axial_strain_rate": np.full(n, 0.1), "dt_s": np.full(n, 2e-8),
        "particle_step_min_s": np.full(n, 5e-8),
    }
    if bm:
        cols["fluid_pressure_abs"] = np.linspace(1e5, 2.5e4, n)
        cols["fluid_bulk_modulus"] = 1.0 / (1 / 2.2e9 + 0.05 / cols["fluid_pressure_abs"])
        cols["bm_stored_strain"] = np.full(n, 1e-6)
        cols["bm_bound_active"] = (np.arange(n) % 2).astype(float)
        cols["bm_bound_active_share"] = np.full(n, 0.5)
        cols["bm_air_volume"] = np.full(n, 0.0175)
        cols["bm_dilatancy_bound"] = np.full(n, 0.07)
        cols["bm_air_bound_share"] = np.full(n, 0.5)
    assert list(cols) == list(series.COLUMNS)
    return cols


def write_series(path, cols: dict) -> None:
    names = list(cols)
    with open(path, "w") as f:
        f.write("# " + " ".join(names) + "\n")
        for i in range(len(cols["step"])):
            f.write(" ".join(repr(float(cols[k][i])) if cols[k].dtype.kind == "f"
                             else str(cols[k][i]) for k in names) + "\n")


def metadata(run_id="r1", final=0.3, **over) -> dict:
    meta = {
        "run_id": run_id, "method": "CV", "contact": "smooth",
        "shear_modulus": 29e9, "confining_stress": 300e3, "crushing": 0,
        "strain_rate": 0.1, "d50": 2.5e-4, "density": 2650.0,
        "timestep_s": 1e-8, "n_steps": 300000, "wall_time_s": 12.5, "seed": 7,
        "settings_digest": "abc123", "lammps_version": "22 Jul 2025",
        "package_version": "0.1.0", "git_commit": "deadbeef", "study": "unit",
        "final_strain": final,
    }
    meta.update(over)
    return meta


def make_run(tmp_path, run_id="r1", final=0.3, run_final=None, bm=False, columns=None,
             **meta_over):
    """A run file (through runfile.write_run) of a synthetic series; (path, columns).
    `columns`: a function that changes the series' columns (a dict) in place."""
    cols = frame(final=final if run_final is None else run_final, bm=bm)
    if columns is not None:
        columns(cols)
    s, m, out = tmp_path / f"{run_id}.txt", tmp_path / f"{run_id}.json", tmp_path / f"{run_id}.nc"
    write_series(s, cols)
    m.write_text(json.dumps(metadata(run_id, final, **meta_over)))
    runfile.write_run(s, m, out, window=0.05, rate_tol=0.05, e_tol=0.005)
    return out, cols
