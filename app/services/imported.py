"""The imported side of the services: runs of other tools (``tlac runs import``) in the store,
grouped into sets by their import label and turbine, and the analyses that need only the
mapped channels (segment statistics, exceedance, DELs, energy). Read-only: nothing here writes to
the store, runs a simulation or replays TLAC on an imported set.

A set's one name, wherever it shows (set chooser, figure titles, export file names), is
``imported: <label>, <format>, <file>`` (:attr:`ImportedSet.title`; several formats are joined
by '/', several files listed, more than three as a count).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math

import numpy as np

from app.services.memo import Memo
from tlac_core.schema import ConfigError
from tlac_core.workflow.imported_analysis import KNOWN_TURBINES, analyse_imported
from tlac_core.workflow.imports import channel_table, is_imported, load_imported

__all__ = ["ImportedSet", "ImportedMixin", "SIMULATED", "SEGMENT_LENGTH_S", "group_imported"]

#: the set chooser's value of the case set tlac simulated (every other value names an imported set)
SIMULATED = "simulated"
#: [s] segment length of the imported analyses (a run shorter than this is one segment)
SEGMENT_LENGTH_S = 100.0


@dataclasses.dataclass(frozen=True)
class ImportedSet:
    """Imported runs sharing one label and turbine (``turbine`` None: not given at import)."""

    set_id: str  #: stable id of (label, turbine): the set chooser's value
    label: str
    turbine: str | None
    files: tuple[str, ...]  #: source file names, in import order
    formats: tuple[str, ...]  #: each file's format (openfast-outb-2, hawc2-binary, ...)
    keys: tuple[str, ...]  #: store keys, in import order

    @property
    def format(self) -> str:
        return "/".join(dict.fromkeys(self.formats))

    @property
    def title(self) -> str:
        files = ", ".join(self.files) if len(self.files) <= 3 else f"{len(self.files)} files"
        return f"imported: {self.label}, {self.format}, {files}"

    @property
    def known_turbine(self) -> bool:
        """True when tlac models the turbine (its estimator could run on these runs)."""
        return self.turbine in KNOWN_TURBINES


def _set_id(label: str, turbine: str | None) -> str:
    text = json.dumps([label, turbine], ensure_ascii=True)
    return "imp-" + hashlib.sha256(text.encode()).hexdigest()[:16]


def group_imported(rows) -> list[ImportedSet]:
    """Imported sets of the store's manifest ``rows`` (oldest first), in order of first import."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        s = row.get("summary") or {}
        if s.get("kind") != "imported":
            continue
        label = str(s.get("label") or s.get("source") or "?")
        groups.setdefault((label, s.get("turbine")), []).append(
            {"key": row["key"], "file": str(s.get("source") or "?"), "format": str(s.get("format") or "?")})
    return [ImportedSet(_set_id(*g), g[0], g[1], tuple(m["file"] for m in members),
                        tuple(m["format"] for m in members), tuple(m["key"] for m in members))
            for g, members in groups.items()]


class ImportedMixin:
    """Mixed into :class:`app.services.data.Services` (uses its ``store`` and ``n_boot``)."""

    @property
    def _imported_memo(self) -> Memo:
        memo = self.__dict__.get("_imported_memo_")
        if memo is None:
            memo = self.__dict__["_imported_memo_"] = Memo(8)
        return memo

    def imported_sets(self) -> list[ImportedSet]:
        """Every imported set in the store (re-read on each call: imports come from the CLI)."""
        return group_imported(self.store.entries())

    def imported_set(self, set_id) -> ImportedSet:
        """The imported set ``set_id`` (an ImportedSet passes through: callers that resolved it
        once spare the store listing)."""
        if isinstance(set_id, ImportedSet):
            return set_id
        for s in self.imported_sets():
            if s.set_id == set_id:
                return s
        raise ConfigError("set", set_id, "an imported set of this store (see `tlac runs list`)")

    def imported_runs(self, set_id: str):
        """The set's runs as one RunData (ConfigError when they are not on one time grid)."""
        s = self.imported_set(set_id)

        def load():
            try:
                return load_imported(self.store, s.keys)
            except ConfigError as err:
                if err.field != "--key":
                    raise
                raise ConfigError("set", s.title, "runs on one time grid, which these are not (import runs of "
                                  "other grids under another --label; each run's time series still shows)") from None
        return self._imported_memo.get(("runs", s.keys), load)

    def imported_channels(self, set_id: str, run: int = 0) -> list[dict]:
        """``{"array", "name", "unit", "description", "mapped"}`` of every channel of run ``run``
        of the set: the file's own channels in its column order, then the channel map's tlac
        channels (``mapped`` True, SI units)."""
        s = self.imported_set(set_id)
        if isinstance(run, bool) or not isinstance(run, int) or not 0 <= run < len(s.keys):
            raise ConfigError("run", run, f"a run index in 0..{len(s.keys) - 1}")
        entry = self.store.get(s.keys[run])
        if entry is None or not is_imported(entry):
            raise ConfigError("run", run, "a stored imported run (the store lost it: re-import the file)")
        mapped = entry.meta.get("mapped") or {}
        return [{"array": a, "name": name, "unit": unit, "description": desc, "mapped": a in mapped}
                for a, name, unit, desc in channel_table(entry)]

    def imported_series(self, set_id: str, run: int, arrays) -> tuple[np.ndarray, list[tuple[str, str, np.ndarray]]]:
        """time [s] and (name, unit, values) of ``arrays`` of run ``run``, as stored (the file's
        own channels under their names and in their units, mapped ones in SI)."""
        s = self.imported_set(set_id)
        table = {c["array"]: c for c in self.imported_channels(s, run)}
        entry = self.store.get(s.keys[run])
        out = []
        for a in arrays:
            if a not in table:
                raise ConfigError("channel", a, "a channel of the imported run")
            out.append((table[a]["name"], table[a]["unit"], np.asarray(entry[a], float)))
        return np.asarray(entry["time"], float), out

    def imported_segment_length(self, set_id: str) -> float:
        """[s] the analyses' segment length: 100 s, or the whole run when it is shorter."""
        runs = self.imported_runs(self.imported_set(set_id))
        span = float(runs.time[-1] - runs.time[0])
        return SEGMENT_LENGTH_S if span >= SEGMENT_LENGTH_S else math.floor(span * 1e6) / 1e6

    def imported_analysis(self, set_id: str):
        """Segment statistics, exceedance (bootstrap over runs, ``n_boot``), DELs and energy of
        the set (tlac_core.workflow.imported_analysis.ImportedAnalysis), memoised per set."""
        s = self.imported_set(set_id)
        length = self.imported_segment_length(s)
        return self._imported_memo.get(("analysis", s.keys, length), lambda: analyse_imported(
            self.store, s.keys, length, n_boot=self.n_boot, seed=0))
