"""``tlac runs``: what the results store holds, and its runs exported as files."""

from __future__ import annotations

import re
from pathlib import Path

from tlac_core.cli._common import add_cache_dir, open_store
from tlac_core.cli._output import print_json, print_table
from tlac_core.schema import ConfigError

EXPORT_FORMATS = ("csv",)


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("runs", help="list or export the stored runs", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="runs_command", metavar="ACTION")
    lst = sub.add_parser("list", help="one line per stored case")
    lst.add_argument("--json", action="store_true", help="print a JSON list of rows")
    add_cache_dir(lst)
    lst.set_defaults(func=run_list)
    exp = sub.add_parser("export", help="write the stored runs of a case set, one file per case",
                         description="One CSV per case, named by the case label: a time_s column and every "
                         "stored channel under its stored name (units: README, 'Exported channels').")
    exp.add_argument("--set", dest="case_set", default="reference", help="'reference' or a case-matrix TOML file")
    exp.add_argument("--controller", default="baseline", help="baseline or tlac")
    exp.add_argument("--params", default=None, help="TLAC parameters TOML (with --controller tlac)")
    exp.add_argument("--format", default="csv", help="csv (the only format so far)")
    exp.add_argument("--output", required=True, help="directory to write into (created if missing)")
    exp.add_argument("--json", action="store_true", help="print the written files as JSON")
    add_cache_dir(exp)
    exp.add_argument("--turbine", default=None, help="turbine definition TOML (default: the packaged DTU 10 MW)")
    exp.add_argument("--controller-file", default=None, help="baseline controller constants TOML (default: DTUWEC)")
    exp.set_defaults(func=run_export)
    p.set_defaults(func=lambda args: p.print_help() or 0)


def run_list(args) -> int:
    rows = []
    for r in open_store(args).entries():
        s = r.get("summary") or {}
        rows.append({"key": r["key"], "created_utc": r.get("created_utc"), **s})
    if args.json:
        print_json(rows)
        return 0
    cols = ["key", "controller", "setup", "model", "wind_speed", "seed", "direction_deg", "created_utc"]
    print_table([{c: (r.get(c) if c != "key" else r["key"][:12]) for c in cols} for r in rows], cols)
    print(f"{len(rows)} stored run(s)")
    return 0


def file_stem(label: str) -> str:
    """A file name from a case label: 'm/s' becomes 'mps', blanks '_', anything else outside
    [A-Za-z0-9+-.] '_' (``NTM 12 m/s s1 +0deg`` -> ``NTM_12mps_s1_+0deg``)."""
    return re.sub(r"[^A-Za-z0-9+\-.]", "_", label.replace(" m/s", "mps").replace(" ", "_"))


def _export_setup(args, store, cases):
    """The setup whose stored runs are exported (the TLAC one is rebuilt from the stored baseline)."""
    from tlac_core.cli._tlac import baseline_setup, load_params

    base = baseline_setup(args)
    if args.controller == "baseline":
        return base
    from tlac_core.workflow.runs import load_runs
    from tlac_core.workflow.tlac import prepare_tlac

    return prepare_tlac(load_params(args.params), base, load_runs(store, base, cases)).setup


def run_export(args) -> int:
    import numpy as np

    from tlac_core.simulation.cases import resolve_case_set

    if args.controller not in ("baseline", "tlac"):
        raise ConfigError("--controller", args.controller, "baseline or tlac")
    if args.params is not None and args.controller != "tlac":
        raise ConfigError("--params", args.params, "only with --controller tlac")
    if args.format not in EXPORT_FORMATS:
        raise ConfigError("--format", args.format, "one of " + ", ".join(EXPORT_FORMATS))
    cases = resolve_case_set(args.case_set).cases()
    store = open_store(args)
    setup = _export_setup(args, store, cases)
    entries = []
    for c in cases:  # all present before anything is written
        e = store.get(store.key_for(setup.key_spec(c)))
        if e is None:
            raise ConfigError("runs", c.label, f"a stored {args.controller} run of this case with setup "
                              f"{setup.digest} (run `tlac simulate` with the same --set and --controller first)")
        entries.append(e)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    stems = [file_stem(c.label) for c in cases]
    written = []
    for c, e, stem in zip(cases, entries, stems, strict=True):
        if stems.count(stem) > 1:  # labels omit the class and duration: keep files apart by key
            stem = f"{stem}_{e.key[:8]}"
        names = [k for k in sorted(e.arrays) if k != "time"]
        cols = [np.asarray(e["time"], float)] + [np.asarray(e[k], float) for k in names]
        path = out / f"{stem}.csv"
        tmp = path.with_suffix(".csv.tmp")
        np.savetxt(tmp, np.column_stack(cols), delimiter=",", header=",".join(["time_s", *names]), comments="",
                   fmt="%.9g")
        tmp.replace(path)
        written.append({"label": c.label, "file": str(path), "rows": int(cols[0].size), "columns": len(cols)})
    if args.json:
        print_json(written)
    else:
        print(f"wrote {len(written)} file(s) to {out}")
    return 0
