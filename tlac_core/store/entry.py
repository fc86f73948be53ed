"""A stored entry and the parsing/verification of its ``meta.json``."""

from __future__ import annotations

import dataclasses
import json
import re
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np

from tlac_core.schema import ConfigError

from .errors import CorruptEntry
from .keys import FORMAT_VERSION, key_for

__all__ = ["Entry", "parse_record", "row_of", "PAYLOAD_NAME", "META_NAME"]

PAYLOAD_NAME = "data.npz"
META_NAME = "meta.json"
_HEX64 = re.compile(r"[0-9a-f]{64}")


@dataclasses.dataclass(frozen=True, eq=False)
class Entry:
    """One verified result: named read-only arrays plus the metadata written with them.

    ``meta`` is what the caller passed (units, signs, parameters, versions); ``summary`` the
    caller's small manifest summary; ``spec`` the spec the key was computed from (or None);
    ``record`` the whole ``meta.json`` (adds store_format, key, created_utc, payload size/sha256,
    array dtypes and shapes).
    """

    key: str
    arrays: Mapping[str, np.ndarray]
    meta: dict[str, Any]
    summary: dict[str, Any]
    spec: dict[str, Any] | None
    created_utc: str
    record: dict[str, Any]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]

    def __contains__(self, name: object) -> bool:
        return name in self.arrays

    def __iter__(self) -> Iterator[str]:
        return iter(self.arrays)

    @property
    def names(self) -> list[str]:
        """Array names, sorted."""
        return sorted(self.arrays)

    @property
    def size(self) -> int:
        """Payload size in bytes."""
        return int(self.record["payload"]["size"])


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not valid JSON")


def parse_record(data: bytes, key: str) -> dict[str, Any]:
    """The ``meta.json`` of entry ``key`` as a dict, or :class:`CorruptEntry` with the reason."""
    if not data:
        raise CorruptEntry("meta.json is empty (0 bytes)")
    try:
        rec = json.loads(data.decode("utf-8"), parse_constant=_reject_constant)
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise CorruptEntry(f"meta.json is not valid JSON: {exc}") from None
    if not isinstance(rec, dict):
        raise CorruptEntry("meta.json is not a JSON object")
    fmt = rec.get("store_format")
    if type(fmt) is not int or fmt != FORMAT_VERSION:
        raise CorruptEntry(f"meta.json store_format is {fmt!r}, expected {FORMAT_VERSION}")
    if rec.get("key") != key:
        shown = str(rec.get("key"))[:80]
        raise CorruptEntry(f"meta.json names key {shown!r}, not the key it is stored under")
    pay = rec.get("payload")
    if (
        not isinstance(pay, dict)
        or pay.get("file") != PAYLOAD_NAME
        or type(pay.get("size")) is not int
        or pay["size"] < 0
        or not isinstance(pay.get("sha256"), str)
        or not _HEX64.fullmatch(pay["sha256"])
    ):
        raise CorruptEntry("meta.json payload description (file, size, sha256) is missing or invalid")
    arrays = rec.get("arrays")
    if not isinstance(arrays, dict) or not arrays or not all(isinstance(v, dict) for v in arrays.values()):
        raise CorruptEntry("meta.json arrays description is missing or invalid")
    for field, kind in (("created_utc", str), ("meta", dict), ("summary", dict)):
        if not isinstance(rec.get(field), kind):
            raise CorruptEntry(f"meta.json {field} is missing or not a {kind.__name__}")
    spec = rec.get("spec")
    if spec is not None:
        if not isinstance(spec, dict):
            raise CorruptEntry("meta.json spec is not an object")
        try:
            if key_for(spec) != key:
                raise CorruptEntry("meta.json spec does not hash to the entry's key")
        except ConfigError as exc:
            raise CorruptEntry(f"meta.json spec is not hashable: {exc}") from None
    return rec


def row_of(rec: Mapping[str, Any]) -> dict[str, Any]:
    """The manifest row of an entry record."""
    return {"created_utc": rec["created_utc"], "size": rec["payload"]["size"], "summary": rec["summary"]}
