"""The closed loop with the TLAC supervisor between the estimator and the baseline controller."""

from __future__ import annotations

import dataclasses
import functools
import hashlib
from dataclasses import dataclass, field
from typing import Any

from tlac_core.config import Case
from tlac_core.control.stage import Stage
from tlac_core.control.tlac import ThresholdTable, TlacParams, TlacSupervisor
from tlac_core.schema import ConfigError, canonical_json, to_dict
from tlac_core.simulation.setup import Setup
from tlac_core.turbine.model import TurbineModel

__all__ = ["TlacSetup"]


@dataclass(frozen=True)
class TlacSetup(Setup):
    """A :class:`Setup` whose stages are estimator -> TLAC supervisor -> baseline controller.

    ``thresholds`` and the resolved filter ``cutoff`` [Hz] come from baseline runs (see
    tlac_core.workflow); the derating strategy is the supervisor's. TLAC setups that differ only in
    the supervisor share :attr:`batch_key`: a batch mixes them (:meth:`batch_stages`).
    """

    tlac: TlacParams = field(default_factory=TlacParams)
    thresholds: ThresholdTable | None = None
    cutoff: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.controller_stage != "baseline":  # the DTUWEC has no power set-point input
            raise ConfigError("controller_stage", self.controller_stage, "baseline (TLAC derates through it)")
        if self.thresholds is None:
            raise ConfigError("thresholds", None, "a threshold table computed from baseline runs")
        if not self.cutoff > 0:
            raise ConfigError("cutoff", self.cutoff, "a resolved cut-off frequency > 0 Hz")
        if self.strategy != self.tlac.strategy:
            raise ConfigError("strategy", self.strategy, f"the supervisor's strategy ({self.tlac.strategy})")

    @property
    def controller_name(self) -> str:
        return "tlac"

    @functools.cached_property
    def baseline(self) -> Setup:
        """This setup without its supervisor: the baseline runs a TLAC run follows until its
        supervisor first acts (tlac_core/simulation/warm_start.py)."""
        return Setup(**{f.name: getattr(self, f.name) for f in dataclasses.fields(Setup)})

    def stages(self, model: TurbineModel, cases: list[Case], cache_dir=None) -> list[Stage]:
        return self._stages(model, self.tlac, self.thresholds, self.cutoff, cache_dir)

    @functools.cached_property
    def batch_key(self) -> str:
        """The descriptor without the supervisor's parameters, thresholds and cut-off (per case
        in a batch), and the stage path: TLAC setups that differ only there share batches."""
        d = {k: v for k, v in self.descriptor().items() if k not in ("tlac", "thresholds", "cutoff")}
        return f"tlac-{hashlib.sha256(canonical_json(d).encode()).hexdigest()[:12]}-{int(self.compiled_stages)}"

    def batch_stages(self, model: TurbineModel, cases: list[Case], setups: list[Setup],
                     cache_dir=None) -> list[Stage]:
        """The stages of a batch mixing parameter sets: case ``i`` gets the supervisor parameters,
        thresholds and cut-off of ``setups[i]`` (per-case arrays inside the supervisor stage)."""
        self._check_batch(cases, setups)
        return self._stages(model, *_per_case(setups), cache_dir)

    def supervisor_stage(self, setups: list[Setup] | None = None) -> Stage:
        """The supervisor of a batch (with ``setups``, case ``i`` gets the parameters, thresholds and
        cut-off of ``setups[i]``), compiled or the Python reference (``compiled_stages``)."""
        if setups is None:
            return self._supervisor(self.tlac, self.thresholds, self.cutoff)
        return self._supervisor(*_per_case(setups))

    def _supervisor(self, params, thresholds, cutoff) -> Stage:
        if self.compiled_stages:
            from tlac_core.control.compiled_tlac import CompiledTlacSupervisor
            return CompiledTlacSupervisor(params, thresholds, cutoff)
        return TlacSupervisor(params, thresholds, cutoff)

    def _stages(self, model, params, thresholds, cutoff, cache_dir) -> list[Stage]:
        self.check_calibration()
        return [self.estimator_stage(model, cache_dir), self._supervisor(params, thresholds, cutoff),
                self.baseline_stage()]

    def _describe(self) -> dict[str, Any]:
        d = super()._describe()
        d.update(tlac=to_dict(self.tlac, edge=False), thresholds=to_dict(self.thresholds, edge=False),
                 cutoff=self.cutoff)
        return d


def _per_case(setups: list[Setup]) -> tuple[list, list, list]:
    """The supervisor's parameters, thresholds and cut-off of each case of a mixed batch."""
    return [s.tlac for s in setups], [s.thresholds for s in setups], [s.cutoff for s in setups]
