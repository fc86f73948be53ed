"""``tlac runs``: what the results store holds, other tools' runs imported, and runs exported as files."""

from __future__ import annotations

import re
from pathlib import Path

from tlac_core.cli._common import add_cache_dir, open_store
from tlac_core.cli._output import print_json, print_table
from tlac_core.schema import ConfigError

EXPORT_FORMATS = ("csv", "outb", "hdf5")
IMPORT_FORMATS = ("auto", "openfast", "hawc2")


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("runs", help="list, import or export the stored runs",
                              description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="runs_command", metavar="ACTION")
    lst = sub.add_parser("list", help="one line per stored case")
    lst.add_argument("--json", action="store_true", help="print a JSON list of rows")
    add_cache_dir(lst)
    lst.set_defaults(func=run_list)
    imp = sub.add_parser("import", help="store OpenFAST or HAWC2 result files as runs",
                         description="Each file becomes a stored run: its channels under their own names and "
                         "units, the channel map's tlac channels (SI) added, provenance kept. Every file is read "
                         "and checked before any is stored; importing a file again is a no-op.")
    imp.add_argument("files", nargs="+", metavar="FILE", help=".outb/.out (OpenFAST), .sel/.dat or .hdf5 (HAWC2)")
    imp.add_argument("--format", default="auto", help="openfast, hawc2 or auto (by extension and content)")
    imp.add_argument("--channel-map", default=None,
                     help="channel map TOML, or a preset: openfast, dtu10mw-hawc2 (default: no mapped channels)")
    imp.add_argument("--turbine", default=None, help="name of the turbine the runs are of (recorded)")
    imp.add_argument("--label", default=None, help="label of the imported runs (default: the file name)")
    add_cache_dir(imp)
    imp.add_argument("--json", action="store_true", help="print the imported runs as JSON")
    imp.set_defaults(func=run_import)
    sta = sub.add_parser("stats", help="load statistics of imported runs: extremes, DELs, energy",
                         description="Per imported run (mapped channels only): the largest tower-base and "
                         "blade-root moments over its segments, 1 Hz DELs (tower m=4, blade m=10), energy and "
                         "mean electrical power.")
    sta.add_argument("--key", action="append", required=True, help="an imported run's key or unique prefix")
    sta.add_argument("--segment-length", default="100", help="segment length [s] (default 100)")
    add_cache_dir(sta)
    sta.add_argument("--json", action="store_true", help="print the rows as JSON")
    sta.set_defaults(func=run_stats)
    exp = sub.add_parser("export", help="write stored runs (a case set, or --key) one file per run",
                         description="One file per case, named by the case label (--key: by the imported "
                         "file's name, else the key): csv (a time_s column and every stored channel under its "
                         "stored name; units: README, 'Exported channels'), outb (OpenFAST binary) or hdf5 "
                         "(gtsdf) with units and descriptions.")
    exp.add_argument("--set", dest="case_set", default="reference", help="'reference' or a case-matrix TOML file")
    exp.add_argument("--controller", default="baseline", help="baseline or tlac")
    exp.add_argument("--params", default=None, help="TLAC parameters TOML (with --controller tlac)")
    exp.add_argument("--key", action="append", default=None,
                     help="a stored run's key or a unique prefix (repeatable; instead of --set)")
    exp.add_argument("--format", default="csv", help="csv, outb or hdf5")
    exp.add_argument("--file-id", type=int, default=None,
                     help="outb FileID: 2 (int16), 3 (float64), 4 (int16, long names); default 3, or 4 when a "
                     "name is longer than 10 characters")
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
    cols = ["key", "controller", "setup", "model", "wind_speed", "seed", "direction_deg", "created_utc", "source"]
    for r in rows:  # an imported run: its file in place of a case
        if r.get("kind") == "imported":
            r["controller"], r["model"] = "imported", r.get("format")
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
    from tlac_core.workflow.runs import run_keys

    if args.controller not in ("baseline", "tlac"):
        raise ConfigError("--controller", args.controller, "baseline or tlac")
    if args.params is not None and args.controller != "tlac":
        raise ConfigError("--params", args.params, "only with --controller tlac")
    if args.format not in EXPORT_FORMATS:
        raise ConfigError("--format", args.format, "one of " + ", ".join(EXPORT_FORMATS))
    if args.file_id is not None and (args.format != "outb" or args.file_id not in (2, 3, 4)):
        raise ConfigError("--file-id", args.file_id, "2, 3 or 4, with --format outb")
    if args.key:
        from tlac_core.cli.runs_io import export_keys

        return export_keys(args)
    cases = resolve_case_set(args.case_set).cases()
    store = open_store(args)
    setup = _export_setup(args, store, cases)
    entries = []
    for c, key in zip(cases, run_keys(store, setup, cases), strict=True):  # all present before anything is written
        e = store.get(key)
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
        if args.format == "csv":
            path = out / f"{stem}.csv"
            tmp = path.with_suffix(".csv.tmp")
            np.savetxt(tmp, np.column_stack(cols), delimiter=",", header=",".join(["time_s", *names]), comments="",
                       fmt="%.9g")
            tmp.replace(path)
        else:
            from tlac_core.cli.runs_io import write_entry

            path = write_entry(e, out, stem, args.format, args.file_id)
        written.append({"label": c.label, "file": str(path), "rows": int(cols[0].size), "columns": len(cols)})
    if args.json:
        print_json(written)
    else:
        print(f"wrote {len(written)} file(s) to {out}")
    return 0


def run_import(args) -> int:
    from tlac_core.workflow.imports import import_files

    if args.format not in IMPORT_FORMATS:
        raise ConfigError("--format", args.format, "one of " + ", ".join(IMPORT_FORMATS))
    store = open_store(args)
    done = import_files(store, args.files, args.format, args.channel_map, args.turbine, args.label)
    if args.json:
        print_json([plan.row(key) for plan, key, _ in done])
        return 0
    for plan, key, added in done:
        r = plan.row(key)
        print(f"{key[:12]}  {'imported' if added else 'already stored'}  {r['source']}  {r['format']}  "
              f"{r['channels']} channels  {r['duration_s']:g} s  dt {r['dt_s']:g} s")
    return 0


def run_stats(args) -> int:
    from tlac_core.cli._common import number
    from tlac_core.cli.runs_io import imported_stats

    rows = imported_stats(open_store(args), args.key, number("--segment-length", args.segment_length, lo=0.0))
    if args.json:
        print_json(rows)
        return 0
    cols = list(rows[0])
    print_table([{c: (f"{r[c]:.4g}" if isinstance(r[c], float) else r[c]) for c in cols} for r in rows], cols)
    return 0
