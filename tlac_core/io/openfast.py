"""OpenFAST result files: binary ``.outb`` (FileID 1-4) and ASCII ``.out``; an ``.outb`` writer.

Binary layout (little-endian, as ``WrBinFAST`` in OpenFAST's NWTC_IO.f90 writes it)::

    int16 FileID                 1 int16 data + int32 packed time, 2 int16 data without time,
                                 3 float64 data without time, 4 as 2 with a channel-name length
    int16 LenName                FileID 4 only (else 10)
    int32 NumOutChans, int32 NT  channels (without time) and time steps
    float64 x2                   FileID 1: time scale, offset; else first time, time increment
    float32 ColScl[n], ColOff[n] not for FileID 3; value = (packed - ColOff) / ColScl
    int32 LenDesc, LenDesc bytes the description (tool and version)
    (n+1) names, (n+1) units     LenName bytes each, Time first; units in parentheses
    int32 PackedTime[NT]         FileID 1 only
    data[NT, n]                  int16 or float64, time-major

Our own reader rather than openfast-io's: it checks every declared size against the file size
before reading (openfast-io reads whatever a hostile header declares and fails with a bare
Exception or a struct.error), refuses non-finite or zero scales, and is vectorised (openfast-io
unpacks values one by one with struct). tests/core/io compare both on every fixture.
"""

from __future__ import annotations

import re

import numpy as np

from .timeseries import MAX_VALUES, ReadError, TimeSeries, check_count

__all__ = ["read_outb", "read_out", "write_outb", "tool_version_of"]

_INT_MIN, _INT_MAX = -32768.0, 32767.0
_VERSION_RE = re.compile(r"\b(OpenFAST|FAST)\b.{0,200}?\b(v\d[\w.\-]*)", re.DOTALL)


def tool_version_of(description: str) -> str:
    """'OpenFAST v3.5.5' from an OpenFAST description line ('' when it names no version)."""
    m = _VERSION_RE.search(description)
    return f"{m.group(1)} {m.group(2)}" if m else ""


class _Cursor:
    """Reads typed little-endian fields from ``buf``, refusing to run past its end."""

    def __init__(self, buf: bytes, path):
        self.buf, self.pos, self.path = buf, 0, path

    def take(self, dtype: str, count: int, what: str) -> np.ndarray:
        dt = np.dtype(dtype)
        end = self.pos + dt.itemsize * count
        if end > len(self.buf):
            raise ReadError(self.path, what, f"{len(self.buf)} bytes in the file",
                            f"at least {end} bytes (the file is truncated or its header is wrong)")
        out = np.frombuffer(self.buf, dt, count, self.pos)
        self.pos = end
        return out


def _text(raw: np.ndarray) -> str:
    return raw.tobytes().decode("latin-1").strip()


def read_outb(buf: bytes, path="outb") -> TimeSeries:
    """An OpenFAST binary output from its bytes; ReadError for anything inconsistent."""
    cur = _Cursor(buf, path)
    file_id = int(cur.take("<i2", 1, "FileID")[0])
    if file_id not in (1, 2, 3, 4):
        raise ReadError(path, "FileID", file_id, "1, 2, 3 or 4 (an OpenFAST .outb)")
    len_name = 10
    if file_id == 4:
        len_name = check_count(path, "LenName", cur.take("<i2", 1, "LenName")[0], 1, 1024)
    n_ch = check_count(path, "NumOutChans", cur.take("<i4", 1, "NumOutChans")[0], 1, 100_000)
    nt = check_count(path, "NT (time steps)", cur.take("<i4", 1, "NT")[0], 1, MAX_VALUES)
    if n_ch * nt > MAX_VALUES:
        raise ReadError(path, "NumOutChans x NT", n_ch * nt, f"at most {MAX_VALUES} values")
    t_a, t_b = (float(v) for v in cur.take("<f8", 2, "time scaling"))
    if not (np.isfinite(t_a) and np.isfinite(t_b)):
        raise ReadError(path, "time scaling", (t_a, t_b), "finite numbers")
    scl = off = None
    if file_id != 3:
        scl = cur.take("<f4", n_ch, "ColScl").astype(np.float64)
        off = cur.take("<f4", n_ch, "ColOff").astype(np.float64)
        bad = np.flatnonzero(~np.isfinite(scl) | (scl == 0) | ~np.isfinite(off))
        if bad.size:
            j = int(bad[0])
            raise ReadError(path, f"scale/offset of channel {j + 1}", (float(scl[j]), float(off[j])),
                            "a finite non-zero scale and a finite offset")
    len_desc = check_count(path, "LenDesc", cur.take("<i4", 1, "LenDesc")[0], 0, len(buf))
    description = _text(cur.take("u1", len_desc, "description"))
    # every remaining size is known now: check it in one go, so a truncated or padded file is named as such
    body = 2 * (n_ch + 1) * len_name + (4 * nt if file_id == 1 else 0) + nt * n_ch * (8 if file_id == 3 else 2)
    if len(buf) - cur.pos != body:
        raise ReadError(path, "file size", len(buf), f"{cur.pos + body} bytes for {n_ch} channels x {nt} steps "
                        "(the file is truncated, padded or its header is wrong)")
    raw = cur.take("u1", 2 * (n_ch + 1) * len_name, "names").reshape(2, n_ch + 1, len_name)
    names = [_text(r) for r in raw[0]]
    units = [_text(r) for r in raw[1]]
    units = [u[1:-1].strip() if u.startswith("(") and u.endswith(")") else u for u in units]
    if file_id == 1:
        packed_t = cur.take("<i4", nt, "packed time").astype(np.float64)
        if t_a == 0:
            raise ReadError(path, "time scale", t_a, "a non-zero number")
        time = (packed_t - t_b) / t_a
    else:
        if not t_b > 0:
            raise ReadError(path, "time increment", t_b, "a positive number [s]")
        time = t_a + t_b * np.arange(nt)
    if file_id == 3:
        data = cur.take("<f8", nt * n_ch, "data").reshape(nt, n_ch).copy()
    else:
        data = (cur.take("<i2", nt * n_ch, "data").reshape(nt, n_ch) - off) / scl
    ts = TimeSeries(time, names[1:], units[1:], [""] * n_ch, data, f"openfast-outb-{file_id}",
                    tool_version_of(description), description)
    ts.check_time(path)
    return ts


def read_out(text: str, path="out") -> TimeSeries:
    """An OpenFAST ASCII output: free text, a names line starting with Time, a units line, data."""
    lines = text.splitlines()
    for i, line in enumerate(lines[:200]):
        tok = line.split()
        if tok and tok[0] == "Time" and i + 1 < len(lines):
            units = lines[i + 1].split()
            if len(units) == len(tok) and all(u.startswith("(") and u.endswith(")") for u in units):
                break
    else:
        raise ReadError(path, "header", "no 'Time ...' names line followed by a '(s) ...' units line",
                        "an OpenFAST .out file")
    n = len(tok)
    rows = [r for r in lines[i + 2:] if r.strip()]
    if not rows:
        raise ReadError(path, "data", "no rows", "at least one data row")
    if len(rows) * n > MAX_VALUES:
        raise ReadError(path, "data size", len(rows) * n, f"at most {MAX_VALUES} values")
    try:
        data = np.array(" ".join(rows).split(), dtype=np.float64)
    except ValueError as exc:
        raise ReadError(path, "data", str(exc)[:60], "numbers only") from None
    if data.size != len(rows) * n:
        raise ReadError(path, "data", f"{data.size} values in {len(rows)} rows", f"{n} values in every row")
    data = data.reshape(len(rows), n)
    description = "\n".join(line.strip() for line in lines[:i] if line.strip())
    ts = TimeSeries(data[:, 0].copy(), tok[1:], [u[1:-1] for u in units[1:]], [""] * (n - 1),
                    np.ascontiguousarray(data[:, 1:]), "openfast-out", tool_version_of(description), description)
    ts.check_time(path)
    return ts


def _fixed(texts, width: int, what: str) -> bytes:
    out = []
    for s in texts:
        b = s.encode("latin-1", "replace")
        if len(b) > width:
            raise ValueError(f"{what} {s!r} is longer than {width} characters")
        out.append(b.ljust(width))
    return b"".join(out)


def write_outb(time: np.ndarray, names, units, data: np.ndarray, *, file_id: int = 3,
               description: str = "") -> bytes:
    """The bytes of an OpenFAST binary output (FileID 2, 3 or 4) of ``data[:, j]`` on a uniform ``time`` [s].

    FileID 2 and 4 pack each channel to int16 as WrBinFAST does (scale 65535 / range, offset
    -32768 - scale * min; scale 1 for a constant channel), so values come back within half a
    step of the range / 65535; 3 stores float64 exactly. FileID 2 and 3 hold names and units of
    at most 10 characters (ValueError otherwise: use 4, whose name length follows the longest).
    """
    time = np.asarray(time, np.float64)
    data = np.asarray(data, np.float64)
    nt, n = data.shape
    if file_id not in (2, 3, 4):
        raise ValueError(f"file_id {file_id}: 2, 3 or 4")
    dt = (time[-1] - time[0]) / (nt - 1) if nt > 1 else 1.0
    if nt > 1 and not np.allclose(np.diff(time), dt, rtol=1e-6, atol=1e-9):
        raise ValueError("time is not uniform: an .outb without a time column needs a constant step")
    unit_txt = ["(s)"] + [f"({u})" for u in units]
    len_name = 10 if file_id != 4 else max(10, *(len(s) for s in [*names, *unit_txt]))
    parts = [np.int16(file_id).tobytes()]
    if file_id == 4:
        parts.append(np.int16(len_name).tobytes())
    parts += [np.int32(n).tobytes(), np.int32(nt).tobytes(), np.array([time[0], dt], "<f8").tobytes()]
    if file_id != 3:
        bad = [names[j] for j in range(n) if not np.all(np.isfinite(data[:, j]))]
        if bad:
            raise ValueError(f"channel {bad[0]!r} has non-finite values: int16 packing needs finite data "
                             "(use FileID 3)")
        lo, hi = data.min(axis=0), data.max(axis=0)
        with np.errstate(divide="ignore"):
            scl = np.where(hi > lo, (_INT_MAX - _INT_MIN) / (hi - lo), 1.0).astype(np.float32)
        off = (_INT_MIN - scl.astype(np.float64) * lo).astype(np.float32)
        packed = np.rint(np.clip(data * scl + off, _INT_MIN, _INT_MAX)).astype("<i2")
        parts += [scl.astype("<f4").tobytes(), off.astype("<f4").tobytes()]
    desc = description.encode("latin-1", "replace")
    parts += [np.int32(len(desc)).tobytes(), desc,
              _fixed(["Time", *names], len_name, "channel name"), _fixed(unit_txt, len_name, "unit")]
    parts.append(data.astype("<f8").tobytes() if file_id == 3 else packed.tobytes())
    return b"".join(parts)
