"""A synthetic study for the report tests: per-run files through write_run, then gather.

Every kind of run of the paper (CV/BM x smooth/rough x two G, one with crushing and a PSD,
drained x3, constant p' x2), with exact critical states: the end states lie on
q = M p' and e = GAMMA - LAMBDA ln(p'/1 kPa) (reference runs) to rounding, because the
transients have decayed to ~1e-17 in the final window.

Import from a test with ``sys.path.insert(0, str(Path(__file__).parents[1]))``.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from demtriax.data import cyclic, gather, runfile
from demtriax.physics import distributions

M_TRUE = 0.71
LAMBDA = 0.012
GAMMA = 0.64
P_REF = 1.0e3
FINAL = 0.25
KW, SR, PATM = 2.2e9, 0.95, 1.0e5

# run id, method, contact, G, sigma0 or target, p_cs, crushing
FULL_RUNS = [
    ("cv-smooth-G2.9e10", "CV", "smooth", 2.9e10, 1.5e5, 60e6, 0),
    ("cv-rough-G2.9e10", "CV", "rough", 2.9e10, 1.5e5, 50e6, 0),
    ("bm-smooth-G2.9e10", "BM", "smooth", 2.9e10, 1.5e5, 30e6, 0),
    ("bm-rough-G2.9e10", "BM", "rough", 2.9e10, 1.5e5, 25e6, 0),
    ("cv-smooth-G1.46e9", "CV", "smooth", 1.46e9, 1.5e5, 4e6, 0),
    ("cv-rough-G1.46e9", "CV", "rough", 1.46e9, 1.5e5, 3.5e6, 0),
    ("bm-smooth-G1.46e9", "BM", "smooth", 1.46e9, 1.5e5, 3e6, 0),
    ("bm-rough-G1.46e9", "BM", "rough", 1.46e9, 1.5e5, 2.5e6, 0),
    ("crush-cv-smooth-G2.9e10", "CV", "smooth", 2.9e10, 1.5e5, 20e6, 1),
    ("drained-s3_1.5e5", "drained", "smooth", 2.9e10, 1.5e5, 0.2e6, 0),
    ("drained-s3_3e5", "drained", "smooth", 2.9e10, 3.0e5, 0.4e6, 0),
    ("drained-s3_5e5", "drained", "smooth", 2.9e10, 5.0e5, 0.65e6, 0),
    ("drained-s3_3e5-mr2e-1", "drained", "smooth", 2.9e10, 3.0e5, 0.4e6, 0),
    ("constp-p4e7", "constant_p", "smooth", 2.9e10, 4.0e7, 40e6, 0),
    ("constp-p4.7e7", "constant_p", "smooth", 2.9e10, 4.7e7, 47e6, 0),
]
# runs with rolling resistance: run id -> (mu_roll, M at critical state over M_TRUE)
ROLLING = {"drained-s3_3e5-mr2e-1": (0.2, 1.35)}
DRAINED_ONLY = [r for r in FULL_RUNS if r[1] == "drained" and r[0] not in ROLLING]


def e_on_line(p):
    return GAMMA - LAMBDA * math.log(p / P_REF)


def _series(method, contact, g, sigma0, p_cs, n=251, offset_e=0.0, m_cs=M_TRUE):
    ea = np.linspace(0.0, FINAL, n)
    fast = np.exp(-ea / 0.004)
    p0 = sigma0
    p = p_cs + (p0 - p_cs) * fast
    q = m_cs * p_cs * (1 - fast) * (1 + 0.4 * np.exp(-ea / 0.01) * (1 - fast))
    q = q * (1 - np.exp(-ea / 0.0005))
    e_cs = e_on_line(p_cs) + offset_e
    e0 = e_cs if method == "CV" else e_cs - 0.03
    e = e_cs + (e0 - e_cs) * fast
    ev = -np.log((1 + e) / (1 + e0))
    eq = ea - ev / 3.0
    stiff = 1.0 if g > 1e10 else 0.3
    df = pd.DataFrame({
        "step": np.arange(n, dtype=np.int64) * 100,
        "time_s": ea / 50.0,
        "axial_strain": ea,
        "vol_strain": ev,
        "shear_strain": eq,
        "sxx": p - q / 3, "syy": p - q / 3, "szz": p + 2 * q / 3,
        "p_eff": p, "q": q,
        "excess_pore_pressure": (sigma0 - (p - q / 3)) if method in ("CV", "BM") else 0.0 * ea,
        "void_ratio": e,
        "volume": 1e-7 * (1 + e) / (1 + e0),
        "servo_error": np.full(n, 1e-4),
        "coordination": 4.6 - 0.8 * fast + (0.2 if contact == "rough" else 0.0),
        "mech_coordination": 5.5 - 0.5 * fast,
        "fabric_dev": 0.045 + 0.04 * np.exp(-((ea - 0.05) / 0.03) ** 2) - 0.045 * fast,
        "overlap_mean": 0.01 * stiff ** -1 * (1 - 0.5 * fast) * (p_cs / 60e6) ** (2 / 3),
        "overlap_max": 0.12 * stiff ** -1 * (1 - 0.5 * fast) * (p_cs / 60e6) ** (2 / 3),
        "rattler_fraction": np.full(n, 0.1),
        "n_contacts": np.full(n, 2300, dtype=np.int64),
        "n_particles": np.full(n, 1000, dtype=np.int64),
        "ke": np.full(n, 1e-9),
    })
    # fix triax gives P_a and K_f on the BM path alone (NaN elsewhere)
    df["fluid_pressure_abs"] = np.nan
    df["fluid_bulk_modulus"] = np.nan
    df["bm_stored_strain"] = 0.0
    df["bm_bound_active"] = 0.0
    df["pore_volume"] = 1e-7 * e / (1 + e0)
    for name in ("bm_bound_active_share", "bm_air_volume", "bm_dilatancy_bound",
                 "bm_air_bound_share"):
        df[name] = np.nan
    df["axial_strain_rate"] = 50.0
    df["dt_s"] = 3e-8
    df["particle_step_min_s"] = 9e-8
    if method == "BM":
        u = -(p - p0)
        pa = np.clip(PATM + u, 0.25 * PATM, sigma0 + PATM)
        df["fluid_pressure_abs"] = pa
        df["fluid_bulk_modulus"] = 1.0 / (1.0 / KW + (1 - SR) / pa)
        df["bm_stored_strain"] = 1e-4 * fast
        df["bm_bound_active"] = (ea > 0.01).astype(float)
        df["bm_bound_active_share"] = np.cumsum(df["bm_bound_active"]) / np.arange(1, n + 1)
        df["bm_air_volume"] = (1 - SR) * e0 / (1 + e0)
        df["bm_dilatancy_bound"] = 0.07
        df["bm_air_bound_share"] = df["bm_bound_active_share"]
        df["pore_volume"] = 1e-7 * e / (1 + e0)
    return df


def _write_series(path, df):
    with open(path, "w") as f:
        f.write("# " + " ".join(df.columns) + "\n")
        for row in df.itertuples(index=False):
            f.write(" ".join(repr(float(v)) if isinstance(v, float) else str(v) for v in row)
                    + "\n")


def _distributions(seed: int, p_cs: float, stiff: float) -> tuple[dict, dict]:
    """Contact histograms at the start and the end, as a run file has them: lognormal
    overlaps around the series' mean, normals gathered towards the axis as it is loaded."""
    rng = np.random.default_rng(seed)
    snaps = []
    for k, (mean, squeeze) in enumerate([(0.002 / stiff, 1.0), (0.01 / stiff * (p_cs / 60e6) ** (2 / 3),
                                                                  0.7)]):
        n = 3000 + 100 * k
        ov = mean * rng.lognormal(-0.5, 1.0, n)
        v = rng.normal(size=(n, 3))
        v[:, :2] *= squeeze                    # more normals near the axial (z) direction
        v /= np.linalg.norm(v, axis=1)[:, None]
        counts, below, above = distributions.overlap_counts(ov)
        snaps.append((counts, below, above, distributions.normal_counts(v), n))
    data = {
        "dist_strain_reached": (("dist_strain",), np.array([0.0, FINAL])),
        "dist_n_contacts": (("dist_strain",), np.array([s[4] for s in snaps])),
        "overlap_count": (("dist_strain", "overlap_bin"), np.array([s[0] for s in snaps])),
        "overlap_count_below": (("dist_strain",), np.array([s[1] for s in snaps])),
        "overlap_count_above": (("dist_strain",), np.array([s[2] for s in snaps])),
        "normal_count": (("dist_strain", "normal_bin"), np.array([s[3] for s in snaps])),
    }
    bounds, coords = distributions.bins()
    data.update(bounds)
    coords["dist_strain"] = np.array([0.0, FINAL])
    return data, coords


def make_runs(work: Path, runs=FULL_RUNS) -> list[Path]:
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    out = []
    for rid, method, contact, g, s0, p_cs, crush in runs:
        # runs off the reference line (BM, rough, other G, crushing) lie beneath it
        off = 0.0 if (contact == "smooth" and method != "BM" and g > 1e10 and not crush) else -0.02
        mu_roll, m_factor = ROLLING.get(rid, (0.0, 1.0))
        df = _series(method, contact, g, s0, p_cs, offset_e=off, m_cs=M_TRUE * m_factor)
        meta = {
            "run_id": rid, "method": method, "contact": contact, "shear_modulus": g,
            "confining_stress": s0, "crushing": crush, "strain_rate": 50.0, "d50": 7.2e-4,
            "density": 2675.0, "timestep_s": 3e-8 if g > 1e10 else 1.4e-7, "n_steps": 160000,
            "wall_time_s": 55.0, "seed": 11, "settings_digest": "abc", "lammps_version": "22 Jul 2025",
            "package_version": "0.1.0", "git_commit": "deadbeef", "study": "synthetic",
            "final_strain": FINAL, "n_particles": 1000, "d_min": 3.0e-4, "d_max": 1.0e-3,
            "cs_window": 0.05,
            **({"rolling_friction": mu_roll} if mu_roll else {}),
        }
        s, m, nc = work / f"{rid}.series.txt", work / f"{rid}.json", work / f"{rid}.nc"
        _write_series(s, df)
        m.write_text(json.dumps(meta))
        runfile.write_run(s, m, nc, window=0.05, rate_tol=0.05, e_tol=0.005,
                          distributions=_distributions(len(out), p_cs, 1.0 if g > 1e10 else 0.3))
        if crush:  # a PSD before shearing and at 15 %
            with xr.open_dataset(nc) as ds:
                ds = ds.load()
            d = np.geomspace(1e-4, 1e-3, 12)
            before = 100 * (np.log(d / 3e-4).clip(0) / np.log(1e-3 / 3e-4)).clip(0, 1)
            after = np.maximum(before, 100 * (1 - np.exp(-(d / 2e-4) ** 2)) * 0.5)
            ds["psd_diameter"] = ("psd_point", d)
            ds["psd_passing"] = (("psd_stage", "psd_point"), np.vstack([before, after]))
            ds["psd_stage_strain"] = ("psd_stage", np.array([0.0, 0.15]))
            ds.to_netcdf(nc)
        out.append(nc)
    return out


# cyclic runs (runs.cyclic): run id, method, S_r, CSR; N_L = 15 (CRR_TRUE / CSR)^4 by the
# pore-pressure ratio (S_r 0.95: CRR_TRUE x 1.2), the double amplitude half a cycle later
CYCLIC_RUNS = [(f"cyc-{m.lower()}-smooth-G2.9e10{'-sr0.95' if sr else ''}-csr{c:g}", m, sr, c)
               for m, sr in (("CV", None), ("BM", 0.95)) for c in (0.15, 0.2, 0.3)]
CRR_TRUE = 0.2


def cyclic_nl(sr, csr) -> float:
    crr = CRR_TRUE * (1.2 if sr else 1.0)
    return 15.0 * (crr / csr) ** 4


def make_cyclic_runs(work: Path, runs=CYCLIC_RUNS, n_max=60, per_cycle=40) -> list[Path]:
    """Cyclic run files through demtriax.data.cyclic.write_run: q = q_cyc sin(2 pi N), r_u
    rising to 1 at N_L, the strain amplitude growing past it, Z_m falling through 4."""
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    out = []
    s0 = 1.5e5
    for rid, method, sr, csr in runs:
        nl = cyclic_nl(sr, csr)
        n_end = min(n_max, nl + 1.5)
        n = np.arange(int(round(n_end * per_cycle)) + 1) / per_cycle
        ru = np.clip(n / nl, 0, 1) ** 2
        amp = 0.002 * np.exp(np.clip(n - nl, None, 0) * 2.0) + 0.06 * np.clip(n - nl, 0, 1)
        ea = amp * np.sin(2 * np.pi * n)
        da = np.array([np.ptp(ea[max(0, k - per_cycle):k + 1]) for k in range(n.size)])
        p = s0 * (1 - ru) + 1.0
        q = 2 * csr * s0 * np.sin(2 * np.pi * n) * np.minimum(1.0, p / (0.3 * s0))
        df = pd.DataFrame({"step": np.arange(n.size) * 100, "time_s": n * 0.01,
                           "axial_strain": ea, "vol_strain": 0.0, "shear_strain": ea,
                           "sxx": p - q / 3, "syy": p - q / 3, "szz": p + 2 * q / 3,
                           "p_eff": p, "q": q, "excess_pore_pressure": s0 - p,
                           "void_ratio": 0.6, "volume": 1e-7, "servo_error": 1e-3,
                           "coordination": 5.0 - 2.0 * ru, "mech_coordination": 5.2 - 1.5 * ru,
                           "fabric_dev": 0.05 * np.sin(2 * np.pi * n), "overlap_mean": 1e-3,
                           "overlap_max": 1e-2, "rattler_fraction": 0.1 + 0.3 * ru,
                           "n_contacts": 2000, "n_particles": 1000, "ke": 1e-12})
        for name in ("fluid_pressure_abs", "fluid_bulk_modulus", "bm_stored_strain",
                     "bm_bound_active", "pore_volume", "bm_bound_active_share",
                     "bm_air_volume", "bm_dilatancy_bound", "bm_air_bound_share"):
            df[name] = np.nan
        df["axial_strain_rate"] = 50.0
        df["dt_s"] = 3e-8
        df["particle_step_min_s"] = 9e-8
        df["cycle"] = n
        df["q_aim"] = 2 * csr * s0 * np.sin(2 * np.pi * n)
        df["double_amplitude"] = da
        df["pore_pressure_ratio"] = ru
        first_da = n[np.argmax(da >= 0.05)] if (da >= 0.05).any() else -1.0
        df["n_liq_strain"] = np.where((first_da >= 0) & (n >= first_da), first_da, -1.0)
        df["n_liq_ru"] = np.where(n >= nl, nl, -1.0)
        df["legs"] = np.floor(2 * n + 0.5) + 1
        meta = {"run_id": rid, "method": method, "contact": "smooth", "shear_modulus": 2.9e10,
                "confining_stress": s0, "crushing": 0, "strain_rate": 50.0, "d50": 7.2e-4,
                "density": 2675.0, "timestep_s": 3e-8, "n_steps": int(df["step"].iloc[-1]),
                "wall_time_s": 20.0, "seed": 11, "settings_digest": "abc",
                "lammps_version": "22 Jul 2025", "package_version": "0.1.0",
                "git_commit": "deadbeef", "study": "synthetic", "final_strain": FINAL,
                "cyclic": 1, "csr": csr, "saturation": sr, "friction_prep": 0.0,
                "q_cyc": 2 * csr * s0, "n_max": n_max}
        s, m, nc = work / f"{rid}.series.txt", work / f"{rid}.json", work / f"{rid}.nc"
        _write_series(s, df)
        m.write_text(json.dumps(meta))
        cyclic.write_run(s, m, nc)
        out.append(nc)
    return out


def make_study(work: Path, runs=FULL_RUNS, name="study.nc", study_attrs=None,
               cyclic_runs=None) -> Path:
    """Per-run files and the gathered study file; returns the study file's path.  With
    the full set of runs the cyclic runs (CYCLIC_RUNS) are in it too, unless given."""
    work = Path(work)
    if cyclic_runs is None:
        cyclic_runs = CYCLIC_RUNS if runs is FULL_RUNS else []
    paths = make_runs(work / "runs", runs) + make_cyclic_runs(work / "cyclic", cyclic_runs)
    out = work / name
    attrs = {"study": "synthetic", "config_yaml": "study: synthetic\nseed: 11\n",
             "bm_K_w": KW, "bm_S_r": SR, "bm_P_atm": PATM}
    attrs.update(study_attrs or {})
    gather.gather(paths, out, work / "cs_summary.csv", axial_grid_points=251,
               expected_runs=[r[0] for r in runs] + [r[0] for r in cyclic_runs],
               study_attrs=attrs)
    return out
