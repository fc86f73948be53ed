"""The History side of the services: every closed-loop TLAC parameter set of the case set in the
store, its report row, the threshold mode it was run with and the order the runs were stored in
(the result strip's "previous run")."""

from __future__ import annotations

import pandas as pd

from app.services.errors import BaselineMissing
from tlac_core.analysis.sweep import tradeoff_table
from tlac_core.control.tlac import TlacParams
from tlac_core.schema import ConfigError, from_dict, to_dict
from tlac_core.store import StoreError
from tlac_core.workflow.evaluation import THRESHOLD_MODES
from tlac_core.workflow.reports import report_row

__all__ = ["HistoryMixin"]


class HistoryMixin:
    """Mixed into :class:`app.services.data.Services` (uses its store, cases, closed_loop, report)."""

    def _stored_tlac_params(self) -> dict[str, TlacParams]:
        """Setup digest -> parameters of every TLAC setup with stored runs of all this set's cases
        (in the order their last case was stored)."""
        labels = set(self.case_labels())
        by_setup: dict[str, list[str]] = {}
        last: dict[str, str] = {}
        for row in self.store.entries():  # oldest first
            s = row.get("summary") or {}
            if s.get("controller") == "tlac" and s.get("label") in labels and s.get("setup"):
                by_setup.setdefault(s["setup"], []).append(row["key"])
                last[s["setup"]] = str(row.get("created_utc"))
        by_setup = dict(sorted(by_setup.items(), key=lambda kv: (last[kv[0]], kv[0])))
        out = {}
        for digest, keys in by_setup.items():
            if len(set(keys)) < len(labels):
                continue
            entry = self.store.get(keys[0])
            tl = (entry.meta.get("setup") or {}).get("tlac") if entry is not None else None
            if not isinstance(tl, dict):
                continue
            try:
                out[digest] = from_dict(TlacParams, tl, edge=False)
            except ConfigError:
                continue  # written by another version of the parameters
        return out

    def history(self) -> pd.DataFrame:
        """Every closed-loop TLAC parameter set of this case set in the store: its parameters, the
        load changes, energy losses and derated fractions, and ``pareto`` (AEP loss vs tower-bottom
        reduction at probability 0.01). Empty before the first closed-loop run."""
        rows = []
        for digest, params in self._stored_tlac_params().items():
            mode = self.mode_of_setup(digest, params)
            if mode is None:
                continue  # run on another baseline (other turbine, model version or case set)
            try:
                if self.closed_loop(params, mode) is None:
                    continue
            except (ConfigError, StoreError, BaselineMissing):
                continue
            row = {"setup": digest, **to_dict(params), "cutoff_hz": self.prepared(params, mode).cutoff,
                   "tower_fa_reduction_pct": None, "energy_loss_aep_pct": None, "note": "", "thresholds": mode}
            try:
                rep = self.report(params, mode)
            except ConfigError as err:  # e.g. an AEP weighting needs two NTM wind speeds
                row["note"] = str(err)
                rows.append(row)
                continue
            row.update(report_row(rep))
            rows.append(row)
        if not rows:
            return pd.DataFrame()
        return tradeoff_table(rows).sort_values("setup").reset_index(drop=True)

    def params_of_setup(self, digest: str) -> TlacParams | None:
        """The parameters of a stored TLAC setup (a History row), or None."""
        return self._stored_tlac_params().get(digest)

    def mode_of_setup(self, digest: str, params: TlacParams | None = None) -> str | None:
        """The threshold mode whose setup of ``params`` (default: the stored ones) is ``digest``,
        or None when neither is (a run on another baseline)."""
        params = params if params is not None else self.params_of_setup(digest)
        if params is None:
            return None
        for mode in THRESHOLD_MODES:
            try:
                if self.setup_digest(params, mode) == digest:
                    return mode
            except (ConfigError, StoreError, BaselineMissing):
                continue
        return None

    def run_order(self) -> list[str]:
        """Setup digests of the stored closed-loop sets of this case set on this baseline, oldest
        first (by when their last case was stored)."""
        return [d for d, p in self._stored_tlac_params().items() if self.mode_of_setup(d, p) is not None]

    def previous_run(self, digest: str | None) -> str | None:
        """The set run just before ``digest`` (else the latest other one; None when there is none)."""
        order = self.run_order()
        if digest in order:
            i = order.index(digest)
            return order[i - 1] if i > 0 else next((d for d in reversed(order) if d != digest), None)
        return order[-1] if order else None

