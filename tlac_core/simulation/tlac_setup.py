"""The closed loop with the TLAC supervisor between the estimator and the baseline controller."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from tlac_core.config import Case
from tlac_core.control.stage import Stage
from tlac_core.control.tlac import ThresholdTable, TlacParams, TlacSupervisor
from tlac_core.schema import ConfigError, to_dict
from tlac_core.simulation.setup import Setup
from tlac_core.turbine.model import TurbineModel

__all__ = ["TlacSetup"]


@dataclass(frozen=True)
class TlacSetup(Setup):
    """A :class:`Setup` whose stages are estimator -> TLAC supervisor -> baseline controller.

    ``thresholds`` and the resolved filter ``cutoff`` [Hz] come from baseline runs (see
    tlac_core.workflow); the derating strategy is the supervisor's.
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

    def stages(self, model: TurbineModel, cases: list[Case], cache_dir=None) -> list[Stage]:
        self.check_calibration()
        if self.compiled_stages:
            from tlac_core.control.compiled_tlac import CompiledTlacSupervisor
            supervisor: Stage = CompiledTlacSupervisor(self.tlac, self.thresholds, self.cutoff)
        else:
            supervisor = TlacSupervisor(self.tlac, self.thresholds, self.cutoff)
        return [self.estimator_stage(model, cache_dir), supervisor, self.baseline_stage()]

    def _describe(self) -> dict[str, Any]:
        d = super()._describe()
        d.update(tlac=to_dict(self.tlac, edge=False), thresholds=to_dict(self.thresholds, edge=False),
                 cutoff=self.cutoff)
        return d
