"""``tlac runs``: what the results store holds."""

from __future__ import annotations

from tlac_core.cli._common import add_cache_dir, open_store
from tlac_core.cli._output import print_json, print_table


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("runs", help="list the stored runs", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="runs_command", metavar="ACTION")
    lst = sub.add_parser("list", help="one line per stored case")
    lst.add_argument("--json", action="store_true", help="print a JSON list of rows")
    add_cache_dir(lst)
    lst.set_defaults(func=run_list)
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
