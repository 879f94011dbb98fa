"""The cyclic runs' figures and tables (study.nc's cyclic part, demtriax.data.cyclic).

Figures C1 (strain, pore-pressure ratio and Z_m against cycles), C2 (the p'-q paths) and
C3 (CSR against N_L, with the CRR at 15 cycles); tables `cyclic` (N_L per run) and `crr`
(the cyclic resistance ratio per kind of run).  A kind is the runs that differ by CSR
alone: one stress path, contact law, G, S_r and preparation friction.
"""

from __future__ import annotations

import math

import numpy as np

from demtriax.data import cyclic as cyc
from demtriax.data.stats import DEFAULT_CONFIDENCE, mean_ci
from demtriax.report import figures as figs
from demtriax.report.tables import Table, fmt, fmt_ci

# the isostatic Z_m of frictional spheres (physics.md section 11)
ISOSTATIC_ZM = 4.0


def _study(ctx):
    ds = ctx.full if ctx.full is not None else ctx.ds
    if ds is None or ds.sizes.get("cyclic_run", 0) == 0:
        raise figs.Skip("no runs of runs.cyclic in the study")
    return ds


def kinds(ds) -> dict[tuple, list[int]]:
    """Kind -> indices of its runs, by CSR; kinds in the order CV, then BM by falling S_r."""
    out: dict[tuple, list[int]] = {}
    for i, r in enumerate(ds["cyclic_run"].values):
        out.setdefault(cyc.kind_of(ds, str(r)), []).append(i)
    csr = ds["cyclic_csr"].values.astype(float)
    for k in out:
        out[k].sort(key=lambda i: csr[i])

    def order(kind):
        sr = kind[3]
        return (kind[0] != "CV", -(2.0 if sr is None else sr), kind[1], -kind[2])
    return dict(sorted(out.items(), key=lambda kv: order(kv[0])))


def kind_label(kind: tuple, all_kinds) -> str:
    """A kind's label, naming what differs between the study's kinds (and the path)."""
    path, contact, g, sr, mp = kind
    parts = [path + (f" S_r = {sr:g}" if path == "BM" and sr is not None else "")]
    if len({k[1] for k in all_kinds}) > 1:
        parts.append(contact)
    if len({k[2] for k in all_kinds}) > 1:
        parts.append(f"G = {g / 1e9:.3g} GPa")
    if len({str(k[4]) for k in all_kinds}) > 1 and mp is not None:
        parts.append(f"μ_prep = {mp:g}")
    return ", ".join(parts)


def _csr_colours(ds):
    csr = ds["cyclic_csr"].values.astype(float)
    levels = sorted(set(csr.tolist()))
    cmap = figs._colormap("viridis")
    shade = {c: cmap(0.1 + 0.75 * k / max(1, len(levels) - 1)) for k, c in enumerate(levels)}
    return [shade[c] for c in csr]


def fig_cyclic_response(ctx):
    """Rows: eps_a, r_u and Z_m against N; a column per kind; a line per CSR."""
    ds = _study(ctx)
    groups = kinds(ds)
    n = ds["cycle"].values.astype(float)
    colours = _csr_colours(ds)
    rows = (("cyclic_axial_strain", 100.0, "ε_a [%]"),
            ("cyclic_pore_pressure_ratio", 1.0, "r_u = 1 − p'/p'₀ [-]"),
            ("cyclic_mech_coordination", 1.0, "Z_m [-]"))
    ncol = len(groups)
    fig = figs._figure(figsize=(3.1 * ncol + 0.8, 2.3 * len(rows) + 0.4), layout="constrained")
    axes = fig.subplots(len(rows), ncol, squeeze=False, sharex=True, sharey="row")
    for c, (kind, idx) in enumerate(groups.items()):
        for r, (name, scale, ylabel) in enumerate(rows):
            ax = axes[r][c]
            for i in idx:
                for j in range(ds.sizes["replicate"]):     # each replicate: a mean would end
                    y = ds[name].values[i, j].astype(float) * scale   # at the first to stop
                    line, = ax.plot(n, y, color=colours[i], linewidth=0.8, alpha=0.8,
                                    label=f"CSR = {float(ds['cyclic_csr'].values[i]):g}")
                    line.set_gid(figs.DATA_GID)
            if name == "cyclic_mech_coordination":
                ax.axhline(ISOSTATIC_ZM, **figs._PAPER, label=f"isostatic Z_m = {ISOSTATIC_ZM:g}")
            if r == 0:
                ax.set_title(kind_label(kind, groups), fontsize=8)
            if c == 0:
                ax.set_ylabel(ylabel)
            if r == len(rows) - 1:
                ax.set_xlabel("cycles N [-]")
    handles, labels = axes[0][0].get_legend_handles_labels()
    seen = dict(zip(labels, handles))
    for ax in axes[-1]:
        h, lab = ax.get_legend_handles_labels()
        seen.update(zip(lab, h))
    fig.legend(list(seen.values()), list(seen.keys()), loc="outside lower center",
               ncol=min(len(seen), 5), frameon=False)
    return fig, ["one line per replicate (each ends at its own liquefaction or n_max)"]


def fig_cyclic_paths(ctx):
    """q against p' of the first replicate, a panel per kind, a line per CSR."""
    ds = _study(ctx)
    groups = kinds(ds)
    colours = _csr_colours(ds)
    fig, axes = figs._new_figure(len(groups), width=3.2, height=3.1)
    for ax, (kind, idx) in zip(axes, groups.items()):
        for i in idx:
            p = ds["cyclic_p_eff"].values[i, 0].astype(float) / 1e3
            q = ds["cyclic_q"].values[i, 0].astype(float) / 1e3
            line, = ax.plot(p, q, color=colours[i], linewidth=0.8,
                            label=f"CSR = {float(ds['cyclic_csr'].values[i]):g}")
            line.set_gid(figs.DATA_GID)
        ax.set(xlabel="p' [kPa]", title=kind_label(kind, groups))
        ax.axhline(0.0, color="0.7", linewidth=0.6)
    axes[0].set_ylabel("q [kPa]")
    h, lab = axes[0].get_legend_handles_labels()
    fig.legend(h, lab, loc="outside lower center", ncol=min(len(lab), 5), frameon=False)
    return fig, ["replicate 0 (a path is not averaged over samples); every 1/40 cycle"]


def fig_csr_nl(ctx):
    """CSR against N_L per kind, for each criterion: every replicate, the mean with its 95 %
    interval; runs not liquefied by their end as open triangles at their last cycle."""
    ds = _study(ctx)
    groups = kinds(ds)
    fig, axes = figs._new_figure(len(cyc.CRITERIA), width=3.9, height=3.4)
    markers = "osD^vP*X"
    for ax, (crit, (col, text)) in zip(axes, cyc.CRITERIA.items()):
        for g, (kind, idx) in enumerate(groups.items()):
            colour = figs._colormap("tab10")(g % 10)
            csr = ds["cyclic_csr"].values[idx].astype(float)
            nl = ds[f"cyclic_{col}"].values[idx].astype(float)
            n_end = ds["cyclic_cycles_end"].values[idx].astype(float)
            done = np.isfinite(nl)
            for j in range(nl.shape[1]):
                ax.plot(nl[done[:, j], j], csr[done[:, j]], markers[g % 8], color=colour,
                        alpha=0.35, markersize=3.5, gid=figs.DATA_GID)
                ax.plot(n_end[~done[:, j], j], csr[~done[:, j]], ">", color=colour,
                        alpha=0.35, markersize=4, markerfacecolor="none")
            # N_L spans decades: the geometric mean and the t interval of log N_L
            all_done = done.all(axis=1)
            stats = [mean_ci(np.log(nl[r]), DEFAULT_CONFIDENCE) if all_done[r] else None
                     for r in range(len(idx))]
            mean, lo, hi = (np.array([math.exp(st[key]) if st and math.isfinite(st[key])
                                      else math.nan for st in stats])
                            for key in ("mean", "ci_low", "ci_high"))
            xerr = np.vstack([mean - lo, hi - mean])
            xerr = np.where(np.isfinite(xerr), xerr, 0.0)
            if all_done.any():
                bars = ax.errorbar(mean[all_done], csr[all_done], xerr=xerr[:, all_done],
                                   fmt=markers[g % 8] + "-", color=colour, capsize=3,
                                   linewidth=1, label=kind_label(kind, groups))
                bars[0].set_gid(figs.DATA_GID)
        ax.axvline(cyc.CRR_CYCLES, **figs._PAPER, label=f"N_L = {cyc.CRR_CYCLES:g} (CRR)")
        ax.set_xscale("log")
        from matplotlib.ticker import NullFormatter, ScalarFormatter  # noqa: PLC0415

        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set(xlabel="cycles to liquefaction N_L [-]", ylabel="CSR = q_cyc/(2σ'₀) [-]",
               title=f"({'ab'[list(cyc.CRITERIA).index(crit)]}) {text}")
    seen = {}
    for ax in axes:
        h, lab = ax.get_legend_handles_labels()
        seen.update(zip(lab, h))
    fig.legend(list(seen.values()), list(seen.keys()), loc="outside lower center",
               ncol=min(len(seen), 3), frameon=False)
    return fig, ["small markers: each replicate; lines: the geometric mean of the replicates "
                 "with the 95 % interval of log N_L, where every replicate liquefied; open "
                 "triangles: not liquefied by the run's end (its last cycle)"]


# --------------------------------------------------------------------------- tables
def _crr_text(value, status) -> str:
    if not math.isfinite(value):
        return "n/a"
    return {"lower bound": "≥ ", "above": "> ", "below": "< "}.get(status, "") + fmt(value, digits=3)


def cyclic_table(ds):
    """A row per cyclic run: N_L of each criterion (mean and 95 % interval over the
    replicates that liquefied, with how many did), Z_m at the start and at liquefaction."""
    import pandas as pd  # noqa: PLC0415

    header = ["run", "CSR", "N_L, double amplitude", "liquefied", "N_L, r_u", "liquefied",
              "Z_m at the start", "Z_m at N_L (r_u)", "cycles at the end"]
    rows, records = [], []
    n = ds.sizes.get("cyclic_run", 0)
    k = ds.sizes.get("replicate", 1)
    groups = kinds(ds) if n else {}
    label = {i: kind_label(kind, groups) for kind, idx in groups.items() for i in idx}
    for kind, idx in groups.items():
        for i in idx:
            rec = {"run": str(ds["cyclic_run"].values[i]), "kind": label[i],
                   "csr": float(ds["cyclic_csr"].values[i])}
            row = [label[i], fmt(rec["csr"])]
            for crit, (col, _) in cyc.CRITERIA.items():
                m, lo, hi = (float(ds[f"cyclic_{col}_{s}"].values[i])
                             for s in ("mean", "ci_low", "ci_high"))
                done = int(np.nansum(ds[f"cyclic_liquefied_{crit}"].values[i]))
                row += [fmt_ci(m, lo, hi), f"{done} of {k}"]
                rec.update({f"{col}_mean": m, f"{col}_ci_low": lo, f"{col}_ci_high": hi,
                            f"liquefied_{crit}": done})
            for name in ("mech_coordination_start", "mech_coordination_at_liq", "cycles_end"):
                m, lo, hi = (float(ds[f"cyclic_{name}_{s}"].values[i])
                             for s in ("mean", "ci_low", "ci_high"))
                row.append(fmt_ci(m, lo, hi))
                rec[f"{name}_mean"] = m
            rows.append(row)
            records.append(rec)
    notes = [f"Means over the replicates that liquefied (of {k}) with their 95 % Student-t "
             "interval; an N_L mean over fewer than all replicates is biased low (the others "
             "had not liquefied by their end)."]
    return Table("cyclic", "Cyclic runs: cycles to liquefaction", header, rows,
                 pd.DataFrame.from_records(records), notes)


def crr_table(ds, confidence: float = DEFAULT_CONFIDENCE):
    """A row per kind and criterion: the CRR at N_L = 15 of each replicate, their mean and
    interval."""
    import pandas as pd  # noqa: PLC0415

    header = ["runs", "criterion", "CSRs", "CRR per replicate", "CRR (mean, 95 % interval)",
              "CRR − CV's, paired"]
    rows, records = [], []
    if ds.sizes.get("cyclic_run", 0):
        groups = kinds(ds)
        for row in cyc.crr_table(ds, confidence):
            kind = (row["stress_path"], row["contact"], row["shear_modulus"], row["saturation"],
                    row["friction_prep"])
            per = ", ".join(_crr_text(v, s) for v, s in zip(row["crr"], row["status"]))
            bounds = [s for s in row["status"] if s in ("above", "below")]
            rows.append([kind_label(kind, groups), cyc.CRITERIA[row["criterion"]][1],
                         ", ".join(f"{c:g}" for c in row["csr"]), per,
                         (f"{'>' if bounds[0] == 'above' else '<'} {fmt(row['mean'], digits=3)} "
                          "(every replicate)" if len(bounds) == len(row["crr"])
                          and len(set(bounds)) == 1 else
                          fmt_ci(row["mean"], row["ci_low"], row["ci_high"])
                          + ("" if row["n"] == len(row["crr"]) else
                             f" ({row['n']} of {len(row['crr'])} replicates)")
                          + (f"; bounds in {len(bounds)}" if bounds else "")),
                         "—" if row["stress_path"] == "CV" else
                         fmt_ci(row["minus_cv_mean"], row["minus_cv_ci_low"],
                                  row["minus_cv_ci_high"])])
            records.append({**{k: v for k, v in row.items() if k not in ("crr", "status", "csr")},
                            "kind": kind_label(kind, groups),
                            "crr_replicates": ";".join(fmt(v, digits=3) for v in row["crr"]),
                            "status": ";".join(row["status"])})
    notes = [f"CRR: the CSR at N_L = {cyc.CRR_CYCLES:g}, per replicate by linear interpolation "
             "in log N_L between the two CSRs that bracket it (≥: the lower CSR of the bracket "
             "had not liquefied by its end, so its N_L is only a lower bound and the CRR at "
             "least the value); > the largest CSR where none liquefied within 15 cycles, < the "
             "smallest where all did; n/a where a run ended before 15 cycles unliquefied. A mean "
             "with a bound among its replicates is the mean of the values and bounds. The "
             "difference from CV's is taken per replicate (the runs share its sample), its "
             "interval over the replicates."]
    return Table("crr", f"Cyclic resistance ratio at N_L = {cyc.CRR_CYCLES:g}", header, rows,
                 pd.DataFrame.from_records(records), notes)
