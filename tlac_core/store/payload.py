"""The payload file: named numeric arrays as an ``.npz`` (zip of ``.npy``), never pickled.

Written deterministically (sorted members, fixed zip timestamps), so equal arrays give equal
bytes and an equal sha256. Read member by member: the header is parsed by ``numpy.lib.format``
and its dtype and shape are checked against the entry's metadata (plain numbers only) before
the data is taken, as a read-only view of the member's bytes of exactly the size they give; an
object array or a pickle is refused and nothing is ever unpickled.
"""

from __future__ import annotations

import functools
import hashlib
import io
import re
import struct
import tokenize
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.lib import format as npformat

from tlac_core.schema import ConfigError

from .errors import CorruptEntry

__all__ = ["check_arrays", "encode_npz", "decode_npz", "describe_arrays", "Encoded", "encode_arrays", "encode_checked"]

_NAME_RE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]{0,127}")
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)
_HEADER_SLACK = 1 << 16  # .npy header bytes allowed on top of the data size
# What malformed bytes make zipfile / numpy.lib.format raise. Anything else (ImportError,
# MemoryError, ...) is a problem of this process, not of the entry, and is not "corruption".
_DATA_ERRORS = (ValueError, TypeError, KeyError, IndexError, EOFError, OSError, OverflowError,
                zipfile.BadZipFile, zlib.error, struct.error, NotImplementedError, RuntimeError,
                SyntaxError, tokenize.TokenError)  # the last two: numpy's parse of a damaged .npy header


def _dtype_ok(dtype: np.dtype) -> bool:
    if dtype.fields is not None or dtype.subdtype is not None:
        return False
    return (dtype.kind == "f" and dtype.itemsize in (4, 8)) or dtype.kind in "iub"


def check_arrays(arrays: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """Validate what a caller wants to store; returns ``{name: ndarray}`` in sorted name order.

    Allowed: float32/float64, signed/unsigned integers and bool, 1-D or 2-D. Raises ConfigError.
    """
    if not isinstance(arrays, Mapping) or not arrays:
        raise ConfigError("arrays", arrays, "a non-empty mapping of name -> numpy array")
    out: dict[str, np.ndarray] = {}
    for name in sorted(arrays):
        if not isinstance(name, str) or not _NAME_RE.fullmatch(name):
            raise ConfigError("arrays", name, "names of letters, digits, '_', '.', '-' (at most 128)")
        a = arrays[name]
        if not isinstance(a, np.ndarray):
            raise ConfigError(f"arrays[{name!r}]", type(a).__name__, "a numpy ndarray")
        if not _dtype_ok(a.dtype):
            raise ConfigError(f"arrays[{name!r}].dtype", str(a.dtype),
                              "float32, float64, an integer type or bool")
        if a.ndim not in (1, 2):
            raise ConfigError(f"arrays[{name!r}].ndim", a.ndim, "1 or 2")
        out[name] = a
    return out


def describe_arrays(arrays: Mapping[str, np.ndarray]) -> dict[str, dict[str, Any]]:
    """``{name: {"dtype": "<f8", "shape": [..]}}`` as recorded in meta.json."""
    return {n: {"dtype": a.dtype.str, "shape": list(a.shape)} for n, a in arrays.items()}


def encode_npz(arrays: Mapping[str, np.ndarray], *, compress: bool = True) -> bytes:
    """Deterministic .npz bytes for already-checked ``arrays`` (loadable by ``numpy.load``)."""
    buf = io.BytesIO()
    method = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    with zipfile.ZipFile(buf, "w", compression=method, allowZip64=True) as zf:
        for name in sorted(arrays):
            info = zipfile.ZipInfo(name + ".npy", date_time=_ZIP_TIME)
            info.compress_type = method
            info.external_attr = 0o600 << 16
            with zf.open(info, "w", force_zip64=True) as member:
                npformat.write_array(member, np.asanyarray(arrays[name]), allow_pickle=False)
    return buf.getvalue()


@dataclass(frozen=True, eq=False)
class Encoded:
    """Arrays encoded for a put (:func:`encode_arrays`): the payload bytes, their sha256, whether
    they are deflated, and each array's dtype and shape. ``Store.put`` takes one in place of the
    arrays, so the encoding can run where the arrays were made (a pool's worker) instead of in
    the process that writes the store."""

    data: bytes
    sha256: str
    compressed: bool
    arrays: dict[str, dict[str, Any]]  #: :func:`describe_arrays` of what ``data`` holds


def encode_arrays(arrays: Mapping[str, Any], compress: bool = False) -> Encoded:
    """``arrays`` checked (:func:`check_arrays`, ConfigError) and encoded as ``Store.put`` would."""
    return encode_checked(check_arrays(arrays), compress)


def encode_checked(arrays: dict[str, np.ndarray], compress: bool = False) -> Encoded:
    """:func:`encode_arrays` of arrays :func:`check_arrays` already returned."""
    data = encode_npz(arrays, compress=compress)
    return Encoded(data, hashlib.sha256(data).hexdigest(), bool(compress), describe_arrays(arrays))


@functools.lru_cache(maxsize=64)
def _parse_header(head: bytes) -> tuple[tuple[int, ...], bool, np.dtype]:
    """(shape, Fortran order, dtype) of a whole .npy header (magic to padding), by numpy's
    parser; once per distinct header: a run's 54 channels share a few, and parsing each took a
    fifth of a set's load."""
    fp = io.BytesIO(head)
    version = npformat.read_magic(fp)
    if version == (1, 0):
        return npformat.read_array_header_1_0(fp)
    if version == (2, 0):
        return npformat.read_array_header_2_0(fp)
    raise CorruptEntry(f"unsupported .npy version {version}")


def _header(raw: bytes) -> tuple[tuple[int, ...], bool, np.dtype, int]:
    """:func:`_parse_header` of an .npy member's bytes, and where its data starts."""
    size_bytes = {1: 2, 2: 4}.get(raw[6] if len(raw) > 6 else 0)
    if not raw.startswith(npformat.MAGIC_PREFIX) or size_bytes is None:
        raise CorruptEntry("not an .npy member of version 1.0 or 2.0")
    start = 8 + size_bytes + int.from_bytes(raw[8:8 + size_bytes], "little")
    if start > len(raw):
        raise CorruptEntry(f"truncated .npy header ({len(raw)} bytes, header of {start})")
    return (*_parse_header(raw[:start]), start)


def decode_npz(data: bytes, expected: Mapping[str, Mapping[str, Any]]) -> dict[str, np.ndarray]:
    """Arrays from .npz bytes; every member must match ``expected`` (name -> dtype, shape).

    Raises :class:`CorruptEntry` on anything unexpected: not a zip, extra or missing members,
    a dtype that is not plain numeric (object arrays included), wrong shape, oversize members.
    Returned arrays are read-only.
    """
    if not data.startswith(b"PK"):
        raise CorruptEntry("payload is not an npz (zip) file")
    try:
        zf = zipfile.ZipFile(io.BytesIO(data))
    except _DATA_ERRORS as exc:
        raise CorruptEntry(f"payload is not a readable npz: {type(exc).__name__}: {exc}") from None
    out: dict[str, np.ndarray] = {}
    with zf:
        infos = {i.filename: i for i in zf.infolist()}
        want = {n + ".npy" for n in expected}
        if set(infos) != want:
            extra, missing = sorted(set(infos) - want), sorted(want - set(infos))
            raise CorruptEntry(f"payload members differ from meta.json (extra {extra}, missing {missing})")
        for name, desc in expected.items():
            try:
                dtype = np.dtype(str(desc["dtype"]))
                shape = tuple(int(s) for s in desc["shape"])
            except (TypeError, ValueError, KeyError) as exc:
                raise CorruptEntry(f"bad array description for {name!r} in meta.json: {exc}") from None
            if not _dtype_ok(dtype) or len(shape) not in (1, 2) or min(shape, default=0) < 0:
                raise CorruptEntry(f"array {name!r}: dtype {dtype} / shape {shape} not allowed")
            nbytes = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
            info = infos[name + ".npy"]
            if info.file_size > nbytes + _HEADER_SLACK:
                raise CorruptEntry(f"array {name!r}: member has {info.file_size} bytes, expected ~{nbytes}")
            try:
                raw = zf.read(info)
                h_shape, fortran, h_dtype, start = _header(raw)
            except CorruptEntry:
                raise
            except _DATA_ERRORS as exc:  # zlib.error, ValueError, EOFError, BadZipFile (CRC) ...
                raise CorruptEntry(f"array {name!r} unreadable: {type(exc).__name__}: {exc}") from None
            if h_dtype != dtype or tuple(h_shape) != shape:
                raise CorruptEntry(f"array {name!r}: file holds {h_dtype} {tuple(h_shape)}, "
                                   f"meta.json says {dtype} {shape}")
            if len(raw) - start != nbytes:
                what = "trailing bytes after the data" if len(raw) - start > nbytes else "data truncated"
                raise CorruptEntry(f"array {name!r}: {what} ({len(raw) - start} bytes, expected {nbytes})")
            # a view of the member's bytes (read-only), not numpy's read_array: that parsed the
            # header a second time and copied the data (half of a set's load without its snapshot)
            arr = np.frombuffer(raw, dtype=dtype, count=nbytes // dtype.itemsize, offset=start)
            out[name] = arr.reshape(shape, order="F" if fortran else "C")
    return out
