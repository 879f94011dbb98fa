"""The paper's figure set (Keishing & Hanley 2020, Figs 1 and 5-14) from a study file.

Each figure is a ``FigureSpec`` in ``FIGURES``: its number, file stem, title,
caption and builder.  A builder takes a ``Context`` (the study dataset, run
labels and styles, the CSL fit, the paper's values) and returns a matplotlib
``Figure`` and a list of notes, or raises ``Skip`` with the reason the figure
cannot be drawn (its runs or variables are absent).  ``placeholder`` draws
the reason as an image, for the outputs Snakemake expects.

Styling is shared: one colour per run, by family (CV blues, BM oranges,
drained greens, constant p' purples), darker for larger G; smooth contacts
solid, rough dashed, crushing dash-dotted.  Strains are plotted in %, stresses
in MPa, as in the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from demtriax.data.critical_state import secant_shear_modulus, stress_ratio
from demtriax.data.csl import SHEAR_METHODS, csl_void_ratio
from demtriax.plan import registry

__all__ = ["STYLE", "FigureSpec", "FIGURES", "Context", "Skip", "run_styles", "placeholder",
           "build", "axes_with_data"]

STYLE = {
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 7,
    "lines.linewidth": 1.3,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "svg.hashsalt": "demtriax",  # reproducible SVG ids
}
MPA = 1e6
# colours, markers and line styles of the stress paths and contact laws: demtriax.plan.registry
_FAMILY_CMAP = {p.name: p.colormap for p in registry.PATHS.values()}
_MARKER = {p.name: p.marker for p in registry.PATHS.values()}
_LINESTYLE = {c.name: c.linestyle for c in registry.CONTACTS.values()}
_PAPER = dict(color="0.35", linestyle=":", linewidth=1.2)
_BAND = dict(color="0.5", alpha=0.15, linewidth=0)
# the gid of an artist that draws a run's data under a label of its own (axes_with_data)
DATA_GID = "run-data"


class Skip(Exception):
    """The figure cannot be drawn; the message is the reason (shown in the report)."""


@dataclass
class Context:
    ds: object                 # xarray.Dataset: the study's ensemble means (report.ensemble_view)
    labels: list
    styles: list
    csl: dict                  # csl_* attributes (from study.nc or computed)
    ref: dict                  # the paper's values (reference.load_reference)
    bm: dict = field(default_factory=dict)   # K_w_Pa, S_r, P_atm_Pa, ... (reference.bm_constants)
    band: dict = field(default_factory=dict)  # series name -> (low, high) 95 % interval of the mean
    full: object = None        # the study file itself (every replicate)
    plugin: object = None      # the plugin whose laws the figures draw (None: plugin_lib's)


@dataclass(frozen=True)
class FigureSpec:
    key: str            # "fig07"
    number: str         # "7" (the paper's) or "S1"
    stem: str           # file name without extension
    title: str
    caption: str        # what the figure shows
    category: str       # grouping in the reports
    builder: Callable


# --------------------------------------------------------------------------- #
# styles and helpers (matplotlib is imported when a figure is drawn, not with the module:
# the workflow reads FIGURES when it parses its rules)
# --------------------------------------------------------------------------- #
def _figure(**kw):
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: PLC0415
    from matplotlib.figure import Figure  # noqa: PLC0415

    fig = Figure(**kw)
    FigureCanvasAgg(fig)
    return fig


def _colormap(name: str):
    import matplotlib  # noqa: PLC0415

    return matplotlib.colormaps[name]


def run_styles(ds) -> list[dict]:
    """Line styles per run: colour by method family (darker = larger G), linestyle by
    contact (smooth solid, rough dashed; crushing dash-dotted)."""
    n = ds.sizes.get("run", 0)
    method = [str(m) for m in ds["stress_path"].values]
    contact = [str(c) for c in ds["contact"].values]
    g = ds["shear_modulus"].values.astype(float)
    s0 = ds["confining_stress"].values.astype(float)
    crush = ds["crushing"].values.astype(int)
    styles = [None] * n
    for fam in dict.fromkeys(method):
        members = [i for i in range(n) if method[i] == fam]
        members.sort(key=lambda i: (-g[i], contact[i] != "smooth", crush[i], -s0[i]))
        cmap = _colormap(_FAMILY_CMAP.get(fam, "Greys"))
        shades = [0.75] if len(members) == 1 else np.linspace(0.92, 0.45, len(members))
        for i, shade in zip(members, shades):
            styles[i] = {"color": cmap(float(shade)),
                         "linestyle": "-." if crush[i] else _LINESTYLE.get(contact[i], "-")}
    return styles


def display_order(ds) -> list[int]:
    """Run indices in the order of the paper's legends: CV, BM, drained, constant p'; then
    smooth before rough, larger G first, lower stress first."""
    order = {m: k for k, m in enumerate(registry.PATHS)}
    method = [str(m) for m in ds["stress_path"].values]
    contact = [str(c) for c in ds["contact"].values]
    g = ds["shear_modulus"].values.astype(float)
    s0 = ds["confining_stress"].values.astype(float)
    crush = ds["crushing"].values.astype(int)
    return sorted(range(ds.sizes.get("run", 0)),
                  key=lambda i: (order.get(method[i], 9), contact[i] != "smooth", crush[i],
                                 -g[i], s0[i]))


def _new_figure(ncols, width=3.7, height=3.3):
    fig = _figure(figsize=(width * ncols + 0.7, height), layout="constrained")
    axes = [fig.add_subplot(1, ncols, k + 1) for k in range(ncols)]
    return fig, axes


def _legend(ax, n, **kw):
    ax.legend(loc=kw.pop("loc", "best"), ncol=1 if n <= 9 else 2, frameon=False, **kw)


def _finish(fig, ctx, ref_loc="best"):
    """Legends: the runs once, below the panels; the reference lines (paper values, fits)
    inside the panel that draws them (at ``ref_loc``, one for all panels or one each), or,
    with ``ref_loc="outside"``, below the panels after the runs (out of the data)."""
    run_labels = set(ctx.labels)
    runs, seen, outside = [], set(), {}
    locs = [ref_loc] * len(fig.axes) if isinstance(ref_loc, str) else list(ref_loc)
    for ax, loc in zip(fig.axes, locs):
        handles, labels = ax.get_legend_handles_labels()
        refs = {lab: h for h, lab in zip(handles, labels) if lab not in run_labels}
        for h, lab in zip(handles, labels):
            if lab in run_labels and lab not in seen:
                seen.add(lab)
                runs.append(h)
        if refs and loc == "outside":
            outside.update(refs)
        elif refs:
            ax.legend(handles=list(refs.values()), loc=loc, frameon=False)
    below = runs + list(outside.values())
    if below:
        # as many columns as the figure's width holds at the longest label (7 pt text,
        # about 0.055 in a character, and the line's handle)
        longest = max(len(h.get_label()) for h in below)
        fits = max(1, int(fig.get_figwidth() / (0.055 * longest + 0.5)))
        ncol = min(len(below), fits, 4 if fig.get_figwidth() > 6 else (2 if outside else 3))
        rows = -(-len(below) // ncol)
        fig.set_figheight(fig.get_figheight() + 0.17 * rows + 0.1)
        fig.legend(handles=below, labels=[h.get_label() for h in below],
                   loc="outside lower center", ncol=ncol, frameon=False)
    return fig


def _values(ctx, name):
    if name not in ctx.ds:
        raise Skip(f"variable '{name}' absent from the study file")
    return ctx.ds[name].values.astype(float)


def _main_runs(ctx, needs=()) -> list[int]:
    """Sheared runs without crushing (the paper's eight, plus drained and constant p'),
    that have finite values of every variable in ``needs``."""
    ds = ctx.ds
    if ds.sizes.get("run", 0) == 0:
        raise Skip("no runs in the study")
    method = [str(m) for m in ds["stress_path"].values]
    crush = ds["crushing"].values.astype(int)
    idx = [i for i in display_order(ds) if method[i] in SHEAR_METHODS and not crush[i]]
    if not idx:
        raise Skip("no sheared runs without crushing in the study")
    for name in needs:
        vals = _values(ctx, name)
        idx = [i for i in idx if np.isfinite(vals[i]).any()]
        if not idx:
            raise Skip(f"variable '{name}' has no finite values in the sheared runs")
    return idx


def _strain_pct(ctx):
    return ctx.ds["axial_strain"].values.astype(float) * 100.0


def _ref(ctx, *keys, default=None):
    node = ctx.ref
    for k in keys:
        if not isinstance(node, dict) or k not in node:
            return default
        node = node[k]
    return node


def _band(ax, rng, label):
    if rng is not None and len(rng) == 2:
        ax.axhspan(float(rng[0]), float(rng[1]), label=label, **_BAND)


def _plot_runs(ax, ctx, idx, x, y, scale=1.0, band=None, factor=1.0):
    """Each run's curve y (the ensemble mean), divided by `scale`; with `band` (the name of
    the variable y is, times `factor`), its 95 % interval across replicates, shaded."""
    lo_hi = ctx.band.get(band) if band else None
    for i in idx:
        ax.plot(x, y[i] / scale, label=ctx.labels[i], **ctx.styles[i])
        if lo_hi is not None:
            ax.fill_between(x, lo_hi[0][i] * factor / scale, lo_hi[1][i] * factor / scale,
                            color=ctx.styles[i]["color"], alpha=0.18, linewidth=0)


# --------------------------------------------------------------------------- #
# the figures
# --------------------------------------------------------------------------- #
def fig_fluid_bulk_modulus(ctx):
    try:
        from demtriax.physics.bm import fluid_bulk_modulus  # noqa: PLC0415  (the plugin: only for this figure)
        k_w = float(ctx.bm["K_w_Pa"])
        p_atm = float(ctx.bm.get("P_atm_Pa", 1e5))
        s_r_study = float(ctx.bm["S_r"])
        probe = fluid_bulk_modulus(np.array([p_atm]), s_r_study, k_w, plugin=ctx.plugin)
    except (ImportError, OSError, AttributeError) as exc:
        raise Skip(f"the K_f law of the plugin is not available ({exc})") from None
    except KeyError as exc:
        raise Skip(f"BM constant {exc} neither in the study file nor in the reference file") \
            from None
    if not np.isfinite(probe).all():
        raise Skip("the K_f law of the plugin returned non-finite values")
    notes = []
    p_abs = np.logspace(np.log10(0.25 * p_atm) - 0.3, 8.0, 160)
    fig, (ax,) = _new_figure(1, width=5.0, height=3.8)
    s_values = sorted({0.90, 0.92, 0.94, 0.96, 0.98, 1.00, round(s_r_study, 6)})
    cmap = _colormap("viridis")
    for k, s_r in enumerate(s_values):
        kf = np.asarray(fluid_bulk_modulus(p_abs, s_r, k_w, plugin=ctx.plugin), dtype=float)
        bold = math.isclose(s_r, s_r_study, rel_tol=1e-9)
        shade = 0.85 * k / max(1, len(s_values) - 1)
        ax.plot(p_abs / MPA, kf / 1e9, color="k" if bold else cmap(shade),
                linewidth=2.2 if bold else 1.1,
                label=f"S_r = {s_r:.2f}" + (" (study)" if bold else ""))
    ax.axvline(p_atm / MPA, color="0.4", linestyle=":", linewidth=1)
    ax.axvline(0.25 * p_atm / MPA, color="0.4", linestyle="--", linewidth=1)
    ax.text(p_atm / MPA, 0.3 * k_w / 1e9, " P_atm", fontsize=7, color="0.3")
    ax.text(0.25 * p_atm / MPA, 0.3 * k_w / 1e9, " 0.25 P_atm (lower limit)", fontsize=7,
            color="0.3", rotation=90, va="top")
    # the BM runs' own (P_a, K_f)
    ds = ctx.ds
    n_bm = 0
    if ds.sizes.get("run", 0) and "fluid_pressure_abs" in ds and "fluid_bulk_modulus" in ds:
        pa, kf = _values(ctx, "fluid_pressure_abs"), _values(ctx, "fluid_bulk_modulus")
        for i in display_order(ds):
            ok = np.isfinite(pa[i]) & np.isfinite(kf[i])
            if ok.any():
                n_bm += 1
                ax.plot(pa[i][ok] / MPA, kf[i][ok] / 1e9, linestyle="none", marker="o",
                        markersize=3.5, markerfacecolor="none", gid=DATA_GID,
                        color=ctx.styles[i]["color"], label=f"{ctx.labels[i]} (run)")
    notes.append(f"{n_bm} BM run(s) overlaid" if n_bm else
                 "no BM run series (fluid_pressure_abs, fluid_bulk_modulus) in the study: "
                 "the law alone")
    ax.set(xscale="log", yscale="log", xlabel="absolute fluid pressure P_a [MPa]",
           ylabel="bulk modulus of pore fluid K_f [GPa]",
           title=f"Eq. 7, K_w = {k_w / 1e9:.3g} GPa")
    _legend(ax, len(s_values) + n_bm, loc="lower right")
    src = ctx.bm.get("_source", {})
    notes.append("K_w, S_r from " + ("the study file" if src.get("S_r") == "study"
                                     else "the reference file (not in the study file)"))
    return fig, notes


def fig_crushing(ctx):
    ds = ctx.ds
    if ds.sizes.get("run", 0) == 0:
        raise Skip("no runs in the study")
    crush = ds["crushing"].values.astype(int)
    method = [str(m) for m in ds["stress_path"].values]
    contact = [str(c) for c in ds["contact"].values]
    g = ds["shear_modulus"].values.astype(float)
    p = _values(ctx, "p_eff")
    with_crush = [i for i in range(ds.sizes["run"]) if crush[i] and np.isfinite(p[i]).any()]
    if not with_crush:
        raise Skip("no run with particle crushing in the study (runs.crushing)")
    notes = []
    pairs = []
    for i in with_crush:
        twin = [j for j in range(ds.sizes["run"]) if not crush[j] and method[j] == method[i]
                and contact[j] == contact[i] and math.isclose(g[j], g[i], rel_tol=1e-9)]
        pairs += [i] + twin[:1]
        if not twin:
            notes.append(f"{ctx.labels[i]}: no run without crushing to compare with")
    ea = _strain_pct(ctx)
    fig, (ax,) = _new_figure(1, width=5.0, height=3.8)
    _plot_runs(ax, ctx, list(dict.fromkeys(pairs)), ea, p, MPA, band="p_eff")
    # the paper's DEM values at 15 % (CV smooth 29 GPa, N = 28,309) and the laboratory's
    p_paper = _ref(ctx, "crushing", "p_without_crushing_at_15pct_Pa")
    drop = _ref(ctx, "crushing", "p_reduction_at_15pct")
    if p_paper is not None:
        ax.plot([15.0], [float(p_paper) / MPA], marker="D", markersize=7, color="k",
                markerfacecolor="none", linestyle="none",
                label="paper (DEM), without crushing, 15 %")
        if drop is not None:
            ax.plot([15.0], [float(p_paper) * (1.0 - float(drop)) / MPA], marker="D",
                    markersize=7, color="k", linestyle="none",
                    label=f"paper (DEM), with crushing (−{100 * float(drop):.0f} %)")
    lab = _ref(ctx, "trends", "lab_p_at_15pct_Pa")
    if lab is not None:
        ax.plot([15.0], [float(lab) / MPA], marker="*", markersize=11, color="0.45",
                linestyle="none", label="laboratory, Kuwano (1999), 400 kPa, 15 % (not DEM)")
    ax.set(xlabel="axial strain ε_a [%]", ylabel="mean effective stress p' [MPa]")
    _finish(fig, ctx, ref_loc="outside")
    return fig, notes


# the line of a PSD stage: before shearing, at 15 % and at the end (any other strain dotted)
# (the later stages with markers, so that a curve that hardly moved still shows above the
# one before shearing)
_PSD_STAGE_STYLE = ({"linestyle": "-", "linewidth": 2.4, "alpha": 0.45},
                    {"linestyle": "--", "linewidth": 1.3, "marker": "o", "markersize": 3.5,
                     "markevery": 0.08, "markerfacecolor": "none"},
                    {"linestyle": ":", "linewidth": 1.6, "marker": "s", "markersize": 3.0,
                     "markevery": (0.04, 0.08)})


def fig_psd(ctx):
    ds = ctx.ds
    if ds.sizes.get("run", 0) == 0:
        raise Skip("no runs in the study")
    for name in ("psd_diameter", "psd_passing", "psd_stage_strain"):
        if name not in ds:
            raise Skip(f"no particle-size distributions in the study file (variable '{name}' "
                       f"absent: the runs recorded no PSD)")
    d = _values(ctx, "psd_diameter")
    stage = _values(ctx, "psd_stage_strain")
    panels = [("psd_passing", "by number")]
    if "psd_passing_mass" in ds and np.isfinite(_values(ctx, "psd_passing_mass")).any():
        panels.append(("psd_passing_mass", "by mass"))
    passing = {name: _values(ctx, name) for name, _ in panels}
    idx = [i for i in range(ds.sizes["run"]) if np.isfinite(passing["psd_passing"][i]).any()]
    if not idx:
        raise Skip("the study's PSD variables hold no values")
    notes = [] if len(panels) == 2 else ["the run files hold the PSD by number only"]
    fig, axes = _new_figure(len(panels), width=4.2, height=3.6)
    for ax, (name, how) in zip(axes, panels):
        n_lines = 0
        for i in idx:
            for k in range(stage.shape[1]):
                ok = np.isfinite(d[i]) & np.isfinite(passing[name][i, k])
                if not ok.any() or not np.isfinite(stage[i, k]):
                    continue
                at = stage[i, k]
                style = _PSD_STAGE_STYLE[0 if at == 0 else 1 if math.isclose(at, 0.15, abs_tol=5e-3)
                                         else 2]
                ax.plot(d[i][ok] * 1e3, passing[name][i, k][ok], color=ctx.styles[i]["color"],
                        gid=DATA_GID, **style,
                        label=f"{ctx.labels[i]}, " + ("before shearing" if at == 0
                                                       else f"ε_a = {at * 100:.3g} %"))
                n_lines += 1
        ax.set(xscale="log", xlabel="particle diameter [mm]",
               ylabel=f"percentage passing {how} [%]", ylim=(0, 100), title=how)
        _legend(ax, n_lines, loc="lower right", fontsize=7)
    return fig, notes


def fig_stress_ratio(ctx):
    idx = _main_runs(ctx, ("q", "p_eff"))
    eta = np.asarray(stress_ratio(_values(ctx, "q"), _values(ctx, "p_eff")), dtype=float)
    m_paper = _ref(ctx, "trends", "stress_ratio_cs_M")
    m = float(ctx.csl.get("csl_M", math.nan))

    def lines(ax, _):
        if m_paper is not None:
            ax.axhline(float(m_paper), label=f"paper M = {float(m_paper):.3g}", **_PAPER)
        if math.isfinite(m):
            ax.axhline(m, color="k", linestyle="--", linewidth=1, label=f"CSL fit M = {m:.3g}")
        ax.set_ylim(bottom=0)

    fig = _grid(ctx, idx, [("stress ratio q/p' [-]", eta, None, 1.0, lines)], row_height=3.2)
    _finish(fig, ctx, ref_loc="outside")
    return fig, []


def _panels_by_path_and_g(ctx, idx) -> list[tuple[str, list[int]]]:
    """Small multiples: the undrained runs one panel per G (larger first), then the drained
    and the constant-p' runs a panel each, so that a panel's runs share a scale."""
    ds = ctx.ds
    method = [str(m) for m in ds["stress_path"].values]
    g = ds["shear_modulus"].values.astype(float)
    undrained = [i for i in idx if method[i] in registry.undrained_paths()]
    panels = []
    for gi in sorted({float(g[i]) for i in undrained}, reverse=True):
        panels.append((f"undrained, G = {gi / 1e9:.3g} GPa",
                       [i for i in undrained if math.isclose(g[i], gi, rel_tol=1e-9)]))
    for name, title in (("drained", "drained"), ("constant_p", "constant p'")):
        mine = [i for i in idx if method[i] == name]
        if mine:
            panels.append((title, mine))
    return panels


def _grid(ctx, idx, rows, row_height=2.5, share=True):
    """Small multiples against axial strain: a column per panel of _panels_by_path_and_g (the
    undrained runs per G, the drained and the constant-p' runs), a row per quantity.  `rows`:
    (y label, values, band variable or None, factor, decorate(ax, the panel's runs) or None);
    with `share` a row shares its y scale, so that the columns compare (else each panel has
    its own: stresses that differ by orders of magnitude between the columns)."""
    panels = _panels_by_path_and_g(ctx, idx)
    ea = _strain_pct(ctx)
    ncol, nrow = len(panels), len(rows)
    fig = _figure(figsize=(3.1 * ncol + 0.7, row_height * nrow + 0.5), layout="constrained")
    for r, (ylabel, y, band, factor, decorate) in enumerate(rows):
        first = None
        for c, (title, mine) in enumerate(panels):
            ax = fig.add_subplot(nrow, ncol, r * ncol + c + 1, sharey=first)
            first = (first or ax) if share else None
            _plot_runs(ax, ctx, mine, ea, y * factor, band=band, factor=factor)
            if decorate is not None:
                decorate(ax, mine)
            ax.set(title=title if r == 0 else None, ylabel=ylabel if c == 0 else None,
                   xlabel="axial strain ε_a [%]" if r == nrow - 1 else None)
            if c and share:
                ax.tick_params(labelleft=False)
    return fig


def fig_stresses(ctx):
    from demtriax.report.reference import paper_run_of  # noqa: PLC0415

    idx = _main_runs(ctx, ("q", "p_eff"))
    final = float(np.nanmax(_strain_pct(ctx)))
    paper = {i: paper_run_of(ctx.ref, ctx.ds, i) for i in idx}

    def at_cs(key):     # the paper's critical-state values (one realisation each)
        def draw(ax, mine):
            for i in mine:
                if paper[i] and key in paper[i]:
                    ax.plot([final], [float(paper[i][key]) / MPA], marker="D", markersize=5,
                            linestyle="none", markerfacecolor="none",
                            color=ctx.styles[i]["color"], label="paper, at critical state")
            ax.set_ylim(bottom=0)
        return draw

    fig = _grid(ctx, idx, [("p' [MPa]", _values(ctx, "p_eff"), "p_eff", 1 / MPA, at_cs("p_cs_Pa")),
                           ("q [MPa]", _values(ctx, "q"), "q", 1 / MPA, at_cs("q_cs_Pa"))],
                share=False)
    _finish(fig, ctx, ref_loc="outside")
    return fig, []


def fig_shear_modulus(ctx):
    idx = _main_runs(ctx, ("q", "shear_strain"))
    ds = ctx.ds
    q, eq = _values(ctx, "q"), _values(ctx, "shear_strain")
    ea = ds["axial_strain"].values.astype(float)
    first_out = (ds["series_first_strain"].values.astype(float) if "series_first_strain" in ds
                 else np.full(ds.sizes["run"], math.nan))
    fig, (ax,) = _new_figure(1, width=5.2, height=3.8)
    notes = []
    drawn = 0
    first = []
    for i in idx:
        g = secant_shear_modulus(q[i], eq[i])
        x = eq[i] - eq[i][0]
        ok = np.isfinite(g) & (g > 0) & (x > 0)
        if math.isfinite(first_out[i]):  # below the first output the grid only interpolates
            ok &= ea >= 0.999 * first_out[i]
        if not ok.any():
            notes.append(f"{ctx.labels[i]}: no positive secant modulus")
            continue
        drawn += 1
        first.append(float(x[ok][0]))
        ax.plot(x[ok] * 100, g[ok] / MPA, label=ctx.labels[i], **ctx.styles[i])
    if not drawn:
        raise Skip("no run has a positive secant shear modulus")
    g0 = _ref(ctx, "trends", "G_sec_initial_Pa")
    if g0 is not None:
        ax.plot([1e-3], [float(g0) / MPA], marker="*", markersize=10, color="k", linestyle="none",
                label="paper: CV smooth G = 29 GPa at ε_q = 10⁻³ %")
    ax.set(xscale="log", yscale="log", xlabel="triaxial shear strain ε_q [%]",
           ylabel="secant shear modulus G_sec [MPa]")
    _finish(fig, ctx)
    if first:
        notes.append(f"first sample at ε_q ≈ {min(first) * 100:.2g} %: smaller strains are not "
                     f"resolved by the output interval")
    return fig, notes


def fig_void_ratio_volume(ctx):
    idx = _main_runs(ctx, ("void_ratio", "vol_strain"))
    rng = _ref(ctx, "trends", "bm_dilation_cs_range")
    path = [str(m) for m in ctx.ds["stress_path"].values]

    def dilation(ax, mine):      # the paper's BM range, in the panels with a BM run
        if rng is not None and any(path[i] == "BM" for i in mine):
            ax.axhspan(-100 * float(rng[1]), -100 * float(rng[0]), label="paper BM at CS",
                       **_BAND)

    fig = _grid(ctx, idx, [
        ("void ratio e [-]", _values(ctx, "void_ratio"), "void_ratio", 1.0, None),
        ("ε_v [%] (negative: dilation)", _values(ctx, "vol_strain"), "vol_strain", 100.0,
         dilation)])
    _finish(fig, ctx, ref_loc="outside")
    return fig, []


def fig_csl(ctx):
    ds = ctx.full if ctx.full is not None else ctx.ds
    if ds.sizes.get("run", 0) == 0:
        raise Skip("no runs in the study")
    for name in ("p_cs", "q_cs", "e_cs"):
        if name not in ds:
            raise Skip(f"variable '{name}' absent from the study file")
    run_ids = [str(r) for r in ds["run"].values]
    # every replicate's end state: (run, replicate) -> values
    p, q, e = (np.atleast_2d(ds[n].values.astype(float).reshape(len(run_ids), -1))
               for n in ("p_cs", "q_cs", "e_cs"))
    reps = [int(k) for k in ds["replicate"].values] if "replicate" in ds.dims else [0]
    method = [str(m) for m in ds["stress_path"].values]
    crush = ds["crushing"].values.astype(int)
    pts = [i for i in range(len(run_ids)) if method[i] in SHEAR_METHODS
           and (np.isfinite(p[i]) & np.isfinite(q[i]) & np.isfinite(e[i]) & (p[i] > 0)).any()]
    if not pts:
        raise Skip("no run has a critical-state end state (p'_cs, q_cs, e_cs)")
    e_runs = set(filter(None, str(ctx.csl.get("csl_e_runs", "")).split(",")))
    m_runs = set(filter(None, str(ctx.csl.get("csl_M_runs", "")).split(",")))
    reached = ctx.ds["cs_reached"].values if "cs_reached" in ctx.ds else np.ones(len(run_ids))
    notes = []
    fig, (ax_e, ax_q) = _new_figure(2, width=4.0, height=3.6)
    pts = [i for i in display_order(ctx.ds) if i in pts]
    for i in pts:
        col = ctx.styles[i]["color"]
        mk = _MARKER.get(method[i], "o")
        for j, k in enumerate(reps):
            key = f"{run_ids[i]}/r{k}"
            label = ctx.labels[i] if j == 0 else None
            ax_e.plot(p[i, j] / MPA, e[i, j], marker=mk, color=col, linestyle="none",
                      markersize=5, markerfacecolor=col if key in e_runs else "none",
                      label=label)
            ax_q.plot(p[i, j] / MPA, q[i, j] / MPA, marker=mk, color=col, linestyle="none",
                      markersize=5, markerfacecolor=col if key in m_runs else "none",
                      label=label)
        if crush[i]:
            notes.append(f"{ctx.labels[i]}: crushing, not in the fit")
    p = p[np.isfinite(p)]
    pmin, pmax = float(np.min(p[p > 0])), float(np.max(p))
    pl = np.logspace(np.log10(pmin) - 0.15, np.log10(pmax) + 0.15, 100)
    lam, gam = float(ctx.csl.get("csl_lambda", math.nan)), float(ctx.csl.get("csl_Gamma", math.nan))
    p_ref = float(ctx.csl.get("csl_p_ref", 1e3))
    if math.isfinite(lam) and math.isfinite(gam):
        ax_e.plot(pl / MPA, csl_void_ratio(pl, lam, gam, p_ref), color="k", linewidth=1,
                  label=f"CSL: e = {gam:.4g} − {lam:.3g} ln(p'/{p_ref / 1e3:g} kPa)")
    else:
        notes.append("e-log p' line not fitted: " + str(ctx.csl.get("csl_status", "no fit")))
    m = float(ctx.csl.get("csl_M", math.nan))
    pq = np.linspace(0, pmax * 1.1, 50)
    if math.isfinite(m):
        lo, hi = float(ctx.csl.get("csl_M_ci_low", math.nan)), float(ctx.csl.get("csl_M_ci_high",
                                                                                 math.nan))
        ax_q.plot(pq / MPA, m * pq / MPA, color="k", linewidth=1, label=f"CSL fit M = {m:.3g}")
        if math.isfinite(lo) and math.isfinite(hi):
            conf = float(ctx.csl.get("csl_confidence", 0.95))
            ax_q.fill_between(pq / MPA, lo * pq / MPA, hi * pq / MPA, color="k", alpha=0.12,
                              linewidth=0, label=f"{conf:.0%} interval [{lo:.3g}, {hi:.3g}]")
    m_paper = _ref(ctx, "trends", "stress_ratio_cs_M")
    if m_paper is not None:
        ax_q.plot(pq / MPA, float(m_paper) * pq / MPA, label=f"paper M = {float(m_paper):.3g}",
                  **_PAPER)
    ax_e.set(xscale="log", xlabel="mean effective stress p' [MPa]", ylabel="void ratio e [-]",
             title="(a) e–log p' (filled: fitted line's runs)")
    ax_q.set(xlabel="mean effective stress p' [MPa]", ylabel="deviator stress q [MPa]",
             title="(b) q–p'", xlim=(0, None), ylim=(0, None))
    _finish(fig, ctx, ref_loc=("upper right", "upper left"))
    not_reached = [ctx.labels[i] for i in pts if reached[i] != 1]
    if not_reached:
        notes.append("critical-state check not passed (end state of the final window used): "
                     + ", ".join(not_reached))
    return fig, notes


def fig_overlap(ctx):
    idx = _main_runs(ctx, ("overlap_mean", "overlap_max"))
    mean_max = _ref(ctx, "trends", "mean_overlap_over_mean_radius_max")
    exceeds = _ref(ctx, "trends", "max_overlap_over_mean_radius_exceeds")

    def below(ax, _):
        if mean_max is not None:
            ax.axhline(100 * float(mean_max),
                       label=f"paper: all runs below {100 * float(mean_max):g} %", **_PAPER)

    def above(ax, _):
        if exceeds is not None:
            ax.axhline(100 * float(exceeds),
                       label=f"paper: largest exceeds {100 * float(exceeds):g} %", **_PAPER)

    fig = _grid(ctx, idx, [
        ("mean overlap / R̄ [%]", _values(ctx, "overlap_mean"), "overlap_mean", 100.0, below),
        ("largest overlap / R̄ [%]", _values(ctx, "overlap_max"), "overlap_max", 100.0, above)])
    _finish(fig, ctx, ref_loc="outside")
    return fig, []


def fig_coordination(ctx):
    idx = _main_runs(ctx, ("coordination", "mech_coordination"))
    z_rng = _ref(ctx, "trends", "coordination_cs_range")
    zm_rng = _ref(ctx, "trends", "mech_coordination_cs_range")
    fig = _grid(ctx, idx, [
        ("coordination number Z [-]", _values(ctx, "coordination"), "coordination", 1.0,
         lambda ax, _: _band(ax, z_rng, "paper, at CS")),
        ("mechanical Z_m [-]", _values(ctx, "mech_coordination"), "mech_coordination", 1.0,
         lambda ax, _: _band(ax, zm_rng, "paper, at CS"))])
    _finish(fig, ctx, ref_loc="outside")
    return fig, []


def fig_fabric(ctx):
    idx = _main_runs(ctx, ("fabric_dev",))
    rng = _ref(ctx, "trends", "fabric_dev_cs_range")
    peak = _ref(ctx, "trends", "fabric_dev_peak")

    def refs(ax, _):
        _band(ax, rng, "paper, at CS")
        if peak is not None:
            ax.plot([5.0], [float(peak)], marker="*", markersize=10, color="k",
                    linestyle="none", label="paper peak (≈ 5 %)")
        ax.set_ylim(bottom=0)

    fig = _grid(ctx, idx, [("deviatoric fabric φ_d [-]", _values(ctx, "fabric_dev"),
                            "fabric_dev", 1.0, refs)], row_height=3.2)
    _finish(fig, ctx, ref_loc="outside")
    return fig, []


def fig_stress_paths(ctx):
    idx = _main_runs(ctx, ("q", "p_eff"))
    p, q = _values(ctx, "p_eff"), _values(ctx, "q")
    fig, (ax,) = _new_figure(1, width=5.2, height=4.0)
    for i in idx:
        ax.plot(p[i] / MPA, q[i] / MPA, label=ctx.labels[i], **ctx.styles[i])
    m = float(ctx.csl.get("csl_M", math.nan))
    positive = p[idx][np.isfinite(p[idx]) & (p[idx] > 0)]
    if math.isfinite(m) and positive.size:
        pq = np.array([positive.min(), positive.max()]) / MPA
        ax.plot(pq, m * pq, color="k", linestyle="--", linewidth=1, label=f"CSL fit M = {m:.3g}")
    # log axes: the paths span 0.1 to 100 MPa; the CSL q = M p' is a line of slope 1.  q
    # from 10^-3 of its largest value: below it only the isotropic start (q -> 0)
    ax.set(xlabel="mean effective stress p' [MPa]", ylabel="deviator stress q [MPa]",
           xscale="log", yscale="log")
    q_top = np.nanmax(q[idx]) / MPA if np.isfinite(q[idx]).any() else math.nan
    if math.isfinite(q_top) and q_top > 0:
        ax.set_ylim(bottom=1e-3 * q_top)
    _finish(fig, ctx)
    return fig, []


def fig_excess_pore_pressure(ctx):
    idx = _main_runs(ctx, ("excess_pore_pressure",))
    du = _values(ctx, "excess_pore_pressure")
    method = [str(m) for m in ctx.ds["stress_path"].values]
    idx = [i for i in idx if method[i] in ("CV", "BM")]
    if not idx:
        raise Skip("no undrained (CV or BM) run in the study")
    fig, (ax,) = _new_figure(1, width=5.2, height=3.8)
    _plot_runs(ax, ctx, idx, _strain_pct(ctx), du, MPA, band="excess_pore_pressure")
    # symmetric log: the 1.46 GPa runs' few MPa and the 29 GPa runs' tens of MPa, both signs
    ax.set_yscale("symlog", linthresh=0.1)
    ax.axhline(0.0, color="0.6", linewidth=0.8)
    ax.set(xlabel="axial strain ε_a [%]", ylabel="excess pore pressure Δu [MPa]")
    _finish(fig, ctx)
    return fig, []


def _pooled(ctx, name):
    """(run, dist_strain, bin) counts of every replicate summed (NaN where none has one),
    and the strains; Skip if the study has none."""
    full = ctx.full if ctx.full is not None else ctx.ds
    if name not in full:
        raise Skip(f"variable '{name}' absent from the study file (no distribution strains: "
                   "shear.distribution_strains)")
    v = full[name].values.astype(float)
    if "replicate" in full[name].dims:
        have = np.isfinite(v).any(axis=1)
        v = np.where(have, np.nansum(v, axis=1), np.nan)
    return v, full["dist_strain"].values.astype(float)


def _with_counts(counts, idx, k):
    """(run index, its counts) of the runs in `idx` with counts at distribution strain k."""
    for i in idx:
        c = counts[i, k]
        if np.isfinite(c).all() and c.sum() > 0:
            yield i, c


def _strain_panels(strains, limit=3) -> list[int]:
    """The distribution strains drawn: all, or the first, a middle and the last."""
    k = len(strains)
    return list(range(k)) if k <= limit else [0, k // 2, k - 1]


def fig_overlap_distribution(ctx):
    idx = _main_runs(ctx)
    counts, strains = _pooled(ctx, "overlap_count")
    centres = ctx.full["overlap_bin"].values.astype(float)
    edges = ctx.full["overlap_bin_bounds"].values.astype(float)
    width = np.log10(edges[:, 1] / edges[:, 0])
    panels = _strain_panels(strains)
    fig, axes = _new_figure(len(panels))
    drawn = 0
    for ax, k in zip(axes, panels):
        for i, c in _with_counts(counts, idx, k):
            drawn += 1
            # fraction of the contacts per decade of δ/R̄
            ax.plot(centres * 100, c / c.sum() / width, label=ctx.labels[i], **ctx.styles[i])
        mean_max = _ref(ctx, "trends", "mean_overlap_over_mean_radius_max")
        if mean_max is not None:
            ax.axvline(100 * float(mean_max), label=f"paper: mean below {100 * float(mean_max):g} %",
                       **_PAPER)
        ax.set(xscale="log", xlabel="overlap / mean radius δ/R̄ [%]",
               ylabel="fraction of contacts per decade [-]", title=f"ε_a = {100 * strains[k]:g} %")
    if not drawn:
        raise Skip("no run has overlap counts at a distribution strain")
    _finish(fig, ctx)
    return fig, ["pooled over the replicates"]


def fig_contact_normals(ctx):
    idx = _main_runs(ctx)
    counts, strains = _pooled(ctx, "normal_count")
    from demtriax.physics.distributions import NORMAL_EDGES_DEG, normal_density  # noqa: PLC0415

    panels = _strain_panels(strains)
    # one column per kind of run (stress path), one row per strain: a few roses a panel
    method = [str(m) for m in ctx.ds["stress_path"].values]
    kinds = [m for m in registry.PATHS if any(method[i] == m for i in idx)
             and any(method[i] == m for k in panels for i, _ in _with_counts(counts, idx, k))]
    if not kinds:
        raise Skip("no run has contact-normal counts at a distribution strain")
    fig = _figure(figsize=(2.9 * len(kinds) + 0.7, 3.0 * len(panels) + 0.4),
                  layout="constrained")
    cells = [(fig.add_subplot(len(panels), len(kinds), r * len(kinds) + c + 1,
                              projection="polar"), k, kind)
             for r, k in enumerate(panels) for c, kind in enumerate(kinds)]
    theta = np.radians(NORMAL_EDGES_DEG)
    drawn = 0
    for ax, k, kind in cells:
        for i, c in ((i, c) for i, c in _with_counts(counts, idx, k) if method[i] == kind):
            drawn += 1
            e = normal_density(c)
            # a step per bin, mirrored into the four quadrants (θ from the axial direction,
            # which points up; a normal and its opposite are the same contact)
            t = np.repeat(theta, 2)[1:-1]
            r = np.repeat(e, 2)
            quad = [t, np.pi - t[::-1], np.pi + t, 2 * np.pi - t[::-1]]
            rr = [r, r[::-1], r, r[::-1]]
            ax.plot(np.concatenate(quad), np.concatenate(rr), label=ctx.labels[i],
                    **ctx.styles[i])
        ax.plot(np.linspace(0, 2 * np.pi, 181), np.ones(181), label="isotropic", **_PAPER)
        ax.set_theta_zero_location("N")
        ax.set_title(f"{registry.path(kind).label}, ε_a = {100 * strains[k]:g} %")
        ax.set_rlabel_position(22.5)
    if not drawn:
        raise Skip("no run has contact-normal counts at a distribution strain")
    _finish(fig, ctx, ref_loc="outside")
    return fig, ["density of contact normals per unit solid angle, relative to an isotropic "
                 "packing (1 = isotropic), the axial direction up; pooled over the replicates"]


def fig_rolling(ctx):
    """M and phi_cs against the rolling friction (csl.rolling_csl): the fits per mu_roll with
    their intervals over the replicates, the paper's M and the laboratory range of phi_cs."""
    from demtriax.data.csl import LAB_PHI_CS_DEG, friction_angle_deg, friction_for_angle  # noqa: PLC0415

    if ctx.ds.sizes.get("run", 0) == 0:
        raise Skip("no runs in the study")
    levels = np.atleast_1d(np.asarray(ctx.csl.get("rolling_levels", []), dtype=float))
    if levels.size == 0:
        raise Skip("no rolling resistance in the study")
    get = lambda k: np.atleast_1d(np.asarray(ctx.csl[f"rolling_{k}"], dtype=float))  # noqa: E731
    m, lo, hi = get("M"), get("M_ci_low"), get("M_ci_high")
    phi = get("phi_cs_deg")
    reached_all = get("not_reached") == 0
    fig, (ax_m, ax_phi) = _new_figure(2, width=3.9, height=3.4)
    err = np.vstack([m - lo, hi - m])
    for ax, y, yerr, name in ((ax_m, m, err, "M"),
                              (ax_phi, phi, np.vstack([phi - get("phi_ci_low"),
                                                       get("phi_ci_high") - phi]), "φ_cs")):
        bars = ax.errorbar(levels, y, yerr=np.where(np.isfinite(yerr), yerr, 0.0), color="k",
                           marker="o", capsize=3, linewidth=1, markerfacecolor="none",
                           label=f"{name}, 95 % interval over the replicates")
        bars[0].set_gid(DATA_GID)
        if reached_all.any():
            ax.plot(levels[reached_all], y[reached_all], "o", color="k",
                    label="every end state at critical state")
    m_paper = _ref(ctx, "trends", "stress_ratio_cs_M")
    if m_paper is not None:
        ax_m.plot([0.0], [float(m_paper)], marker="D", linestyle="none", markerfacecolor="none",
                  color="0.35", label=f"paper (μ_roll = 0) M = {float(m_paper):.3g}")
        ax_phi.plot([0.0], [friction_angle_deg(float(m_paper))], marker="D", linestyle="none",
                    markerfacecolor="none", color="0.35", label="paper (μ_roll = 0)")
    lo_deg, hi_deg = LAB_PHI_CS_DEG
    ax_phi.axhspan(lo_deg, hi_deg, color="0.85", zorder=0,
                   label=f"laboratory sands, {lo_deg:g}–{hi_deg:g}°")
    target = friction_for_angle(levels, phi)
    if math.isfinite(target):
        ax_phi.axvline(target, **_PAPER)
        ax_phi.annotate(f"{lo_deg:g}° at μ_roll ≈ {target:.2g}", (target, lo_deg), xytext=(4, -14),
                        textcoords="offset points", fontsize=7)
    ax_m.set(xlabel="rolling friction μ_roll [-]", ylabel="critical-state stress ratio M [-]",
             title="(a) M")
    ax_phi.set(xlabel="rolling friction μ_roll [-]", ylabel="φ_cs [°]", title="(b) φ_cs")
    for ax in (ax_m, ax_phi):
        ax.legend(fontsize=6.5, loc="lower right")
    return fig, ([] if reached_all.all() else
                 ["open markers: not every end state at that μ_roll passed the critical-state "
                  "test"])


def axes_with_data(fig, labels) -> tuple[int, int]:
    """(panels that draw a run's data, panels): a panel counts when one of its lines,
    markers or point sets labelled with a run label (`labels`), or marked as a run's data
    (gid DATA_GID), has a finite point."""
    import matplotlib.collections as mcoll  # noqa: PLC0415
    import matplotlib.lines as mlines  # noqa: PLC0415

    names = set(labels)
    panels = [ax for ax in fig.axes if ax.get_visible() and ax.axison]
    with_data = 0
    for ax in panels:
        for artist in ax.get_children():
            if artist.get_label() not in names and artist.get_gid() != DATA_GID:
                continue
            if isinstance(artist, mlines.Line2D):
                xy = np.asarray(artist.get_xydata(), dtype=float)
            elif isinstance(artist, mcoll.Collection):
                xy = np.asarray(artist.get_offsets(), dtype=float)
            else:
                continue
            if xy.size and np.isfinite(xy).all(axis=-1).any():
                with_data += 1
                break
    return with_data, len(panels)


BAND = (" Bands: the 95 % interval of the ensemble mean over the K replicate "
        "samples (Student t); lines: the mean.")


FIGURES: list[FigureSpec] = [
    FigureSpec("fig01", "1", "fig01_fluid_bulk_modulus", "Bulk modulus of the pore fluid",
               "K_f against the absolute fluid pressure P_a from Eq. 7 for degrees of saturation "
               "90-100 % (the plugin's law), with the (P_a, K_f) of the study's BM runs.",
               "Bulk-modulus method", fig_fluid_bulk_modulus),
    FigureSpec("fig05", "5", "fig05_crushing", "Crushing against no crushing",
               "p' against axial strain for the runs with particle crushing and the same runs "
               "without, with the paper's DEM values at 15 % (without crushing, and 63 % lower "
               "with it) and, for scale, the laboratory value of Kuwano (1999).",
               "Crushing", fig_crushing),
    FigureSpec("fig06", "6", "fig06_psd", "Particle-size distribution before and after shearing",
               "PSD (a) by number and (b) by mass (solid volume) before shearing (wide pale "
               "line), at 15 % (dashed, circles) and at the end (dotted, squares), for the runs "
               "that recorded it, means over the replicates.",
               "Crushing", fig_psd),
    FigureSpec("fig07", "7", "fig07_stress_ratio", "Stress ratio",
               "q/p' against axial strain, with the fitted critical-state M and the paper's 0.72. "
               "One column per G of the undrained runs and one each for the drained and "
               "constant-p' runs, on one scale.",
               "Macro-scale", fig_stress_ratio),
    FigureSpec("fig08", "8", "fig08_stresses", "Mean effective and deviator stress",
               "p' (top) and q (bottom) against axial strain, one column per G of the "
               "undrained runs and one each for the drained and constant-p' runs (linear axes, "
               "each panel its own scale), with the paper's p'_cs and q_cs (open diamonds, at "
               "the final strain).", "Macro-scale", fig_stresses),
    FigureSpec("fig09", "9", "fig09_shear_modulus", "Shear-modulus degradation",
               "Secant shear modulus G_sec = (1/3) Δq/Δε_q against triaxial shear strain (log "
               "axes), with the paper's initial value.", "Macro-scale", fig_shear_modulus),
    FigureSpec("fig10", "10", "fig10_void_ratio_volume", "Void ratio and volumetric strain",
               "e (top) and ε_v (bottom) against axial strain (compression positive: negative "
               "ε_v is dilation), one column per G of the undrained runs and one each for the "
               "drained and constant-p' runs, each row on one scale.", "Macro-scale", fig_void_ratio_volume),
    FigureSpec("fig11", "11", "fig11_csl", "Critical-state line",
               "End states in (a) e–log p' with the fitted e = Γ − λ ln(p'/p_ref) and (b) q–p' "
               "with the fitted M, its confidence interval and the paper's M.",
               "Critical state", fig_csl),
    FigureSpec("fig12", "12", "fig12_overlap", "Contact overlaps",
               "The mean (top) and the largest (bottom) overlap divided by the mean particle "
               "radius against axial strain, one column per G of the undrained runs and one "
               "each for the drained and constant-p' runs, each row on one scale.", "Micro-scale", fig_overlap),
    FigureSpec("fig13", "13", "fig13_coordination", "Coordination numbers",
               "Z = 2C/N (top) and Z_m (rattlers excluded, bottom) against axial strain, with "
               "the paper's critical-state ranges, one column per G of the undrained runs and "
               "one each for the drained and constant-p' runs, each row on one scale.", "Micro-scale", fig_coordination),
    FigureSpec("fig14", "14", "fig14_fabric", "Deviatoric fabric",
               "φ_d = φ_1 − φ_3 against axial strain, with the paper's critical-state range and "
               "peak, one column per G of the undrained runs and one each for the drained and "
               "constant-p' runs, on one scale.", "Micro-scale", fig_fabric),
    FigureSpec("figS1", "S1", "figS1_stress_paths", "Stress paths",
               "q against p' for every sheared run (log axes), with the fitted critical-state "
               "line (not a figure of the paper).", "Macro-scale", fig_stress_paths),
    FigureSpec("figS2", "S2", "figS2_excess_pore_pressure", "Excess pore pressure",
               "Δu = σ'₃,0 − σ'₃ against axial strain for the undrained runs (symmetric log "
               "axis; negative is suction; not a figure of the paper).", "Macro-scale",
               fig_excess_pore_pressure),
    FigureSpec("figS3", "S3", "figS3_overlap_distribution", "Overlap distribution",
               "Fraction of the contacts per decade of overlap / mean radius at the distribution "
               "strains (shear.distribution_strains), every replicate's contacts pooled (not a "
               "figure of the paper).", "Micro-scale", fig_overlap_distribution),
    FigureSpec("figS4", "S4", "figS4_contact_normals", "Contact-normal distribution",
               "Rose of the contact normals' density per unit solid angle relative to isotropic, "
               "against the angle from the axial direction (up), one panel per kind of run "
               "(columns) and distribution strain (rows; not a figure of the paper).",
               "Micro-scale", fig_contact_normals),
    FigureSpec("figS5", "S5", "figS5_rolling", "Rolling resistance and M",
               "(a) The critical-state stress ratio M and (b) φ_cs against the rolling "
               "friction μ_roll, one fit per μ_roll through its runs' end states, with the 95 % "
               "interval over the replicates' own fits, the paper's freely rotating spheres and "
               "the laboratory range of φ_cs (not a figure of the paper).", "Critical state",
               fig_rolling),
]


def _cyclic_figure(name: str):
    """A figure of the cyclic runs (demtriax.report.cyclic, imported when drawn)."""
    def build(ctx):
        from demtriax.report import cyclic  # noqa: PLC0415

        return getattr(cyclic, name)(ctx)
    return build


FIGURES += [
    FigureSpec("figC1", "C1", "figC1_cyclic_response", "Cyclic loading: strain, pore pressure "
               "and Z_m", "Axial strain (top), pore-pressure ratio r_u = 1 − p'/p'₀ (middle) and "
               "the mechanical coordination number Z_m with the isostatic value 4 (bottom) "
               "against the cycle number, one column per kind of cyclic run, one line per CSR "
               "(not a figure of the paper).", "Cyclic loading",
               _cyclic_figure("fig_cyclic_response")),
    FigureSpec("figC2", "C2", "figC2_cyclic_paths", "Cyclic loading: stress paths",
               "q against p' of the cyclic runs (replicate 0), one panel per kind of run, one "
               "line per CSR (not a figure of the paper).", "Cyclic loading",
               _cyclic_figure("fig_cyclic_paths")),
    FigureSpec("figC3", "C3", "figC3_csr_nl", "Cyclic resistance: CSR against N_L",
               "The cyclic stress ratio against the cycles to liquefaction by (a) the "
               "double-amplitude axial strain and (b) the pore-pressure ratio, per kind of run: "
               "every replicate, and the geometric mean with the 95 % interval of log N_L over "
               "the replicates; the CRR is read at 15 cycles (not a figure of the paper).", "Cyclic loading",
               _cyclic_figure("fig_csr_nl")),
]


# the figures that shade each run's band (_plot_runs with band=...): their captions say
# what the band is
_BANDED = ("fig05", "fig08", "fig10", "fig12", "fig13", "fig14", "figS2")
FIGURES = [replace(f, caption=f.caption + BAND) if f.key in _BANDED else f for f in FIGURES]


def build(spec: FigureSpec, ctx: Context):
    """(figure, notes) or raise Skip."""
    return spec.builder(ctx)


def placeholder(spec: FigureSpec, reason: str):
    """An image that says why the figure is absent (for outputs a workflow expects)."""
    fig = _figure(figsize=(5.0, 1.6), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    ax.set_axis_off()
    ax.text(0.5, 0.62, f"Fig. {spec.number} – {spec.title}", ha="center", va="center",
            fontsize=10, weight="bold", transform=ax.transAxes)
    ax.text(0.5, 0.3, f"not drawn: {reason}", ha="center", va="center", fontsize=8,
            wrap=True, transform=ax.transAxes)
    return fig
