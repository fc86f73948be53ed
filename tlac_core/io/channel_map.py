"""Channel maps: a tool's channel names and units -> tlac's channels (SI units, tlac signs).

A map is a TOML file (presets in tlac_core/io/presets/)::

    tool = "openfast"                      # what files it is meant for (informative)
    description = "..."
    [channels.blade_root_moop_1]           # the tlac channel it makes
    source = "RootMyc1"                    # the file's channel; a list = alternatives, first present wins
    unit = "kN-m"                          # the source's unit (checked against the file's, if it states one)
    sign = 1                               # +1 / -1, applied after the unit conversion
    description = "blade 1 root"           # optional regex the source's description must match
    combine = "mean"                       # optional: mean of ALL the listed sources (each required)
    wrap = true                            # optional: wrap an angle to [0, 2 pi)
    optional = true                        # optional: skip quietly when the file lacks it

A required channel the file lacks, or a name + description that matches more than one channel,
is a ConfigError naming the tlac channel and the source.
"""

from __future__ import annotations

import hashlib
import math
import re
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from tlac_core.schema import ConfigError
from tlac_core.turbine.sensors import BLADE_CHANNELS, CHANNELS

from .timeseries import TimeSeries

__all__ = ["ChannelMap", "MapEntry", "apply_map", "load_channel_map", "preset_for", "PRESETS", "to_si"]

#: Packaged presets by name.
PRESETS = {"openfast": "openfast_elastodyn.toml", "dtu10mw-hawc2": "dtu10mw_hawc2.toml"}

_PI = math.pi
#: Source unit (normalised: lower case, no blanks, '-' and '.' removed) -> (SI unit, factor).
_UNITS = {
    "nm": ("N m", 1.0), "knm": ("N m", 1e3), "mnm": ("N m", 1e6),
    "n": ("N", 1.0), "kn": ("N", 1e3), "mn": ("N", 1e6),
    "w": ("W", 1.0), "kw": ("W", 1e3), "mw": ("W", 1e6),
    "rad": ("rad", 1.0), "deg": ("rad", _PI / 180.0),
    "rad/s": ("rad/s", 1.0), "deg/s": ("rad/s", _PI / 180.0), "rpm": ("rad/s", _PI / 30.0),
    "m/s": ("m/s", 1.0), "m": ("m", 1.0), "s": ("s", 1.0), "": ("-", 1.0),
}
_UNKNOWN_UNITS = ("", "-")  # a file that states no unit (HAWC2's DLL channels): the map's word counts
_ALLOWED_KEYS = {"source", "unit", "sign", "description", "combine", "wrap", "optional"}
_TARGET_RE = re.compile(r"[a-z][a-z0-9_]{0,63}")


def _norm_unit(u: str) -> str:
    return re.sub(r"[\s\-.·*]", "", u.strip().lower())


def to_si(unit: str, field: str = "unit") -> tuple[str, float]:
    """(SI unit, factor) of a source unit such as 'kN-m', 'rpm', 'deg'; ConfigError if unknown."""
    key = _norm_unit(unit)
    if key not in _UNITS:
        raise ConfigError(field, unit, "one of kN-m, N-m, MN-m, kN, N, kW, W, MW, deg, rad, rpm, rad/s, "
                          "deg/s, m/s, m, s or '-'")
    return _UNITS[key]


def _target_channel(name: str) -> tuple[str, str]:
    """(unit, description) of a tlac channel name, '' description when tlac defines none."""
    if name in CHANNELS:
        return CHANNELS[name]
    base, _, idx = name.rpartition("_")
    if base in BLADE_CHANNELS and idx in ("1", "2", "3"):
        return BLADE_CHANNELS[base]
    return "", ""


@dataclass(frozen=True)
class MapEntry:
    """How tlac channel ``target`` is made from the file's ``sources`` (SI after ``factor``, then ``sign``)."""

    target: str
    sources: tuple[str, ...]
    unit: str
    sign: float
    description: str | None = None
    combine: str | None = None
    wrap: bool = False
    optional: bool = False


@dataclass(frozen=True)
class ChannelMap:
    """A parsed channel map; ``digest`` is the sha256 of its text (part of an import's key)."""

    name: str
    tool: str
    entries: tuple[MapEntry, ...]
    digest: str


def _entry(target: str, spec, where: str) -> MapEntry:
    f = f"{where}: channels.{target}"
    if not _TARGET_RE.fullmatch(target):
        raise ConfigError(f, target, "a tlac channel name (lower case letters, digits, '_')")
    if not isinstance(spec, dict):
        raise ConfigError(f, spec, "a table with source and unit")
    extra = set(spec) - _ALLOWED_KEYS
    if extra:
        raise ConfigError(f"{f}.{sorted(extra)[0]}", spec[sorted(extra)[0]], "keys " + ", ".join(sorted(_ALLOWED_KEYS)))
    src = spec.get("source")
    sources = (src,) if isinstance(src, str) else tuple(src) if isinstance(src, list) else ()
    if not sources or not all(isinstance(s, str) and s for s in sources):
        raise ConfigError(f"{f}.source", src, "a channel name or a list of names")
    unit = spec.get("unit")
    if not isinstance(unit, str):
        raise ConfigError(f"{f}.unit", unit, "the source's unit, e.g. 'kN-m'")
    si, _ = to_si(unit, f"{f}.unit")
    want, _ = _target_channel(target)
    if want and want != si:
        raise ConfigError(f"{f}.unit", unit, f"a unit that converts to tlac's {want}")
    sign = spec.get("sign", 1)
    if sign not in (1, -1) or isinstance(sign, bool):
        raise ConfigError(f"{f}.sign", sign, "1 or -1")
    desc = spec.get("description")
    if desc is not None:
        try:
            re.compile(desc)
        except (re.error, TypeError):
            raise ConfigError(f"{f}.description", desc, "a regular expression") from None
    combine = spec.get("combine")
    if combine not in (None, "mean"):
        raise ConfigError(f"{f}.combine", combine, "'mean'")
    for key in ("wrap", "optional"):
        if not isinstance(spec.get(key, False), bool):
            raise ConfigError(f"{f}.{key}", spec[key], "true or false")
    return MapEntry(target, sources, unit, float(sign), desc, combine, bool(spec.get("wrap", False)),
                    bool(spec.get("optional", False)))


def parse_channel_map(text: str, name: str) -> ChannelMap:
    """A ChannelMap from TOML text (``name`` is used in error messages)."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(name, str(exc)[:60], "a TOML channel map") from None
    chans = doc.get("channels")
    if not isinstance(chans, dict) or not chans:
        raise ConfigError(f"{name}: channels", chans, "a [channels.<tlac name>] table per channel")
    entries = tuple(_entry(t, s, name) for t, s in chans.items())
    return ChannelMap(name, str(doc.get("tool", "")), entries, hashlib.sha256(text.encode()).hexdigest())


def load_channel_map(ref: str | Path) -> ChannelMap:
    """A preset by name (``openfast``, ``dtu10mw-hawc2``) or a TOML file by path."""
    ref = str(ref)
    if ref in PRESETS:
        text = resources.files("tlac_core.io").joinpath("presets", PRESETS[ref]).read_text(encoding="utf-8")
        return parse_channel_map(text, ref)
    p = Path(ref)
    if not p.is_file():
        raise ConfigError("--channel-map", ref, "a TOML file or a preset: " + ", ".join(PRESETS))
    return parse_channel_map(p.read_text(encoding="utf-8"), p.name)


def preset_for(fmt: str) -> str:
    """The preset name for a file format family ('openfast' or 'hawc2')."""
    return "openfast" if fmt.startswith("openfast") else "dtu10mw-hawc2"


def _find(ts: TimeSeries, e: MapEntry, source: str) -> list[int]:
    hits = [j for j, n in enumerate(ts.names) if n == source]
    if e.description is not None:
        rx = re.compile(e.description)
        hits = [j for j in hits if rx.search(" ".join(ts.descriptions[j].split()))]
    return hits


def _column(ts: TimeSeries, m: ChannelMap, e: MapEntry, j: int) -> np.ndarray:
    file_unit = ts.units[j]
    if file_unit not in _UNKNOWN_UNITS and to_si(file_unit, f"channel {ts.names[j]!r} unit") != to_si(e.unit):
        raise ConfigError(f"channel map {m.name}: {e.target}", f"{ts.names[j]} in {file_unit}",
                          f"a source in {e.unit} (the map's unit) or one that converts alike")
    return ts.data[:, j] * to_si(e.unit)[1]


def apply_map(ts: TimeSeries, m: ChannelMap) -> tuple[dict[str, np.ndarray], dict[str, tuple[str, str]], dict]:
    """The mapped channels of ``ts``: ``(arrays, units, provenance)``; units are (SI unit, description),
    provenance names each target's source channels (1-based column numbers) and sign."""
    arrays, units, prov = {}, {}, {}
    for e in m.entries:
        found = {s: _find(ts, e, s) for s in e.sources}
        where = f" with description ~ {e.description!r}" if e.description else ""
        for s, hits in found.items():
            if len(hits) > 1:
                raise ConfigError(f"channel map {m.name}: {e.target}", s,
                                  f"one channel of that name{where} (the file has {len(hits)}: columns "
                                  f"{', '.join(str(h + 1) for h in hits[:6])}); add or tighten 'description'")
        if e.combine == "mean":
            missing = [s for s, h in found.items() if not h]
            if missing and e.optional:
                continue
            if missing:
                raise ConfigError(f"channel map {m.name}: {e.target}", missing[0], f"a channel of the file{where}")
            cols = [found[s][0] for s in e.sources]
            value = np.mean([_column(ts, m, e, j) for j in cols], axis=0)
        else:
            present = [s for s in e.sources if found[s]]
            if not present:
                if e.optional:
                    continue
                raise ConfigError(f"channel map {m.name}: {e.target}", " | ".join(e.sources),
                                  f"a channel of the file{where} (it has {ts.n_channels}, e.g. "
                                  f"{', '.join(ts.names[:4])})")
            cols = [found[present[0]][0]]
            value = _column(ts, m, e, cols[0])
        value = e.sign * value
        if e.wrap:
            value = np.mod(value, 2 * math.pi)
        si = to_si(e.unit)[0]
        desc = _target_channel(e.target)[1] or f"{e.target} from {', '.join(ts.names[j] for j in cols)}"
        arrays[e.target] = value
        units[e.target] = (si, desc)
        prov[e.target] = {"sources": [ts.names[j] for j in cols], "columns": [j + 1 for j in cols],
                          "source_unit": e.unit, "sign": int(e.sign), "combine": e.combine}
    return arrays, units, prov
