"""A vs B: two stored closed-loop TLAC parameter sets and the baseline, each set named by its one
name (the setup digest, "setup d48801ef3d43", as the status line and History say) plus what
differs from the other set ("q 0.95 / p_lim 0.6").

Every number comes from tlac_core: the exceedance curves and their fitted load changes from the
services (analysis.exceedance, memoised per setup), the energy loss per wind speed from
analysis.energy, the lifetime DELs from analysis.fatigue (``del_change`` without bootstrap,
memoised here per setup: a rainflow count of every case).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

from app.services.memo import Memo
from tlac_core.analysis.fatigue import del_change
from tlac_core.control.tlac import TlacParams
from tlac_core.schema import ConfigError, field_specs, to_dict

__all__ = ["differing_params", "set_labels", "set_values", "stored_sets", "ComparedSet", "Comparison", "compare_sets",
           "COMPARE_PROBABILITY", "SHORT_NAMES"]

#: the exceedance probability (per 100 s segment) whose fitted load change the overlays write
COMPARE_PROBABILITY = 0.01
#: how a parameter is written in a label (the method's own short names); others by their TOML key
SHORT_NAMES = {"quantile": "q"}
_SPECS = {s.key: s for s in field_specs(TlacParams).values()}
#: the keys that make a parameter set: the TlacParams TOML keys, then the threshold mode
PARAMETER_KEYS = (*_SPECS, "thresholds")
#: a key that may be absent (or None / NaN): its absence means "automatic"
_OPTIONAL = frozenset(k for k, s in _SPECS.items() if s.optional)

_DELS = Memo(16)


def _missing(v) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def _text(key: str, v) -> str:
    name = SHORT_NAMES.get(key, key)
    if _missing(v):
        return f"{name} auto"
    if key == "thresholds":
        return f"thresholds {v}"
    if isinstance(v, bool):
        return f"{name} {'on' if v else 'off'}"
    if isinstance(v, (int, float)):
        spec = _SPECS.get(key)
        unit = f" {spec.unit}" if spec is not None and spec.unit not in ("", "-") else ""
        return f"{name} {float(v):.4g}{unit}"
    return f"{name} {v}"


def _same(x, y) -> bool:
    if _missing(x) or _missing(y):
        return _missing(x) and _missing(y)
    if isinstance(x, bool) or isinstance(y, bool) or not all(isinstance(v, (int, float)) for v in (x, y)):
        return x == y
    return math.isclose(float(x), float(y), rel_tol=1e-9, abs_tol=0.0)


def _keys(rows: Sequence[Mapping]) -> list[str]:
    """The parameter keys to compare over ``rows``, in declaration order: those every row has,
    and the optional ones (absent = automatic) any row has."""
    return [k for k in PARAMETER_KEYS
            if all(k in r for r in rows) or (k in _OPTIONAL and any(k in r for r in rows))]


def differing_params(a: Mapping, b: Mapping) -> str:
    """``a``'s values of the parameters where ``a`` and ``b`` differ, in declaration order,
    joined by " / " (``"q 0.95 / p_lim 0.6"``; units where the parameter has one, ``"t_bs 30 s"``;
    the threshold mode as ``"thresholds in-sample"``); ``"same parameters"`` when none differs.

    ``a`` and ``b`` are parameter dicts by TOML key (``to_dict(TlacParams)``, optionally with
    ``thresholds``) or History rows: other keys are ignored, a key only one of them has is not
    compared, except the cut-off, whose absence means automatic."""
    if not isinstance(a, Mapping) or not isinstance(b, Mapping):
        raise ConfigError("parameters", type(a if not isinstance(a, Mapping) else b).__name__,
                          "two mappings of parameter values by TOML key")
    parts = [_text(k, a.get(k)) for k in _keys([a, b]) if not _same(a.get(k), b.get(k))]
    return " / ".join(parts) or "same parameters"


def set_labels(rows: Sequence[Mapping]) -> list[str]:
    """For each of ``rows`` (History rows or parameter dicts), its values of the parameters
    that are not the same in all rows, as :func:`differing_params` writes them (two rows: exactly
    ``differing_params(a, b)`` and ``differing_params(b, a)``). One row, or rows that are all
    alike: ``"same parameters"``."""
    rows = list(rows)
    keys = [k for k in _keys(rows) if any(not _same(rows[0].get(k), r.get(k)) for r in rows[1:])]
    return [" / ".join(_text(k, r.get(k)) for k in keys) or "same parameters" for r in rows]


def set_values(params: TlacParams, mode: str) -> dict:
    """The parameter dict of a stored set: its TOML values and its threshold mode."""
    return {**to_dict(params), "thresholds": mode}


def stored_sets(svc) -> dict[str, dict]:
    """Setup digest -> :func:`set_values` of every closed-loop set of the case set stored on
    this baseline, oldest first: History's sets without their reports (which take seconds)."""
    out = {}
    for digest, params in svc._stored_tlac_params().items():
        mode = svc.mode_of_setup(digest, params)
        if mode is not None:
            out[digest] = set_values(params, mode)
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class ComparedSet:
    """One stored closed-loop set of the comparison."""

    role: str  #: "A" or "B"
    digest: str  #: the setup digest: the set's one name
    values: dict  #: :func:`set_values`
    differs: str  #: what differs from the other set (:func:`differing_params`)
    closed: Any  #: app.services.ClosedLoop (baseline and TLAC RunData)
    curves: Mapping[str, Any]  #: channel -> ExceedanceCurve of the TLAC runs
    changes: Any  #: pd.DataFrame of analysis.exceedance.compare at COMPARE_PROBABILITY
    energy: Any  #: app.services.EnergyView (EnergyLoss, AEPLoss, events)
    dels: Any  #: analysis.fatigue.FatigueChange (lifetime DELs baseline and TLAC, change [%])

    @property
    def name(self) -> str:
        """The legend name: role, the set's one name and what differs."""
        return f"{self.role} · setup {self.digest} ({self.differs})"


@dataclasses.dataclass(frozen=True, eq=False)
class Comparison:
    baseline: Any  #: the baseline RunData
    baseline_curves: Mapping[str, Any]  #: channel -> ExceedanceCurve of the baseline
    sets: tuple[ComparedSet, ComparedSet]


def _stored(svc, digest, role: str):
    if not isinstance(digest, str) or not digest:
        raise ConfigError(role, digest, "a stored closed-loop parameter set (pick one)")
    params = svc.params_of_setup(digest)
    mode = svc.mode_of_setup(digest, params) if params is not None else None
    if params is None or mode is None:
        raise ConfigError(role, digest, "a setup with stored closed-loop runs of all cases of this case set")
    cl = svc.closed_loop(params, mode)
    if cl is None:
        raise ConfigError(role, digest, "a setup with stored closed-loop runs of all cases of this case set")
    return params, mode, cl


def _dels(svc, cl):
    turbine_class = svc.case_set.turbine_class
    return _DELS.get((id(svc), cl.setup_digest, turbine_class),
                     lambda: del_change(cl.baseline, cl.tlac, turbine_class, n_boot=0))


def compare_sets(svc, a: str | None, b: str | None) -> Comparison:
    """Sets ``a`` and ``b`` (setup digests of stored closed-loop runs) with their exceedance
    curves, load change at :data:`COMPARE_PROBABILITY`, energy loss and DELs, and the baseline's
    curves. ConfigError names the pick that is not a stored set, or B equal to A."""
    stored = [(role, d, *_stored(svc, d, role)) for role, d in (("A", a), ("B", b))]
    if a == b:
        raise ConfigError("B", b, "a set other than A")
    values = {role: set_values(params, mode) for role, _, params, mode, _ in stored}
    sets = []
    base_curves = None
    for role, digest, params, mode, cl in stored:
        other = values["B" if role == "A" else "A"]
        ev = svc.exceedance(params, (COMPARE_PROBABILITY,), mode)
        base_curves = ev.baseline
        sets.append(ComparedSet(role, digest, values[role], differing_params(values[role], other), cl, ev.tlac,
                                ev.compare, svc.energy(params, mode), _dels(svc, cl)))
    return Comparison(stored[0][4].baseline, base_curves, tuple(sets))
