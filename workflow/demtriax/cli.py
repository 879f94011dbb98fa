"""The `demtriax` command (installed into the venv by `make install`).

    demtriax status results/<study> [--config configs/<study>.yaml]

lists a study's preparations and runs, replicate by replicate, as done, started (running,
or failed: the last line of its log) or pending, with the cost model's core-hours still to
go (demtriax.plan.cost).  The study's config is the one its last run recorded
(results/<study>/config.json, written by the workflow), or --config.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from demtriax.core.paths import shown
from demtriax.plan import cost, study

CONFIG_RECORD = "config.json"


def record_config(cfg: dict, res_dir) -> None:
    """Keep a study's complete config beside its results (for `demtriax status`), rewritten
    only when it changed."""
    from demtriax.core.files import write_json  # noqa: PLC0415

    path = Path(res_dir) / CONFIG_RECORD
    text = json.dumps(cfg, indent=2, sort_keys=True, default=float) + "\n"
    if not path.is_file() or path.read_text() != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_json(path, cfg)


def _last_line(log: Path) -> str:
    try:
        lines = [ln.strip() for ln in log.read_text(errors="replace").splitlines() if ln.strip()]
    except OSError:
        return ""
    return lines[-1][:160] if lines else ""


def study_status(cfg: dict, res_dir) -> dict:
    """Every preparation and run of every replicate with its state (done, started,
    pending), and the predicted core-hours of what is not done."""
    res = Path(res_dir)
    runs = study.run_table(cfg)
    items = []
    for k in study.replicates(cfg):
        for prep in study.preparations(cfg):
            out = res / "samples" / f"r{k}" / f"{prep}.restart"
            log = res / "logs" / f"r{k}" / f"prepare-{prep}.log"
            hours = cost.predict_preparation(cfg, prep)["core_hours"]
            items.append(_item("preparation", prep, k, out, log, hours))
        for rid, run in sorted(runs.items()):
            out = res / "runs" / rid / f"r{k}.nc"
            log = res / "logs" / f"r{k}" / f"{rid}.log"
            items.append(_item("run", rid, k, out, log, cost.predict_run(cfg, run)["core_hours"]))
    left = [i for i in items if i["state"] != "done"]
    return {"study": cfg["study"], "results": shown(res), "items": items,
            "core_hours_left": sum(i["core_hours"] for i in left),
            "core_hours_total": sum(i["core_hours"] for i in items),
            "study_nc": (res / "study.nc").is_file()}


def _item(kind, name, replicate, out: Path, log: Path, hours: float) -> dict:
    state = "done" if out.is_file() else "started" if log.is_file() else "pending"
    return {"kind": kind, "name": name, "replicate": replicate, "state": state,
            "core_hours": hours, "log": shown(log) if state == "started" else "",
            "last_line": _last_line(log) if state == "started" else ""}


def format_status(st: dict) -> str:
    lines = [f"study {st['study']} ({st['results']})"]
    for kind in ("preparation", "run"):
        mine = [i for i in st["items"] if i["kind"] == kind]
        counts = {s: sum(i["state"] == s for i in mine) for s in ("done", "started", "pending")}
        lines.append(f"{kind}s: {counts['done']} done, {counts['started']} started "
                     f"(running, or stopped before the end), {counts['pending']} pending, "
                     f"of {len(mine)}")
    for i in (i for i in st["items"] if i["state"] == "started"):
        lines.append(f"  started: {i['kind']} {i['name']} r{i['replicate']} "
                     f"({i['log']}: {i['last_line']})")
    lines.append(f"core-hours still to go by the cost model: {st['core_hours_left']:.2f} "
                 f"of {st['core_hours_total']:.2f} (a started job counted whole)")
    lines.append("study.nc: " + ("written" if st["study_nc"] else "not yet written"))
    return "\n".join(lines)


def _load(res: Path, config: str | None) -> dict:
    if config:
        return study.load_config(config)
    record = res / CONFIG_RECORD
    if not record.is_file():
        raise SystemExit(f"demtriax status: {shown(record)} does not exist (the workflow writes "
                         "it when the study runs): give the study's config with --config")
    return study.load_config(json.loads(record.read_text()))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="demtriax", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("status", help="what a study has done and what it still has to do")
    p.add_argument("results", help="the study's results folder, results/<study>")
    p.add_argument("--config", help="the study's config file (default: the one it recorded)")
    p.add_argument("--json", action="store_true", help="print the status as JSON")
    args = parser.parse_args(argv)
    res = Path(args.results)
    if not res.is_dir():
        raise SystemExit(f"demtriax status: no results folder {args.results}")
    st = study_status(_load(res, args.config), res)
    print(json.dumps(st, indent=2) if args.json else format_status(st))
    return 0


if __name__ == "__main__":
    sys.exit(main())
