"""The TLAC parameter set as the control panel sees it: one control per TlacParams field (from
its metadata), tlac_core's validation with one message per offending field, the TOML file in
and out, and the decoding of an uploaded file (size-limited; never executed or unpickled)."""

from __future__ import annotations

import base64
import binascii
import dataclasses
import hashlib
import tomllib
from collections.abc import Mapping
from typing import Any

from tlac_core.control.tlac import PRESETS, TlacParams, preset, preset_of
from tlac_core.schema import ConfigError, canonical_json, dump_toml, field_specs, from_dict, load_toml, to_dict

__all__ = ["PANEL_ORDER", "ParamField", "ParamCheck", "param_fields", "default_values", "values_of", "check_params",
           "params_digest", "params_toml", "params_from_toml", "decode_upload", "params_key", "preset_names",
           "preset_values", "preset_name", "friendly"]

#: Order of the parameters in the control panel (every TlacParams field appears once).
PANEL_ORDER = ("quantile", "population", "statistics", "p_lim", "ub_mode", "ub_factor", "ub_mean", "ub_std",
               "t_bs", "t_bl", "cutoff", "u_lb", "u_ub", "strategy", "rate_limit", "long_buffer",
               "long_hysteresis", "long_pitch_gain")


@dataclasses.dataclass(frozen=True)
class ParamField:
    """One control of the panel, from the TlacParams field metadata (field_specs)."""

    name: str
    kind: str  #: "float", "choice" or "bool"
    unit: str  #: SI unit ("" for dimensionless)
    help: str
    default: Any
    lo: float | None = None
    hi: float | None = None
    choices: tuple = ()
    optional: bool = False  #: None means "automatic" (the cut-off)
    allowed: str = ""  #: human-readable allowed values

    @property
    def range_text(self) -> str:
        if self.kind != "float":
            return ""
        unit = f" {self.unit}" if self.unit else ""
        return f"{self.lo:g}–{self.hi:g}{unit}"


def param_fields() -> list[ParamField]:
    """The panel's controls in :data:`PANEL_ORDER`."""
    specs, defaults = field_specs(TlacParams), TlacParams()
    out = []
    for name in PANEL_ORDER:
        s = specs[name]
        kind = "choice" if s.choices is not None else ("bool" if s.kind is bool else "float")
        out.append(ParamField(name=name, kind=kind, unit="" if s.unit in ("-", "") else s.unit, help=s.help,
                              default=getattr(defaults, name), lo=s.lo, hi=s.hi, choices=s.choices or (),
                              optional=s.optional, allowed=s.allowed()))
    missing = set(specs) - set(PANEL_ORDER)
    if missing:  # a new TlacParams field must get a place in the panel
        raise RuntimeError(f"TlacParams fields without a control: {sorted(missing)}")
    return out


@dataclasses.dataclass(frozen=True)
class ParamCheck:
    """The outcome of checking the panel's values: ``params`` when valid, else ``errors`` by
    field name (the ConfigError text)."""

    params: TlacParams | None
    errors: dict[str, str]

    @property
    def ok(self) -> bool:
        return self.params is not None


def preset_names() -> tuple[str, ...]:
    """The named parameter sets of tlac_core (the panel's preset selector)."""
    return tuple(PRESETS)


def preset_values(name: str) -> dict[str, Any]:
    """The panel's values of preset ``name`` (ConfigError for an unknown name)."""
    return values_of(preset(name))


def preset_name(params: TlacParams | None) -> str | None:
    """The preset ``params`` equals, or None (a custom set)."""
    return None if params is None else preset_of(params)


def default_values() -> dict[str, Any]:
    """The panel values of the default parameter set."""
    return values_of(TlacParams())


def values_of(params: TlacParams) -> dict[str, Any]:
    """Panel values (field name -> value; the automatic cut-off as None) of ``params``."""
    return {name: getattr(params, name) for name in PANEL_ORDER}


def friendly(err: ConfigError) -> str:
    """A ConfigError as the panel says it: the field, the value refused, what is accepted."""
    shown = f"{err.value:g}" if isinstance(err.value, float) else repr(err.value)
    return f"{err.field}: {shown} is not accepted; allowed: {err.allowed}"


def check_params(values: Mapping[str, Any]) -> ParamCheck:
    """Build TlacParams from the panel's values, collecting one error per offending field.

    Every value goes through tlac_core's validation (from_dict -> TlacParams); a field found bad
    is reset to its default and the rest checked again, so every bad field gets its message."""
    specs = field_specs(TlacParams)
    defaults = to_dict(TlacParams())
    errors: dict[str, str] = {}
    unknown = sorted(set(values) - set(PANEL_ORDER))
    if unknown:
        return ParamCheck(None, {unknown[0]: f"unknown parameter {unknown[0]!r}"})
    data = {}
    for k, v in values.items():
        if v is None or (isinstance(v, str) and not v.strip()):
            if not specs[k].optional:  # an empty or unparsable number box
                errors[k] = f"{k}: empty or not a number; allowed: {specs[k].allowed()}"
                if k in defaults:
                    data[k] = defaults[k]
            continue
        data[k] = v
    for _ in range(len(PANEL_ORDER) + 1):
        try:
            params = from_dict(TlacParams, data)
        except ConfigError as err:
            field = err.field.split(".")[0].split("[")[0]
            if field in errors or field not in PANEL_ORDER:
                errors.setdefault(field, friendly(err))
                break
            errors[field] = friendly(err)
            if field in defaults:
                data[field] = defaults[field]
            else:
                data.pop(field, None)
            continue
        return ParamCheck(None if errors else params, errors)
    return ParamCheck(None, errors)


def params_digest(params: TlacParams) -> str:
    """Short hash of a parameter set (names it in export file names)."""
    return hashlib.sha256(canonical_json(params).encode()).hexdigest()[:12]


def params_toml(params: TlacParams, set_name: str | None = None, about: str = "") -> str:
    """The parameter set as a TOML file (``tlac simulate --controller tlac --params FILE``);
    ``set_name`` (the app's name of the set: its setup digest) and ``about`` go into a comment."""
    name = f"# setup {set_name}{f' ({about})' if about else ''}\n" if set_name else ""
    return ("# TLAC parameters (tlac app); use with: tlac simulate --controller tlac --params FILE\n"
            + name + dump_toml(params))


def params_from_toml(text: str) -> TlacParams:
    """A parameter set from TOML text: TlacParams keys at the top level or in a [tlac] table.
    Parsed by tomllib through tlac_core's loader (never executed); raises ConfigError."""
    try:
        section = "tlac" if "tlac" in tomllib.loads(text) else None
    except tomllib.TOMLDecodeError as err:
        raise ConfigError("file", "(upload)", f"valid TOML ({err})") from None
    return load_toml(TlacParams, text, section=section)


def decode_upload(contents: str | None, max_bytes: int) -> str:
    """The text of a ``dcc.Upload`` data URL (``data:<type>;base64,<data>``), at most
    ``max_bytes`` bytes of UTF-8; raises ConfigError otherwise. The file name is never used."""
    if not contents or not isinstance(contents, str) or "," not in contents:
        raise ConfigError("file", "(empty)", "a TOML parameter file")
    head, _, data = contents.partition(",")
    if not head.startswith("data:") or not head.endswith(";base64"):
        raise ConfigError("file", head[:40], "a base64 data URL from the upload control")
    if len(data) > 4 * (max_bytes // 3 + 1) + 4:
        raise ConfigError("file", f"{len(data) * 3 // 4} bytes", f"at most {max_bytes} bytes")
    try:
        raw = base64.b64decode(data, validate=True)
    except (binascii.Error, ValueError):
        raise ConfigError("file", "(upload)", "base64 data") from None
    if len(raw) > max_bytes:
        raise ConfigError("file", f"{len(raw)} bytes", f"at most {max_bytes} bytes")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ConfigError("file", "(binary)", "a UTF-8 text (TOML) file") from None


def params_key(params: TlacParams) -> str:
    """Memo key of a parameter set (its canonical JSON)."""
    return canonical_json(params)
