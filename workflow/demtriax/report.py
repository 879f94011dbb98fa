"""Figures and a markdown index for a study file (``study.nc``).

    python -m demtriax.report STUDY_NC OUT_DIR

Writes (150 dpi PNG, Agg backend):

* ``fig_a_q_p_axial.png``      q and p' against axial strain (two panels)
* ``fig_b_stress_path.png``    stress paths q-p' (critical states marked)
* ``fig_c_coordination.png``   Z and Z_m against axial strain (two panels)
* ``fig_d_stress_ratio.png``   q/p' against axial strain

and ``report.md`` plus ``index.html`` (same content) listing the figures and
the critical-state summary per run. A figure whose data is absent (no runs,
variable missing or all NaN) is skipped with a note in both; a stale copy of
it from an earlier report is removed so that nothing out of date looks
current. ``index.html`` is written last. All files are written atomically.
"""

from __future__ import annotations

import argparse
import html
import math
import sys
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .critical_state import stress_ratio
from .netcdf_io import atomic_output

__all__ = ["FIGURES", "make_report", "run_labels", "format_stress", "format_modulus", "main"]

DPI = 150
STYLE = {
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 7,
    "lines.linewidth": 1.2,
    "axes.grid": True,
    "grid.alpha": 0.3,
}
_LINESTYLE = {"smooth": "-", "rough": "--"}

# file name -> (title, variables it needs)
FIGURES = {
    "fig_a_q_p_axial.png": ("(a) q and p' against axial strain", ("q", "p_eff")),
    "fig_b_stress_path.png": ("(b) stress paths q-p'", ("q", "p_eff")),
    "fig_c_coordination.png": (
        "(c) coordination numbers Z and Z_m against axial strain",
        ("coordination", "mech_coordination"),
    ),
    "fig_d_stress_ratio.png": ("(d) stress ratio q/p' against axial strain", ("q", "p_eff")),
}


# --------------------------------------------------------------------------- #
# labels and units
# --------------------------------------------------------------------------- #
def format_stress(value_pa) -> str:
    """'300 kPa' / '40 MPa' (3 significant digits)."""
    v = float(value_pa)
    if not math.isfinite(v):
        return "n/a"
    if abs(v) >= 1e6:
        return f"{v / 1e6:.3g} MPa"
    return f"{v / 1e3:.3g} kPa"


def format_modulus(value_pa) -> str:
    """'29 GPa' / '500 MPa' (3 significant digits)."""
    v = float(value_pa)
    if not math.isfinite(v):
        return "n/a"
    if abs(v) >= 1e9:
        return f"{v / 1e9:.3g} GPa"
    return f"{v / 1e6:.3g} MPa"


def run_labels(ds: xr.Dataset) -> list[str]:
    """Human-readable labels, one per run, e.g. "CV smooth G=29 GPa",
    "drained σ'3=300 kPa", "constant p'=40 MPa".

    Runs whose base labels coincide get the attributes that differ between
    them appended (contact, G, σ'0, crushing); remaining duplicates get the
    run id in brackets.
    """
    n = ds.sizes.get("run", 0)
    if n == 0:
        return []
    method = [str(v) for v in ds["method"].values]
    contact = [str(v) for v in ds["contact"].values]
    g = ds["shear_modulus"].values.astype(float)
    s0 = ds["confining_stress"].values.astype(float)
    crush = ds["crushing"].values.astype(int)
    run_ids = [str(r) for r in ds["run"].values]

    labels = []
    for i in range(n):
        m = method[i]
        if m in ("CV", "BM"):
            labels.append(f"{m} {contact[i]} G={format_modulus(g[i])}")
        elif m == "drained":
            labels.append(f"drained σ'3={format_stress(s0[i])}")
        elif m == "constant_p":
            labels.append(f"constant p'={format_stress(s0[i])}")
        else:
            labels.append(f"{m} σ'0={format_stress(s0[i])}")

    extras = (
        lambda i: contact[i],
        lambda i: f"G={format_modulus(g[i])}",
        lambda i: f"σ'0={format_stress(s0[i])}",
        lambda i: "crushing" if crush[i] else "no crushing",
    )
    for extra in extras:
        groups = {}
        for i, lab in enumerate(labels):
            groups.setdefault(lab, []).append(i)
        for members in groups.values():
            if len(members) < 2:
                continue
            texts = [extra(i) for i in members]
            if len(set(texts)) > 1:
                for i, text in zip(members, texts):
                    if text not in labels[i].split(" "):
                        labels[i] = f"{labels[i]} {text}"
    counts = {lab: labels.count(lab) for lab in labels}
    return [f"{lab} [{rid}]" if counts[lab] > 1 else lab for lab, rid in zip(labels, run_ids)]


def _stress_unit(ds, names=("p_eff", "q")):
    vals = [np.abs(ds[n].values[np.isfinite(ds[n].values)]) for n in names if n in ds]
    vals = [v for v in vals if v.size]
    peak = max((float(v.max()) for v in vals), default=0.0)
    return (1e6, "MPa") if peak >= 1e6 else (1e3, "kPa")


# --------------------------------------------------------------------------- #
# figures
# --------------------------------------------------------------------------- #
def _missing_reason(ds, names):
    if ds.sizes.get("run", 0) == 0:
        return "no runs in the study"
    for name in names:
        if name not in ds:
            return f"variable '{name}' absent from the study file"
        if not np.isfinite(ds[name].values).any():
            return f"variable '{name}' has no finite values"
    return None


def _new_figure(ncols):
    fig = Figure(figsize=(3.6 * ncols + 0.6, 3.4), layout="constrained")
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(1, ncols, k + 1) for k in range(ncols)]
    return fig, axes


def _styles(ds):
    n = ds.sizes["run"]
    cmap_name = "tab10" if n <= 10 else "tab20"
    import matplotlib

    cmap = matplotlib.colormaps[cmap_name]
    colours = [cmap(i % cmap.N) for i in range(n)]
    contacts = [str(c) for c in ds["contact"].values]
    return [dict(color=colours[i], linestyle=_LINESTYLE.get(contacts[i], "-")) for i in range(n)]


def _legend(ax, n):
    ax.legend(loc="best", ncol=1 if n <= 8 else 2, frameon=False)


def _fig_q_p(ds, labels, styles):
    scale, unit = _stress_unit(ds)
    ea = ds["axial_strain"].values * 100.0
    fig, (ax_q, ax_p) = _new_figure(2)
    for i in range(ds.sizes["run"]):
        ax_q.plot(ea, ds["q"].values[i] / scale, label=labels[i], **styles[i])
        ax_p.plot(ea, ds["p_eff"].values[i] / scale, label=labels[i], **styles[i])
    ax_q.set(xlabel="axial strain ε_a [%]", ylabel=f"deviatoric stress q [{unit}]")
    ax_p.set(xlabel="axial strain ε_a [%]", ylabel=f"mean effective stress p' [{unit}]")
    _legend(ax_q, len(labels))
    return fig


def _fig_stress_path(ds, labels, styles):
    scale, unit = _stress_unit(ds)
    fig, (ax,) = _new_figure(1)
    fig.set_size_inches(4.8, 4.0)
    p_cs = ds["p_cs"].values if "p_cs" in ds else np.full(ds.sizes["run"], np.nan)
    q_cs = ds["q_cs"].values if "q_cs" in ds else np.full(ds.sizes["run"], np.nan)
    reached = ds["cs_reached"].values if "cs_reached" in ds else np.zeros(ds.sizes["run"])
    for i in range(ds.sizes["run"]):
        ax.plot(ds["p_eff"].values[i] / scale, ds["q"].values[i] / scale, label=labels[i], **styles[i])
        if np.isfinite(p_cs[i]) and np.isfinite(q_cs[i]):
            ax.plot(p_cs[i] / scale, q_cs[i] / scale, marker="o", linestyle="none",
                    color=styles[i]["color"],
                    markerfacecolor=styles[i]["color"] if reached[i] else "none")
    ax.set(xlabel=f"mean effective stress p' [{unit}]", ylabel=f"deviatoric stress q [{unit}]")
    if np.nanmin(ds["p_eff"].values) >= 0:
        ax.set_xlim(left=0.0)  # stress paths conventionally shown from the origin
    ax.set_title("markers: critical state (filled = reached)", fontsize=7)
    _legend(ax, len(labels))
    return fig


def _fig_coordination(ds, labels, styles):
    ea = ds["axial_strain"].values * 100.0
    fig, (ax_z, ax_zm) = _new_figure(2)
    for i in range(ds.sizes["run"]):
        ax_z.plot(ea, ds["coordination"].values[i], label=labels[i], **styles[i])
        ax_zm.plot(ea, ds["mech_coordination"].values[i], label=labels[i], **styles[i])
    ax_z.set(xlabel="axial strain ε_a [%]", ylabel="coordination number Z")
    ax_zm.set(xlabel="axial strain ε_a [%]", ylabel="mechanical coordination number Z_m")
    _legend(ax_z, len(labels))
    return fig


def _fig_stress_ratio(ds, labels, styles):
    ea = ds["axial_strain"].values * 100.0
    fig, (ax,) = _new_figure(1)
    fig.set_size_inches(4.8, 3.6)
    for i in range(ds.sizes["run"]):
        eta = stress_ratio(ds["q"].values[i], ds["p_eff"].values[i])
        ax.plot(ea, eta, label=labels[i], **styles[i])
    ax.set(xlabel="axial strain ε_a [%]", ylabel="stress ratio q/p' [-]")
    _legend(ax, len(labels))
    return fig


_BUILDERS = {
    "fig_a_q_p_axial.png": _fig_q_p,
    "fig_b_stress_path.png": _fig_stress_path,
    "fig_c_coordination.png": _fig_coordination,
    "fig_d_stress_ratio.png": _fig_stress_ratio,
}


# --------------------------------------------------------------------------- #
# report
# --------------------------------------------------------------------------- #
def _fmt(value, scale=1.0, digits=4):
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(v):
        return "n/a"
    return f"{v / scale:.{digits}g}"


def _summary_rows(ds, labels):
    """(header, rows) of the critical-state table; rows empty when no runs."""
    n = ds.sizes.get("run", 0)
    scale, unit = _stress_unit(ds, ("p_cs", "q_cs"))
    header = ["run", "label", "method", "contact", "G", "σ'0", f"p'_cs [{unit}]",
              f"q_cs [{unit}]", "M_cs", "e_cs", "reached", "window [%]"]

    def col(name):
        return ds[name].values if name in ds else np.full(n, np.nan)

    window, reached = col("cs_window"), col("cs_reached")
    rows = []
    for i in range(n):
        r = float(reached[i])
        rows.append([
            str(ds["run"].values[i]),
            labels[i],
            str(ds["method"].values[i]),
            str(ds["contact"].values[i]),
            format_modulus(ds["shear_modulus"].values[i]),
            format_stress(ds["confining_stress"].values[i]),
            _fmt(col("p_cs")[i], scale),
            _fmt(col("q_cs")[i], scale),
            _fmt(col("M_cs")[i]),
            _fmt(col("e_cs")[i]),
            "n/a" if not math.isfinite(r) else ("yes" if int(r) else "no"),
            _fmt(window[i], 0.01),
        ])
    return header, rows


_NO_RUNS = "No runs in the study: no critical-state summary."


def _render_md(provenance, sections, header, rows):
    lines = ["# DEM triaxial study report", ""]
    lines += [f"- {key}: {value}" for key, value in provenance] + ["", "## Figures", ""]
    for title, fname, note in sections:
        lines += [f"### {title}", ""]
        lines += [f"![{title}]({fname})" if fname else f"*Skipped: {note}.*", ""]
    lines += ["## Critical-state summary", ""]
    if rows:
        lines.append("| " + " | ".join(header) + " |")
        lines.append("|" + "---|" * len(header))
        lines += ["| " + " | ".join(r) + " |" for r in rows]
    else:
        lines.append(f"*{_NO_RUNS}*")
    return "\n".join(lines) + "\n"


def _render_html(provenance, sections, header, rows):
    e = html.escape
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           "<title>DEM triaxial study report</title>",
           "<style>body{font-family:sans-serif;max-width:1100px;margin:1em auto;}"
           "table{border-collapse:collapse;font-size:90%}td,th{border:1px solid #bbb;"
           "padding:2px 6px}img{max-width:100%}.skip{color:#a00;font-style:italic}</style>",
           "</head><body>", "<h1>DEM triaxial study report</h1>", "<ul>"]
    out += [f"<li>{e(key)}: {e(str(value))}</li>" for key, value in provenance]
    out += ["</ul>", "<h2>Figures</h2>"]
    for title, fname, note in sections:
        out.append(f"<h3>{e(title)}</h3>")
        if fname:
            out.append(f'<p><img src="{e(fname)}" alt="{e(title)}"></p>')
        else:
            out.append(f'<p class="skip">Skipped: {e(note)}.</p>')
    out.append("<h2>Critical-state summary</h2>")
    if rows:
        out.append("<table><tr>" + "".join(f"<th>{e(h)}</th>" for h in header) + "</tr>")
        out += ["<tr>" + "".join(f"<td>{e(c)}</td>" for c in r) + "</tr>" for r in rows]
        out.append("</table>")
    else:
        out.append(f'<p class="skip">{e(_NO_RUNS)}</p>')
    out += ["</body></html>", ""]
    return "\n".join(out)


def make_report(study_nc, out_dir) -> list[Path]:
    """Write the figures, ``report.md`` and ``index.html`` for ``study_nc``.

    Returns the list of files written: the figures, then ``report.md``, then
    ``index.html`` (written last, so its presence means the report is complete).
    """
    import matplotlib

    study_nc = Path(study_nc)
    out_dir = Path(out_dir)
    if not study_nc.exists():
        raise FileNotFoundError(f"study file not found: {study_nc}")
    with xr.open_dataset(study_nc, engine="netcdf4") as ds:
        ds = ds.load()
    if "run" not in ds.dims:
        raise ValueError(f"{study_nc}: no 'run' dimension; not a study file")
    for name in ("axial_strain", "method", "contact", "shear_modulus", "confining_stress", "crushing"):
        if name not in ds.variables:
            raise ValueError(f"{study_nc}: missing variable {name!r}")
    out_dir.mkdir(parents=True, exist_ok=True)

    labels = run_labels(ds)
    styles = _styles(ds) if ds.sizes["run"] else []
    written: list[Path] = []
    sections = []  # (title, file name or None, skip note)
    with matplotlib.rc_context(STYLE):
        for fname, (title, needs) in FIGURES.items():
            target = out_dir / fname
            reason = _missing_reason(ds, needs)
            if reason is not None:
                if target.exists():
                    target.unlink()  # stale figure of an earlier report
                sections.append((title, None, reason))
                continue
            fig = _BUILDERS[fname](ds, labels, styles)
            with atomic_output(target) as tmp:
                fig.savefig(tmp, format="png", dpi=DPI)
            written.append(target)
            sections.append((title, fname, None))

    attrs = ds.attrs
    provenance = [
        ("study file", study_nc.name),
        ("study", attrs.get("study", "n/a")),
        ("created", attrs.get("creation_time", "n/a")),
        ("package version", attrs.get("package_version", "n/a")),
        ("LAMMPS version", attrs.get("lammps_version", "n/a")),
        ("git commit", attrs.get("git_commit", "n/a")),
        ("config hash", attrs.get("config_hash", "n/a")),
        ("runs", ds.sizes["run"]),
        ("missing runs", attrs.get("missing_runs") or "none"),
    ]
    header, rows = _summary_rows(ds, labels)
    for name, render in (("report.md", _render_md), ("index.html", _render_html)):
        target = out_dir / name
        with atomic_output(target) as tmp:
            tmp.write_text(render(provenance, sections, header, rows), encoding="utf-8")
        written.append(target)
    return written


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m demtriax.report",
        description="Figures, report.md and index.html for a DEM triaxial study file.",
    )
    parser.add_argument("study_nc", metavar="STUDY_NC", help="study netCDF file (from gather)")
    parser.add_argument("out_dir", metavar="OUT_DIR", help="output directory")
    args = parser.parse_args(argv)
    for path in make_report(args.study_nc, args.out_dir):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
