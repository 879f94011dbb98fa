"""The study report: the paper's figure set, the CSL fit and the paper comparison.

    python -m demtriax.report STUDY_NC OUT_DIR [--reference YAML]

Built from ``study.nc`` alone (and the paper's values, from the reference file
configs/reference/keishing2020.yaml).  Writes into OUT_DIR:

* ``<stem>.png`` (150 dpi, for viewing) and ``<stem>.svg`` (for papers) for
  every figure of ``figures.FIGURES`` -- the paper's Figs 1 and 5-14 and a
  stress-path figure S1.  A figure whose runs or variables are absent is not
  an error: its files are a placeholder image that states the reason, and the
  page says it was skipped and why;
* ``table_<key>.csv`` for every table of ``tables.all_tables``;
* ``report.html``: one self-contained page (figures embedded as data URIs,
  CSS inline) with the figures, the tables, the config used and provenance;
* ``report.md`` (the same, linking the PNG files) and ``index.html`` (a link
  to report.html), written last.

The critical-state-line fit comes from the study file's ``csl_*`` attributes
(written by gather); a study file without them gets the fit computed here.
All files are written atomically.
"""

from __future__ import annotations

import argparse
import base64
import datetime as _dt
import html
import io
import json
import math
import sys
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from demtriax.core.files import atomic_output
from demtriax.core.version import __version__
from demtriax.plan import registry
from demtriax.report import figures as figs
from demtriax.report.reference import bm_constants, load_reference

if TYPE_CHECKING:   # xarray and pandas (tables) are imported when a report is made
    import xarray as xr

    from demtriax.report import tables as tabs

__all__ = ["FIGURES", "TABLE_KEYS", "PAGES", "output_names", "make_report", "build_context",
           "run_labels", "format_stress", "format_modulus", "study_csl_attrs", "main"]

DPI = 150
FIGURES = figs.FIGURES
TABLE_KEYS = ("csl", "cs_comparison", "micro", "ratios", "bm", "scale", "rolling", "cyclic", "crr",
              "provenance")
PAGES = ("report.html", "report.md", "index.html")


def output_names(svg: bool = True) -> list[str]:
    """Every file make_report writes (the Snakemake rule's outputs), in writing order."""
    names = []
    for spec in FIGURES:
        names += [f"{spec.stem}.png"] + ([f"{spec.stem}.svg"] if svg else [])
    names += [f"table_{k}.csv" for k in TABLE_KEYS]
    return names + list(PAGES)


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
    """Human-readable labels, one per run, by method / contact / G as in the paper:
    "CV smooth G=29 GPa", "drained σ'3=300 kPa", "constant p'=40 MPa".

    Runs whose base labels coincide get the attributes that differ between
    them appended (contact, G, σ'0, crushing, μ_roll); remaining duplicates get the
    run id in brackets.
    """
    n = ds.sizes.get("run", 0)
    if n == 0:
        return []
    method = [str(v) for v in ds["stress_path"].values]
    contact = [str(v) for v in ds["contact"].values]
    g = ds["shear_modulus"].values.astype(float)
    s0 = ds["confining_stress"].values.astype(float)
    crush = ds["crushing"].values.astype(int)
    roll = (ds["rolling_friction"].values.astype(float) if "rolling_friction" in ds
            else np.zeros(n))
    run_ids = [str(r) for r in ds["run"].values]

    labels = []
    for i in range(n):
        p = registry.PATHS.get(method[i])
        if p is None:
            labels.append(f"{method[i]} σ'0={format_stress(s0[i])}")
        elif p.target_key is None:
            labels.append(f"{p.label} {contact[i]} G={format_modulus(g[i])}")
        else:
            labels.append(f"{p.target_label}={format_stress(s0[i])}")

    extras = (
        lambda i: contact[i],
        lambda i: f"G={format_modulus(g[i])}",
        lambda i: f"σ'0={format_stress(s0[i])}",
        lambda i: "crushing" if crush[i] else "no crushing",
        lambda i: f"μ_roll={roll[i]:.3g}",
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


# --------------------------------------------------------------------------- #
# the CSL fit: from the study file, else computed here
# --------------------------------------------------------------------------- #
def study_csl_attrs(ds: xr.Dataset) -> tuple[dict, str]:
    """(csl_* attributes, where they came from)."""
    stored = {k: v for k, v in ds.attrs.items() if k.startswith(("csl_", "rolling_"))}
    if "csl_M" in stored and "csl_status" in stored and "csl_interval" in stored:
        return stored, "study file attributes (fitted at gather)"
    if ds.sizes.get("run", 0) == 0:
        return {"csl_status": "not determined: no runs"}, "no runs"
    for name in ("p_cs", "q_cs", "e_cs"):
        if name not in ds:
            return {"csl_status": f"not determined: variable '{name}' absent"}, "not fitted"
    from demtriax.data.gather import _csl_attrs  # noqa: PLC0415

    attrs = _csl_attrs(ds)
    return attrs, ("computed at report time (the study file has no csl_* attributes, or "
                   "none with intervals over the replicates)")


# --------------------------------------------------------------------------- #
# rendering
# --------------------------------------------------------------------------- #
def _esc(x) -> str:
    return html.escape(str(x))


def _md_table(table: tabs.Table) -> list[str]:
    header = list(table.header)
    if table.groups:  # fold the group labels into the column names
        names, k = [], 0
        for label, span in table.groups:
            for j in range(span):
                names.append(f"{label} {header[k]}".strip() if label else header[k])
                k += 1
        header = names
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in table.rows]
    if not table.rows:
        lines = ["*(no rows)*"]
    return lines + [""] + [f"*{n}*" for n in table.notes] + [""]


def _render_html(title, summary, sections, tables, config_text, provenance) -> str:
    """report.html from its template (templates/report.html.j2), every value escaped."""
    import jinja2  # noqa: PLC0415

    env = jinja2.Environment(loader=jinja2.FileSystemLoader(Path(__file__).with_name("templates")),
                             autoescape=True, undefined=jinja2.StrictUndefined,
                             keep_trailing_newline=True)
    return env.get_template("report.html.j2").render(
        title=title, summary=summary, sections=sections, tables=tables,
        config_text=config_text, provenance=provenance)


def _render_md(title, summary, sections, tables, config_text, provenance) -> str:
    lines = [f"# {title}", ""]
    lines += [f"- {k}: {v}" for k, v in summary] + ["", "## Figures", ""]
    for sec in sections:
        lines += [f"### Fig. {sec['number']} {sec['title']}", ""]
        if sec["skip"]:
            lines += [f"*Skipped: {sec['skip']}.*", ""]
            continue
        lines += [f"![Fig. {sec['number']}]({sec['stem']}.png)", "", sec["caption"], ""]
        lines += [f"- {n}" for n in sec["notes"]] + ([""] if sec["notes"] else [])
    lines += ["## Tables", ""]
    for t in tables:
        lines += [f"### {t.title}", ""] + _md_table(t)
    lines += ["## Config used", "", "```yaml", config_text.rstrip(), "```", "", "## Provenance", ""]
    lines += [f"- {k}: {v}" for k, v in provenance]
    return "\n".join(lines) + "\n"


_INDEX = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<meta http-equiv="refresh" content="0; url=report.html"></head>
<body><p>The report is <a href="report.html">report.html</a>.</p></body></html>
"""


# --------------------------------------------------------------------------- #
# the report
# --------------------------------------------------------------------------- #
def _load_study(study_nc: Path):
    from demtriax.data.results import read_study  # noqa: PLC0415  (xarray when a report is made)

    ds = read_study(study_nc)      # (checks the run coordinates)
    if "axial_strain" not in ds.variables:
        raise ValueError(f"{study_nc}: missing variable 'axial_strain'")
    return ds


def ensemble_view(ds: xr.Dataset) -> tuple[xr.Dataset, dict]:
    """The study's ensemble means for the figures, and the 95 % band of every series.

    A series (run, replicate, axial_strain) becomes its mean over the replicates where
    every replicate has a value (the curve ends where the shortest replicate does), with
    the Student-t interval of that mean as its band; a per-run scalar becomes its
    ensemble mean; a particle-size distribution is the first replicate's.
    """
    import xarray as xr  # noqa: PLC0415

    from demtriax.data.stats import t_half_width  # noqa: PLC0415

    k = ds.sizes.get("replicate", 1)
    out = xr.Dataset(coords={c: ds[c] for c in ds.coords if "replicate" not in ds[c].dims})
    band = {}
    for name, var in ds.data_vars.items():
        dims = var.dims
        if dims == ("run", "replicate", "axial_strain"):
            v = var.values.astype(float)
            full = np.isfinite(v).all(axis=1)
            mean = np.where(full, v.mean(axis=1) if k else np.nan, np.nan)
            out[name] = (("run", "axial_strain"), mean, var.attrs)
            if k > 1:
                with np.errstate(invalid="ignore"):
                    half = t_half_width(1.0, k - 1) * v.std(axis=1, ddof=1) / np.sqrt(k)
                band[name] = (np.where(full, mean - half, np.nan),
                              np.where(full, mean + half, np.nan))
        elif dims == ("run", "replicate"):
            if f"{name}_mean" in ds:
                out[name] = ("run", ds[f"{name}_mean"].values, var.attrs)
            elif var.dtype.kind in "fiu":
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)   # a run with no value
                    vals = np.nanmean(var.values.astype(float), axis=1)
                out[name] = ("run", vals, var.attrs)
            else:                                   # text (provenance): the first replicate's
                out[name] = var.isel(replicate=0, drop=True)
        elif len(dims) > 2 and dims[:2] == ("run", "replicate"):
            out[name] = var.isel(replicate=0, drop=True)
        elif "replicate" not in dims:
            out[name] = var
    out.attrs = dict(ds.attrs)
    return out, band


def build_context(ds: xr.Dataset, reference=None, plugin=None) -> tuple[figs.Context, str]:
    """(the figures' Context for a loaded study dataset, where its CSL fit came from);
    `plugin`: the library whose laws the figures draw (the study's own build)."""
    ref = reference if isinstance(reference, dict) else load_reference(reference)
    labels = run_labels(ds)
    csl, csl_source = study_csl_attrs(ds)
    mean, band = ensemble_view(ds) if "replicate" in ds.dims else (ds, {})
    ctx = figs.Context(ds=mean, labels=labels, styles=figs.run_styles(ds) if labels else [],
                       csl=csl, ref=ref, bm=bm_constants(dict(ds.attrs), ref), band=band,
                       full=ds, plugin=plugin)
    return ctx, csl_source


def _save(fig, target: Path, fmt: str):
    with atomic_output(target) as tmp:
        fig.savefig(tmp, format=fmt, dpi=DPI, metadata={"Date": None} if fmt == "svg" else None)


def make_report(study_nc, out_dir, reference=None, svg: bool = True,
                plugin=None) -> list[Path]:
    """Write the report of ``study_nc`` into ``out_dir``; return the files written
    (``output_names()`` order: figures, tables, report.html, report.md, index.html).

    ``reference``: the paper's values (default configs/reference/keishing2020.yaml);
    ``plugin``: the plugin whose laws Fig. 1 draws, the study's own build in the workflow
    (default: $TRIAX_PLUGIN or the checkout's build/styles/triaxstyles.so);
    ``svg=False`` writes the PNG figures only (quicker; the workflow wants both).
    """
    import matplotlib  # noqa: PLC0415

    from demtriax.report import tables as tabs  # noqa: PLC0415  (pandas: only when a report is made)

    study_nc, out_dir = Path(study_nc), Path(out_dir)
    ds = _load_study(study_nc)
    ctx, csl_source = build_context(ds, reference, plugin=plugin)
    ref, labels, csl = ctx.ref, ctx.labels, ctx.csl
    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    sections = []
    with matplotlib.rc_context(figs.STYLE):
        for spec in FIGURES:
            try:
                fig, notes = figs.build(spec, ctx)
                skip = None
                data_axes = "{}/{}".format(*figs.axes_with_data(fig, labels))
            except figs.Skip as exc:
                fig, notes, skip = figs.placeholder(spec, str(exc)), [], str(exc)
                data_axes = "0/0"
            buf = io.BytesIO()
            fig.savefig(buf, format="png", dpi=DPI)
            png = buf.getvalue()
            with atomic_output(out_dir / f"{spec.stem}.png") as tmp:
                tmp.write_bytes(png)
            written.append(out_dir / f"{spec.stem}.png")
            if svg:
                fig.set_layout_engine("none")  # keep the layout of the PNG: no second solve
                _save(fig, out_dir / f"{spec.stem}.svg", "svg")
                written.append(out_dir / f"{spec.stem}.svg")
            sections.append({"key": spec.key, "number": spec.number, "stem": spec.stem,
                             "title": spec.title, "caption": spec.caption, "skip": skip,
                             "notes": notes, "data_axes": data_axes, "svg": svg,
                             "png_b64": None if skip else base64.b64encode(png).decode("ascii")})

    tables = tabs.all_tables(ds, labels, ref, csl)
    assert tuple(t.key for t in tables) == TABLE_KEYS
    for t in tables:
        target = out_dir / f"table_{t.key}.csv"
        with atomic_output(target) as tmp:
            t.data.to_csv(tmp, index=False)
        written.append(target)

    attrs = ds.attrs
    study = attrs.get("study", "n/a")
    title = f"DEM triaxial study report: {study}"
    drawn = [s for s in sections if not s["skip"]]
    g = lambda k: float(csl.get(k, math.nan))  # noqa: E731
    wall = ds["wall_time_s"].values.astype(float) if "wall_time_s" in ds else np.array([])
    summary = [
        ("study", study),
        ("runs", f"{ds.sizes['run']}: " + (", ".join(labels) if labels else "none")),
        *([("cyclic runs", f"{ds.sizes['cyclic_run']}: "
            + ", ".join(str(r) for r in ds["cyclic_run"].values))]
          if ds.sizes.get("cyclic_run", 0) else []),
        ("missing runs", attrs.get("missing_runs") or "none"),
        ("critical-state line",
         f"M = {tabs.fmt(g('csl_M'))} ({g('csl_confidence'):.0%} interval "
         f"[{tabs.fmt(g('csl_M_ci_low'))}, {tabs.fmt(g('csl_M_ci_high'))}]), "
         f"λ = {tabs.fmt(g('csl_lambda'))}, Γ = {tabs.fmt(g('csl_Gamma'))} "
         f"(p_ref = {tabs.fmt(g('csl_p_ref'), 1e3)} kPa); paper M = "
         f"{tabs.fmt(ref['trends']['stress_ratio_cs_M'])}" if csl.get("csl_status") else "n/a"),
        ("CSL fit source", csl_source),
        ("figures", f"{len(drawn)} of {len(sections)} drawn"
         + ("; skipped: " + "; ".join(f"Fig. {s['number']} ({s['skip']})"
                                      for s in sections if s["skip"]) if len(drawn) < len(sections)
            else "")),
    ]
    provenance = [
        ("study file", study_nc.name),
        ("study file created", attrs.get("creation_time", "n/a")),
        ("created by", attrs.get("created_by", "n/a")),
        ("package version (gather)", attrs.get("package_version", "n/a")),
        ("package version (runs)", attrs.get("runs_package_version", "n/a")),
        ("LAMMPS version", attrs.get("lammps_version", "n/a")),
        ("git commit", attrs.get("git_commit", "n/a")),
        ("config hash", attrs.get("config_hash", "n/a")),
        ("final axial strain", attrs.get("final_strain", "n/a")),
        ("interpolation", attrs.get("interpolation", "n/a")),
        ("unexpected runs", attrs.get("unexpected_runs") or "none"),
        ("total wall time of the runs [s]", tabs.fmt(float(np.nansum(wall)) if wall.size else 0)),
        ("reference file", tabs._shown_path(ref.get("_path"))),
        ("report written by", f"demtriax.report {__version__}"),
        ("report created", _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")),
    ]
    config_text = attrs.get("config_yaml")
    if not config_text:
        config_text = "(the study file records no config; gather it with the workflow to keep it)"
    elif not isinstance(config_text, str):
        config_text = json.dumps(config_text)

    args = (title, summary, sections, tables, str(config_text), provenance)
    for name, render in (("report.html", _render_html), ("report.md", _render_md)):
        target = out_dir / name
        with atomic_output(target) as tmp:
            tmp.write_text(render(*args), encoding="utf-8")
        written.append(target)
    target = out_dir / "index.html"
    with atomic_output(target) as tmp:
        tmp.write_text(_INDEX.format(title=_esc(title)), encoding="utf-8")
    written.append(target)
    return written


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m demtriax.report",
        description="The paper's figure set, the critical-state line and the paper comparison "
                    "for a DEM triaxial study file (report.html, figures, tables).",
    )
    parser.add_argument("study_nc", metavar="STUDY_NC", help="study netCDF file (from gather)")
    parser.add_argument("out_dir", metavar="OUT_DIR", help="output directory")
    parser.add_argument("--reference", default=None, metavar="YAML",
                        help="the paper's values (default configs/reference/keishing2020.yaml)")
    parser.add_argument("--no-svg", action="store_true", help="PNG figures only")
    parser.add_argument("--plugin", default=None, metavar="SO",
                        help="the plugin whose laws Fig. 1 draws (default $TRIAX_PLUGIN or "
                             "build/styles/triaxstyles.so)")
    args = parser.parse_args(argv)
    for path in make_report(args.study_nc, args.out_dir, reference=args.reference,
                            svg=not args.no_svg, plugin=args.plugin):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
