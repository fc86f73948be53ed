"""Other tools' runs in the store: import a result file, load imported runs for analysis, and the
names, units and descriptions of any stored run for export.

An imported run is one store entry: ``time`` [s], every channel of the file under its own name
(made a valid array name: characters outside ``[A-Za-z0-9_.-]`` become ``_``, a repeated name
gets ``__<column>``) in the file's units, plus the channel map's tlac channels in SI units.
``meta["channels"]`` keeps each array's original name, unit and description; ``meta["source"]``
the provenance (file name, sha256, format, tool version). The key hashes the file's bytes, the
format, the channel map's text and the turbine name, so importing the same file again is a no-op.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from tlac_core.io import ChannelMap, SourceFile, apply_map, load_channel_map, read_result
from tlac_core.schema import ConfigError

__all__ = ["IMPORTER_VERSION", "ImportPlan", "plan_import", "store_import", "import_files", "load_imported",
           "channel_table", "is_imported"]

IMPORTER_VERSION = 1
_BAD = re.compile(r"[^A-Za-z0-9_.\-]")
_TURBINE_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}")


def _array_names(names: Sequence[str], reserved: set[str]) -> list[str]:
    out, used = [], set(reserved)
    for j, n in enumerate(names):
        a = _BAD.sub("_", n.strip())[:100] or f"ch{j + 1}"
        if a[0] in ".-":
            a = "_" + a
        if a in used:
            a = f"{a}__{j + 1}"
        used.add(a)
        out.append(a)
    return out


class ImportPlan:
    """A file read, checked and mapped, ready to be stored (nothing is written before :func:`store_import`)."""

    def __init__(self, src: SourceFile, cmap: ChannelMap | None, turbine: str | None, label: str | None):
        ts = src.series
        mapped, mapped_units, prov = apply_map(ts, cmap) if cmap is not None else ({}, {}, {})
        names = _array_names(ts.names, {"time", *mapped})
        self.source = src
        self.arrays = {"time": np.asarray(ts.time, np.float64)}
        self.arrays.update({a: np.ascontiguousarray(ts.data[:, j]) for j, a in enumerate(names)})
        self.arrays.update({k: np.asarray(v, np.float64) for k, v in mapped.items()})
        n = ts.time.size
        self.dt_s = float((ts.time[-1] - ts.time[0]) / (n - 1)) if n > 1 else 0.0
        self.duration_s = float(ts.time[-1] - ts.time[0])
        label = label if label is not None else src.path.name
        provenance = {"file": src.path.name, "sha256": src.sha256, "companions": src.companions, "format": ts.fmt,
                      "tool_version": ts.tool_version, "description": ts.description[:2000]}
        channels = [{"array": a, "name": ts.names[j], "unit": ts.units[j], "description": ts.descriptions[j],
                     "column": j + 1} for j, a in enumerate(names)]
        units = {"time": ["s", "time"]}
        units.update({c["array"]: [c["unit"], c["description"] or c["name"]] for c in channels})
        units.update({k: list(v) for k, v in mapped_units.items()})
        self.spec = {"kind": "imported-run", "importer_version": IMPORTER_VERSION, "sha256": src.sha256,
                     "companions": src.companions, "format": ts.fmt,
                     "channel_map": None if cmap is None else cmap.digest, "turbine": turbine}
        self.meta = {"kind": "imported", "source": provenance, "channels": channels, "units": units,
                     "mapped": prov, "channel_map": None if cmap is None else cmap.name, "turbine": turbine,
                     "label": label}
        self.summary = {"kind": "imported", "label": label, "source": src.path.name, "format": ts.fmt,
                        "turbine": turbine, "channels": len(self.arrays) - 1, "duration_s": self.duration_s,
                        "dt_s": self.dt_s, "sha256": src.sha256}

    def row(self, key: str) -> dict:
        """The ``--json`` row of this import."""
        return {"key": key, "source": str(self.source.path), "format": self.source.series.fmt,
                "channels": len(self.arrays) - 1, "duration_s": self.duration_s, "dt_s": self.dt_s,
                "sha256": self.source.sha256}


def plan_import(path, fmt: str = "auto", channel_map: str | None = None, turbine: str | None = None,
                label: str | None = None) -> ImportPlan:
    """Read, check and map one file (ReadError / ConfigError on anything wrong; nothing stored)."""
    if turbine is not None and not _TURBINE_RE.fullmatch(turbine):
        raise ConfigError("--turbine", turbine, "a name of letters, digits, '_', '.', '-' (at most 64)")
    cmap = load_channel_map(channel_map) if channel_map is not None else None
    return ImportPlan(read_result(path, fmt), cmap, turbine, label)


def store_import(store, plan: ImportPlan) -> tuple[str, bool]:
    """Store a planned import; (key, True if newly stored, False if it was there already)."""
    key = store.key_for(plan.spec)
    added = store.put(key, plan.arrays, meta=plan.meta, summary=plan.summary, spec=plan.spec)
    return key, added


def import_files(store, paths: Sequence, fmt: str = "auto", channel_map: str | None = None,
                 turbine: str | None = None, label: str | None = None) -> list[tuple[ImportPlan, str, bool]]:
    """Import ``paths``: all are read and checked first, so one bad file stores none."""
    plans = [plan_import(p, fmt, channel_map, turbine, label) for p in paths]
    return [(p, *store_import(store, p)) for p in plans]


def is_imported(entry) -> bool:
    return entry.meta.get("kind") == "imported"


def channel_table(entry) -> list[tuple[str, str, str, str]]:
    """(array, name, unit, description) of every channel of a stored run except time: an imported
    run's own channels in the file's column order under their original names, then the mapped
    ones; a simulated run's channels under their stored names, sorted."""
    units = entry.meta.get("units", {})
    out, seen = [], {"time"}
    if is_imported(entry):
        for c in entry.meta.get("channels", []):
            if c["array"] in entry.arrays:
                out.append((c["array"], c["name"], c["unit"], c["description"]))
                seen.add(c["array"])
    for a in sorted(k for k in entry.arrays if k not in seen):
        u = units.get(a, ["", ""])
        out.append((a, a, str(u[0]), str(u[1]) if len(u) > 1 else ""))
    return out


def load_imported(store, keys: Sequence[str]):
    """Imported runs as RunData (one case per key; they must share one time grid). Case rows:
    model 'imported', dlc and label the import label, wind_speed the mean hub wind speed when a map
    gave one (else NaN), seed the run's position in ``keys`` (each run its own bootstrap cluster),
    transient 0. Returns a :class:`~tlac_core.analysis.runs.RunData`."""
    from tlac_core.analysis.runs import RunData  # here: `tlac runs import` need not load the analysis package

    entries, rows, units = [], [], {}
    for k in keys:
        e = store.get(k)
        if e is None or not is_imported(e):
            raise ConfigError("--key", k, "the key of a stored imported run (see `tlac runs list`)")
        entries.append(e.arrays)
        ws = float(np.mean(e["hub_wind_speed"])) if "hub_wind_speed" in e else math.nan
        label = e.meta.get("label") or Path(e.meta["source"]["file"]).name
        rows.append({"model": "imported", "dlc": label, "wind_speed": ws, "seed": len(rows), "direction_deg": 0.0,
                     "turbulence_class": "", "transient": 0.0, "label": label})
        units.update({n: tuple(v) for n, v in e.meta.get("units", {}).items()})
    try:
        return RunData.from_cases(entries, rows, units)
    except ValueError as exc:
        raise ConfigError("--key", list(keys), f"imported runs on one time grid ({exc})") from None
