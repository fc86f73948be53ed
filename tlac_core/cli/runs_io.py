"""``tlac runs export`` to OpenFAST .outb and gtsdf .hdf5, and of single runs by ``--key``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tlac_core.cli._common import open_store
from tlac_core.cli._output import print_json
from tlac_core.schema import ConfigError

__all__ = ["export_keys", "write_entry", "resolve_key", "imported_stats"]

_MIN_PREFIX = 6


def resolve_key(store, text: str) -> str:
    """A full key from a key or a unique prefix of at least 6 hex digits."""
    t = text.strip().lower()
    if len(t) == 64:
        return t
    if len(t) < _MIN_PREFIX or any(c not in "0123456789abcdef" for c in t):
        raise ConfigError("--key", text, f"a stored run's key or a prefix of at least {_MIN_PREFIX} hex digits")
    hits = [k for k in store.keys() if k.startswith(t)]
    if len(hits) != 1:
        raise ConfigError("--key", text, f"a prefix of exactly one stored key (it matches {len(hits)})")
    return hits[0]


def _atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    tmp.replace(path)


def write_entry(entry, out: Path, stem: str, fmt: str, file_id: int | None) -> Path:
    """Write one stored run as ``out/stem.<ext>``: csv, outb or hdf5, channels by :func:`channel_table`."""
    from tlac_core.io import write_gtsdf, write_outb
    from tlac_core.workflow.imports import channel_table, is_imported

    table = channel_table(entry)
    time = np.asarray(entry["time"], np.float64)
    data = np.column_stack([np.asarray(entry[a], np.float64) for a, *_ in table])
    # csv: the stored (unique, comma-free) array names; outb / hdf5: the original names
    names = [t[0] if fmt == "csv" else t[1] for t in table]
    units = [t[2] for t in table]
    desc = entry.meta["source"]["description"] if is_imported(entry) else f"tlac run {entry.key}"
    if fmt == "csv":
        path = out / f"{stem}.csv"
        tmp = path.with_name(path.name + ".tmp")
        np.savetxt(tmp, np.column_stack([time, data]), delimiter=",", header=",".join(["time_s", *names]),
                   comments="", fmt="%.9g")
        tmp.replace(path)
        return path
    if fmt == "outb":
        if file_id is None:
            file_id = 3 if all(len(s) <= 10 for s in names) and all(len(u) <= 8 for u in units) else 4
        try:
            blob = write_outb(time, names, units, data, file_id=file_id, description=desc)
        except ValueError as exc:
            raise ConfigError("--file-id", file_id, f"a FileID that holds this run ({exc}; FileID 4 holds "
                              "long names, 3 non-finite values)") from None
        path = out / f"{stem}.outb"
        _atomic(path, blob)
        return path
    if fmt == "hdf5":
        try:
            blob = write_gtsdf(time, names, units, [t[3] for t in table], data, name=stem, description=desc)
        except ValueError as exc:
            raise ConfigError("--format", fmt, f"finite channels for uint16 gtsdf ({exc})") from None
        path = out / f"{stem}.hdf5"
        _atomic(path, blob)
        return path
    raise ConfigError("--format", fmt, "csv, outb or hdf5")


def export_keys(args) -> int:
    """``tlac runs export --key KEY...``: each run written under its imported file's name (else its key)."""
    from tlac_core.cli.runs import file_stem
    from tlac_core.workflow.imports import is_imported

    store = open_store(args)
    entries = []
    for text in args.key:
        key = resolve_key(store, text)
        e = store.get(key)
        if e is None:
            raise ConfigError("--key", text, "the key of a stored, readable run (see `tlac runs list`)")
        entries.append(e)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for e in entries:
        stem = file_stem(Path(e.meta["source"]["file"]).stem) if is_imported(e) else e.key[:12]
        if sum(1 for x in entries if x is not e and x.meta.get("source", {}).get("file") ==
               e.meta.get("source", {}).get("file")) and is_imported(e):
            stem = f"{stem}_{e.key[:8]}"
        path = write_entry(e, out, stem, args.format, args.file_id)
        written.append({"key": e.key, "file": str(path), "rows": int(e["time"].size), "columns": len(e.arrays)})
    if args.json:
        print_json(written)
    else:
        print(f"wrote {len(written)} file(s) to {out}")
    return 0


def imported_stats(store, keys, segment_length: float) -> list[dict]:
    """One row per imported run: label, key, duration [s], the largest segment maxima [N m], 1 Hz
    DELs [N m] and energy [J] / mean power [W] where the mapped channels allow (NaN otherwise)."""
    from tlac_core.workflow.imported_analysis import analyse_imported

    full = [resolve_key(store, k) for k in keys]
    a = analyse_imported(store, full, segment_length, n_boot=0)
    rows = []
    for i, key in enumerate(full):
        seg = a.segments[a.segments["case"] == i]
        row = {"key": key[:12], "label": a.runs.cases["label"].iloc[i], "duration_s": float(a.dels["duration"].iloc[i])}
        for col in ("tower_base_fa_max", "blade_root_moop_max"):
            row[col + "_Nm"] = float(seg[col].max()) if col in seg else float("nan")
        for name in ("tower_fa", "blade_flap"):
            row[f"del_{name}_Nm"] = float(a.dels[name].iloc[i]) if name in a.dels else float("nan")
        e = a.energy
        row["energy_J"] = float(e["energy"].iloc[i]) if e is not None else float("nan")
        row["power_mean_W"] = float(e["power_mean"].iloc[i]) if e is not None else float("nan")
        rows.append(row)
    return rows
