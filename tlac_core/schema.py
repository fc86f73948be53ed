"""Declarative, validated parameter fields for frozen dataclasses, and their TOML form.

Every parameter set in tlac is a frozen dataclass deriving from :class:`Params` whose fields are
declared with :func:`param`. The declaration carries the SI unit, the allowed range or choices,
a one-line help text and, where engineers think in other units, the edge unit used in TOML files
and user interfaces (degrees, rpm). Validation runs on construction, so an invalid object cannot
exist; the same metadata drives TOML I/O, the CLI and the dashboard's control panel.

Values inside objects are SI. Edge units are applied only in :func:`to_dict` / :func:`from_dict`
(TOML keys get the unit as a suffix, e.g. ``direction_deg``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import tomli_w

__all__ = [
    "ConfigError",
    "Params",
    "param",
    "field_specs",
    "to_dict",
    "from_dict",
    "load_toml",
    "dump_toml",
    "canonical_json",
]

T = TypeVar("T", bound="Params")

EDGE_UNITS: dict[str, float] = {
    # edge unit -> factor that converts an edge value to SI
    "deg": math.pi / 180.0,
    "deg2": (math.pi / 180.0) ** 2,
    "rpm": 2.0 * math.pi / 60.0,
    "kW": 1.0e3,
    "MW": 1.0e6,
}


class ConfigError(ValueError):
    """Bad input. The message names the field, the offending value and what is allowed."""

    def __init__(self, field: str, value: Any, allowed: str):
        self.field, self.value, self.allowed = field, value, allowed
        shown = repr(value)
        if len(shown) > 80:
            shown = shown[:77] + "..."
        super().__init__(f"{field}: got {shown}; allowed: {allowed}")

    def __reduce__(self):  # a pool's worker raises it in the parent (a subclass may take other arguments)
        return _rebuilt_config_error, (type(self), self.field, self.value, self.allowed)


def _rebuilt_config_error(cls: type[ConfigError], field: str, value: Any, allowed: str) -> ConfigError:
    err = cls.__new__(cls)
    ConfigError.__init__(err, field, value, allowed)
    return err


@dataclasses.dataclass(frozen=True)
class FieldSpec:
    """What a field accepts. ``unit`` is the SI unit; ``edge`` the unit shown to users."""

    name: str
    kind: type
    unit: str
    help: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple | None = None
    edge: str | None = None
    optional: bool = False
    elem: type | None = None  # element type of a tuple of Params tables

    @property
    def factor(self) -> float:
        return EDGE_UNITS[self.edge] if self.edge else 1.0

    @property
    def key(self) -> str:
        """The key in TOML files and forms."""
        return f"{self.name}_{self.edge}" if self.edge else self.name

    def allowed(self, edge: bool = False) -> str:
        """Human-readable allowed values, in edge units when ``edge``."""
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        f = self.factor if edge else 1.0
        unit = (self.edge if edge and self.edge else self.unit) or ""
        unit = "" if unit in ("-", "") else f" {unit}"
        kind = {int: "an integer", bool: "true or false", str: "a string"}.get(self.kind, "a number")
        fmt = (lambda v: str(int(v))) if self.kind is int else _fmt
        parts = []
        if self.lo is not None:
            parts.append(f"{'>' if self.lo_open else '>='} {fmt(self.lo / f)}{unit}")
        if self.hi is not None:
            parts.append(f"{'<' if self.hi_open else '<='} {fmt(self.hi / f)}{unit}")
        text = kind + (" " + " and ".join(parts) if parts else "")
        return text + (" or omitted" if self.optional else "")


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def param(
    default: Any = dataclasses.MISSING,
    *,
    unit: str = "-",
    help: str,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    choices: typing.Iterable | None = None,
    edge: str | None = None,
) -> Any:
    """Declare a validated dataclass field. Ranges are in SI units (``unit``)."""
    if edge is not None and edge not in EDGE_UNITS:
        raise ValueError(f"unknown edge unit {edge!r}")
    meta = {
        "tlac": dict(
            unit=unit,
            help=help,
            lo=lo,
            hi=hi,
            lo_open=lo_open,
            hi_open=hi_open,
            choices=None if choices is None else tuple(choices),
            edge=edge,
        )
    }
    if isinstance(default, (list, dict, set)):
        raise TypeError("mutable defaults are not allowed; use a tuple")
    return dataclasses.field(default=default, metadata=meta)


def _resolve_kind(annotation: Any) -> tuple[type, bool, type | None]:
    """Map a field annotation to (base type, optional, element type of a tuple of tables)."""
    args = typing.get_args(annotation)
    if type(None) in args:
        rest = [a for a in args if a is not type(None)]
        kind, _, elem = _resolve_kind(rest[0])
        return kind, True, elem
    if typing.get_origin(annotation) is tuple:
        elem = args[0] if args and isinstance(args[0], type) and issubclass(args[0], Params) else None
        return tuple, False, elem
    return annotation, False, None


def field_specs(cls_or_obj: Any) -> dict[str, FieldSpec]:
    """The :class:`FieldSpec` of every declared field of a Params class, by field name."""
    cls = cls_or_obj if isinstance(cls_or_obj, type) else type(cls_or_obj)
    cached = cls.__dict__.get("_tlac_specs")
    if cached is not None:
        return cached
    hints = typing.get_type_hints(cls)
    specs = {}
    for f in dataclasses.fields(cls):
        meta = f.metadata.get("tlac")
        kind, optional, elem = _resolve_kind(hints[f.name])
        if meta is None:
            if not (isinstance(kind, type) and issubclass(kind, Params)):
                raise TypeError(f"{cls.__name__}.{f.name} must be declared with param()")
            meta = dict(unit="-", help=kind.__doc__.splitlines()[0] if kind.__doc__ else "")
        specs[f.name] = FieldSpec(name=f.name, kind=kind, optional=optional, elem=elem, **meta)
    cls._tlac_specs = specs
    return specs


def _check_value(spec: FieldSpec, value: Any, path: str) -> Any:
    """Validate and normalise one value (SI). Returns the value to store."""
    if value is None:
        if spec.optional:
            return None
        raise ConfigError(path, value, spec.allowed())
    kind = spec.kind
    if isinstance(kind, type) and issubclass(kind, Params):
        if not isinstance(value, kind):
            raise ConfigError(path, value, f"a {kind.__name__}")
        return value
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(path, value, spec.allowed())
        return value
    if kind is str:
        if not isinstance(value, str):
            raise ConfigError(path, value, spec.allowed())
    elif kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and math.isfinite(value) and value.is_integer():
                value = int(value)
            else:
                raise ConfigError(path, value, spec.allowed())
    elif kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(path, value, spec.allowed())
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(path, value, spec.allowed() + " (finite)")
    elif kind is tuple:
        if not isinstance(value, (tuple, list)):
            raise ConfigError(path, value, "a list")
        value = tuple(value)
        for i, v in enumerate(value):
            if spec.elem is not None:
                if not isinstance(v, spec.elem):
                    raise ConfigError(f"{path}[{i}]", v, f"a {spec.elem.__name__}")
            else:
                _check_scalar_in_range(spec, v, f"{path}[{i}]")
        return value
    if spec.choices is not None and value not in spec.choices:
        raise ConfigError(path, value, spec.allowed())
    if kind in (int, float):
        _check_scalar_in_range(spec, value, path)
    return value


def _check_scalar_in_range(spec: FieldSpec, v: Any, path: str) -> None:
    if spec.choices is not None:
        if v not in spec.choices:
            raise ConfigError(path, v, spec.allowed())
        return
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ConfigError(path, v, spec.allowed())
    bad_lo = spec.lo is not None and (v <= spec.lo if spec.lo_open else v < spec.lo)
    bad_hi = spec.hi is not None and (v >= spec.hi if spec.hi_open else v > spec.hi)
    if bad_lo or bad_hi:
        raise ConfigError(path, v, spec.allowed())


class Params:
    """Base of every frozen parameter dataclass: validates all fields on construction.

    Subclasses may override :meth:`_check` for rules that involve several fields; it must
    raise :class:`ConfigError` naming the field to change.
    """

    _field_path: ClassVar[str] = ""

    def __post_init__(self) -> None:
        for name, spec in field_specs(self).items():
            value = _check_value(spec, getattr(self, name), name)
            object.__setattr__(self, name, value)
        self._check()

    def _check(self) -> None:
        """Cross-field rules (override)."""

    def replace(self: T, **changes: Any) -> T:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


def to_dict(obj: Params, *, edge: bool = True) -> dict[str, Any]:
    """Nested plain dict; with ``edge`` keys and values use edge units (TOML form)."""
    out: dict[str, Any] = {}
    for name, spec in field_specs(obj).items():
        value = getattr(obj, name)
        if isinstance(value, Params):
            out[name] = to_dict(value, edge=edge)
            continue
        if spec.elem is not None:
            out[name] = [to_dict(v, edge=edge) for v in value]
            continue
        if value is None:
            continue  # TOML has no null: an omitted optional means "default/auto"
        key = spec.key if edge else name
        if edge and spec.edge:
            f = spec.factor
            value = tuple(v / f for v in value) if isinstance(value, tuple) else value / f
        out[key] = list(value) if isinstance(value, tuple) else value
    return out


def from_dict(cls: type[T], data: Mapping[str, Any], *, edge: bool = True, path: str = "") -> T:
    """Build ``cls`` from a (TOML-form when ``edge``) mapping; unknown keys are rejected."""
    if not isinstance(data, Mapping):
        raise ConfigError(path or cls.__name__, data, "a table of keys")
    specs = field_specs(cls)
    by_key = {(s.key if edge else s.name): s for s in specs.values()}
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        where = f"{path}.{key}" if path else str(key)
        spec = by_key.get(key)
        if spec is None:
            raise ConfigError(where, value, "known keys are " + ", ".join(sorted(by_key)))
        if isinstance(spec.kind, type) and issubclass(spec.kind, Params):
            kwargs[spec.name] = from_dict(spec.kind, value, edge=edge, path=where)
            continue
        if spec.elem is not None:
            if not isinstance(value, list):
                raise ConfigError(where, value, f"a list of {spec.elem.__name__} tables")
            kwargs[spec.name] = tuple(
                from_dict(spec.elem, v, edge=edge, path=f"{where}[{i}]") for i, v in enumerate(value)
            )
            continue
        if edge and spec.edge:
            if isinstance(value, list):
                value = [_edge_to_si(spec, v, f"{where}[{i}]") for i, v in enumerate(value)]
            else:
                value = _edge_to_si(spec, value, where)
        if isinstance(value, list):
            value = tuple(value)
        kwargs[spec.name] = value
    for f in dataclasses.fields(cls):
        if f.name not in kwargs and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            spec = specs[f.name]
            where = f"{path}.{spec.key if edge else spec.name}" if path else (spec.key if edge else spec.name)
            nested = isinstance(spec.kind, type) and issubclass(spec.kind, Params)
            raise ConfigError(where, "missing", f"a [{where}] table" if nested else f"a value: {spec.allowed(edge)}")
    try:
        return cls(**kwargs)
    except ConfigError as err:
        # re-raise with the path and the edge-unit wording the user typed
        spec = specs.get(err.field.split("[")[0].split(".")[0])
        field = f"{path}.{err.field}" if path else err.field
        if spec is not None and edge and spec.edge:
            field = field.replace(spec.name, spec.key, 1)
            value = err.value / spec.factor if isinstance(err.value, (int, float)) else err.value
            raise ConfigError(field, value, spec.allowed(edge=True)) from None
        raise ConfigError(field, err.value, err.allowed) from None
    except TypeError as err:  # a required field is missing
        raise ConfigError(path or cls.__name__, dict(data), f"all required keys ({err})") from None


def _edge_to_si(spec: FieldSpec, value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(where, value, spec.allowed(edge=True))
    return value * spec.factor


def load_toml(cls: type[T], source: str | Path, *, section: str | None = None) -> T:
    """Read ``cls`` from a TOML file path or TOML text (optionally one table of it)."""
    text = Path(source).read_text(encoding="utf-8") if isinstance(source, Path) else source
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError("toml", str(source)[:60], f"valid TOML ({err})") from None
    if section is not None:
        if section not in data:
            raise ConfigError(section, None, f"a [{section}] table")
        data = data[section]
    return from_dict(cls, data, path=section or "")


def dump_toml(obj: Params, *, section: str | None = None) -> str:
    """The TOML text of ``obj`` (edge units), optionally as one table."""
    data = to_dict(obj)
    return tomli_w.dumps({section: data} if section else data)


def canonical_json(obj: Any) -> str:
    """Canonical JSON (SI values, sorted keys, shortest float repr) for content hashes, of Params,
    a mapping, a list or a JSON scalar."""
    data = to_dict(obj, edge=False) if isinstance(obj, Params) else obj
    return json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
