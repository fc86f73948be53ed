"""What decides a run's numbers besides its case: turbine, controllers, simulation settings.

A :class:`Setup` builds the model and the controller stages of a batch and names itself in the
store key of every case it runs, so a change to any of it gives new keys.
"""

from __future__ import annotations

import copy
import functools
import hashlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from tlac_core.config import BoxConfig, Case, SimulationConfig, SiteConfig
from tlac_core.control.baseline import (
    DERATING_STRATEGIES,
    BaselineController,
    BaselineParams,
    load_controller,
    schedule_for,
)
from tlac_core.control.stage import Stage
from tlac_core.estimation.calibration import EstimatorConfig, load_estimator_config
from tlac_core.estimation.estimator import WindEstimator
from tlac_core.estimation.tables import EstimatorTables, estimator_tables
from tlac_core.schema import ConfigError, canonical_json, to_dict
from tlac_core.turbine.definition import TurbineDefinition, load_turbine
from tlac_core.turbine.model import TurbineModel

__all__ = ["MODEL_VERSION", "CONTROLLER_STAGES", "Setup", "default_setup"]

#: Bump when a change to the physics or the controllers changes results of unchanged inputs (7: the
#: default integrator became Heun's second order), then
#: re-record GOLDEN_RUN (``python -m tlac_core.simulation.golden``; tests/core/simulation/
#: test_golden_run.py fails when the physics changed and this was not bumped).
MODEL_VERSION = 7
#: (MODEL_VERSION it was recorded with, digest of the golden run's stored channels).
GOLDEN_RUN = (7, "658dd087af13529e")

#: the closed loop's controller stage (DTUWEC oracle hook)
CONTROLLER_STAGES = ("baseline", "dtuwec")


@dataclass(frozen=True)
class Setup:
    """Turbine, baseline controller (and derating strategy), simulation and site settings."""

    turbine: TurbineDefinition
    controller: BaselineParams
    strategy: str = "torque"
    sim: SimulationConfig = field(default_factory=SimulationConfig)
    site: SiteConfig = field(default_factory=SiteConfig)
    box: BoxConfig = field(default_factory=BoxConfig)
    estimator: EstimatorConfig = field(default_factory=load_estimator_config)
    n_elements: int = 18
    # --- DTUWEC oracle hook (tlac_core/control/dtuwec.py, extra "dtuwec"): "dtuwec" runs DTU's
    # compiled controller in place of the baseline; it has no power set-point input (no derating)
    controller_stage: str = "baseline"
    #: run the compiled estimator, supervisor and baseline stages (tlac_core/estimation/compiled.py,
    #: tlac_core/control/compiled*.py); False: the Python stages, the reference path. The two give
    #: bit-identical channels (tests/core/simulation/test_compiled_stages.py), so this is not part
    #: of the descriptor or the store keys.
    compiled_stages: bool = True

    def __post_init__(self) -> None:
        if self.controller_stage not in CONTROLLER_STAGES:
            raise ConfigError("controller_stage", self.controller_stage, f"one of {CONTROLLER_STAGES}")
        if self.strategy not in DERATING_STRATEGIES:
            raise ConfigError("strategy", self.strategy, f"one of {DERATING_STRATEGIES}")
        if not 6 <= self.n_elements <= 60:
            raise ConfigError("n_elements", self.n_elements, "6..60 blade elements")

    @property
    def controller_name(self) -> str:
        return self.controller_stage  # "baseline" unless the DTUWEC oracle hook is used

    def model(self) -> TurbineModel:
        return TurbineModel(self.turbine, self.n_elements, self.site.air_density)

    def estimator_tables(self, model: TurbineModel, cache_dir=None) -> EstimatorTables:
        """The estimator's view of the turbine (tables cached in ``cache_dir``)."""
        return estimator_tables(model, schedule_for(self.controller, self.turbine.generator.efficiency), cache_dir)

    def stages(self, model: TurbineModel, cases: list[Case], cache_dir=None) -> list[Stage]:
        """The stages of a batch, in the order the engine runs them: the wind-condition estimator
        (recorded in every run), then the baseline controller."""
        self.check_calibration()
        if self.controller_stage == "dtuwec":  # DTUWEC oracle hook: the optional extra, imported on use
            from tlac_core.control.dtuwec import DtuwecController
            control: Stage = DtuwecController()
        else:
            control = self.baseline_stage()
        return [self.estimator_stage(model, cache_dir), control]

    def estimator_stage(self, model: TurbineModel, cache_dir=None) -> Stage:
        """The wind-condition estimator, compiled or the Python reference (``compiled_stages``)."""
        if self.compiled_stages:
            from tlac_core.estimation.compiled import CompiledWindEstimator
            return CompiledWindEstimator(self.estimator_tables(model, cache_dir), self.estimator)
        return WindEstimator(self.estimator_tables(model, cache_dir), self.estimator)

    def baseline_stage(self) -> Stage:
        """The baseline controller, compiled or the Python reference (``compiled_stages``)."""
        if self.compiled_stages:
            from tlac_core.control.compiled import CompiledBaselineController
            return CompiledBaselineController(self.controller, self.turbine.generator.efficiency, self.strategy)
        return BaselineController(self.controller, self.turbine.generator.efficiency, self.strategy)

    def descriptor(self) -> dict[str, Any]:
        """Canonical description (SI) of everything here, for store keys and metadata (a fresh
        copy of the cached :meth:`_descriptor`)."""
        return copy.deepcopy(self._descriptor)

    @functools.cached_property
    def _descriptor(self) -> dict[str, Any]:
        return self._describe()

    def _describe(self) -> dict[str, Any]:
        return {
            "turbine": self.turbine.digest,
            "turbine_name": self.turbine.name,
            "controller": self.controller_name,
            "baseline": to_dict(self.controller, edge=False),
            "strategy": self.strategy,
            "simulation": to_dict(self.sim, edge=False),
            "site": to_dict(self.site, edge=False),
            "box": to_dict(self.box, edge=False),
            "estimator": to_dict(self.estimator, edge=False),
            "n_elements": self.n_elements,
            "model_version": MODEL_VERSION,
        }

    @functools.cached_property
    def calibration_digest(self) -> str:
        """Short hash of what the estimator calibration depends on: everything of
        :meth:`descriptor` except the calibration itself (no cycle), the turbulence box and the
        derating strategy and the supervisor (the calibration runs are deterministic, baseline, at
        full power)."""
        d = {"turbine": self.turbine.digest, "baseline": to_dict(self.controller, edge=False),
             "simulation": to_dict(self.sim, edge=False), "site": to_dict(self.site, edge=False),
             "estimator": self.estimator.settings(), "n_elements": self.n_elements, "model_version": MODEL_VERSION}
        return hashlib.sha256(canonical_json(d).encode()).hexdigest()[:12]

    def check_calibration(self) -> None:
        """Raise :class:`ConfigError` when the estimator calibration is in use but was fitted for
        another setup (or does not say for which): never a silent use of a stale table."""
        est = self.estimator
        if not est.calibrate or est.is_identity or est.setup_digest == self.calibration_digest:
            return
        raise ConfigError("estimator.setup_digest", est.setup_digest,
                          f"{self.calibration_digest!r}, the calibration digest of this setup: the estimator "
                          "calibration was fitted for another turbine, controller, simulation or model version; "
                          "refit it with `tlac calibrate` (or set estimator calibrate = false)")

    @functools.cached_property
    def digest(self) -> str:
        """Short hash of :meth:`descriptor` (names a parameter set in file names and tables)."""
        return hashlib.sha256(canonical_json(self.descriptor()).encode()).hexdigest()[:12]

    @functools.cached_property
    def batch_key(self) -> str:
        """Setups with equal keys may share one batch, each case with its own setup
        (:meth:`batch_stages`). Here the whole descriptor and the stage path: a baseline batch runs
        one setup; :class:`~tlac_core.simulation.tlac_setup.TlacSetup` leaves out its supervisor."""
        return f"{self.digest}-{int(self.compiled_stages)}"

    def batch_stages(self, model: TurbineModel, cases: list[Case], setups: list[Setup],
                     cache_dir=None) -> list[Stage]:
        """The stages of a batch whose case ``i`` runs with ``setups[i]`` (all of this
        :attr:`batch_key`)."""
        self._check_batch(cases, setups)
        return self.stages(model, cases, cache_dir)

    def _check_batch(self, cases: list[Case], setups: list[Setup]) -> None:
        if len(setups) != len(cases):
            raise ConfigError("setups", len(setups), f"one per case ({len(cases)})")
        for s in setups:
            if s.batch_key != self.batch_key:
                raise ConfigError("setups", s.batch_key, f"setups of one batch key ({self.batch_key})")

    def key_spec(self, case: Case, *, fresh: bool = True) -> dict[str, Any]:
        """The store-key specification of ``case`` run with this setup (with ``fresh=False`` its
        setup part is the cached descriptor itself: read-only, for a caller that only encodes it)."""
        shared, name, values = self.key_specs([case])
        return {**(copy.deepcopy(shared) if fresh else shared), name: values[0]}

    def key_specs(self, cases: Sequence[Case]) -> tuple[dict[str, Any], str, list[dict[str, Any]]]:
        """The :meth:`key_spec` of each of ``cases`` as (the part they share, the field that
        differs, its value per case), for a store's ``keys_varying`` (read-only: not copied)."""
        return {"kind": "run", "setup": self._descriptor}, "case", [to_dict(c, edge=False) for c in cases]


def default_setup(**changes) -> Setup:
    """The packaged DTU 10 MW with its DTUWEC-like baseline and default settings."""
    base = dict(turbine=load_turbine(), controller=load_controller())
    base.update(changes)
    return Setup(**base)
