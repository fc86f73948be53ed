"""Content keys: the sha256 of a spec's canonical JSON plus the store format version.

A spec is a mapping the caller builds from everything that determines a result (case, turbine,
controller parameters, model version, hashes of input files). Keys are validated against
``^[0-9a-f]{64}$`` before any path is built from them.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from tlac_core.schema import ConfigError, Params, canonical_json, to_dict

__all__ = ["FORMAT_VERSION", "key_for", "keys_varying", "validate_key", "is_key", "to_jsonable"]

FORMAT_VERSION = 1
"""Store format version: written to ``<root>/FORMAT`` and mixed into every key."""

_KEY_RE = re.compile(r"[0-9a-f]{64}")


def is_key(key: object) -> bool:
    """True when ``key`` is a well-formed store key (64 lowercase hex characters)."""
    return isinstance(key, str) and _KEY_RE.fullmatch(key) is not None


def validate_key(key: object) -> str:
    """Return ``key`` if well formed, else raise :class:`ConfigError` (no filesystem access)."""
    if not is_key(key):
        raise ConfigError("key", key, "64 lowercase hexadecimal characters (a sha256 digest)")
    return key  # type: ignore[return-value]


_EXACT = 2.0**53


def to_jsonable(value: Any, where: str = "spec", *, by_value: bool = False) -> Any:
    """Plain JSON types from ``value``: Params -> SI dict, tuples -> lists, numpy scalars -> Python.

    With ``by_value`` an integral float (|x| < 2**53) becomes an int, so numbers that compare
    equal in Python (``1 == 1.0``, ``-0.0 == 0``) give the same JSON. Raises
    :class:`ConfigError` for NaN/inf, non-string mapping keys and anything JSON cannot hold,
    naming the value's place in ``where`` (e.g. ``spec.case.seeds[2]``).
    """
    try:
        return _plain(value, by_value)
    except _Unfit as exc:
        raise ConfigError(where + "".join(reversed(exc.path)), exc.value, exc.allowed) from None


class _Unfit(Exception):
    """A value JSON cannot hold; ``path`` gathers its place (innermost first) on the way out, so
    that the plain walk builds no path strings (a key of a setup walks some 450 values)."""

    def __init__(self, value: Any, allowed: str, path: str = ""):
        super().__init__(allowed)
        self.value, self.allowed, self.path = value, allowed, [path] if path else []


def _plain(value: Any, by_value: bool) -> Any:
    t = type(value)
    if t is float:
        if not math.isfinite(value):
            raise _Unfit(value, "a finite number (JSON has no NaN or infinity)")
        return int(value) if by_value and value.is_integer() and abs(value) < _EXACT else value
    if t is str or t is int or t is bool or value is None:
        return value
    if t is dict or (t is not list and t is not tuple and isinstance(value, Mapping)):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise _Unfit(k, "string keys only", f".{k!r}")
            try:
                out[k] = _plain(v, by_value)
            except _Unfit as exc:
                exc.path.append(f".{k}")
                raise
        return out
    if t is list or t is tuple or isinstance(value, (list, tuple)):
        out_list = []
        for i, v in enumerate(value):
            try:
                out_list.append(_plain(v, by_value))
            except _Unfit as exc:
                exc.path.append(f"[{i}]")
                raise
        return out_list
    # the rarer kinds: Params, numpy scalars, subclasses of the JSON scalars
    if isinstance(value, Params):
        return _plain(to_dict(value, edge=False), by_value)
    if isinstance(value, np.generic) and not isinstance(value, (np.void, np.object_)):
        return _plain(value.item(), by_value)
    if isinstance(value, (bool, str)):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return _plain(float(value), by_value)
    raise _Unfit(value, "JSON values (numbers, strings, booleans, null, lists, tables)")


def key_for(spec: Mapping[str, Any], *, format_version: int = FORMAT_VERSION) -> str:
    """sha256 hex of the canonical JSON of ``{"store_format": format_version, "spec": spec}``.

    Canonical JSON: sorted keys, no whitespace, shortest round-trip float repr, no NaN/inf
    (:func:`tlac_core.schema.canonical_json`). Key order in ``spec`` does not matter, and numbers
    are hashed by value: ``{"a": 1.0}`` and ``{"a": 1}`` give one key (they compare equal in
    Python too), booleans stay distinct from numbers. Params objects inside ``spec`` are hashed by
    their SI dict; tuples as lists; numpy scalars as Python numbers.
    """
    if not isinstance(spec, Mapping):
        raise ConfigError("spec", spec, "a mapping (dict) of the inputs that determine the result")
    doc = {"store_format": int(format_version), "spec": to_jsonable(spec, by_value=True)}
    return hashlib.sha256(canonical_json(doc).encode("utf-8")).hexdigest()


def keys_varying(spec: Mapping[str, Any], field: str, values: Sequence[Any], *,
                 format_version: int = FORMAT_VERSION) -> list[str]:
    """``[key_for({**spec, field: v}) for v in values]``, with the rest of ``spec`` encoded once.

    The keys of a case set: one setup (a descriptor of some thousand numbers, ~1 ms to encode)
    and many cases. Canonical JSON is compositional (a mapping is its sorted ``"key":value``
    pairs, each value encoded on its own), so the shared fields' encodings are spliced around
    each value's: the same text, hence the same key, as :func:`key_for`.
    """
    if not isinstance(spec, Mapping):
        raise ConfigError("spec", spec, "a mapping (dict) of the inputs that determine the result")
    if not isinstance(field, str):
        raise ConfigError("field", field, "a string (a key of the spec)")
    fixed = to_jsonable({k: v for k, v in spec.items() if k != field}, by_value=True)
    encoded = {k: canonical_json(v) for k, v in fixed.items()}
    names = sorted([*encoded, field])
    pos = names.index(field)
    head = ",".join(f"{json.dumps(k)}:{encoded[k]}" for k in names[:pos])
    tail = ",".join(f"{json.dumps(k)}:{encoded[k]}" for k in names[pos + 1:])
    pre = '{"spec":{' + head + ("," if head else "") + json.dumps(field) + ":"
    post = ("," + tail if tail else "") + '},"store_format":' + str(int(format_version)) + "}"
    out = []
    for i, v in enumerate(values):
        text = canonical_json(to_jsonable(v, f"{field}[{i}]", by_value=True))
        out.append(hashlib.sha256((pre + text + post).encode("utf-8")).hexdigest())
    return out
