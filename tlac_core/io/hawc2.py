"""HAWC2 results: ``.sel`` (the channel table) with a binary or ASCII ``.dat``.

``.sel`` layout: line 9 holds ``scans channels duration format`` (BINARY or ASCII); the
channel table starts on line 13, one line per channel: number, name (31 columns), unit (11),
description. HAWC2 12.x writes the table one column further right than 11.x: the offset is
taken from where the first name starts. A binary ``.sel`` then lists one scale factor per channel
after a ``Scale factors:`` line. The binary ``.dat`` is channel-major int16 x scale (no offset);
the ASCII one has a row per scan. HAWC2 writes no time axis: time = linspace(0, T, n + 1)[1:]
(the first channel is usually ``Time`` itself, kept as a channel like any other).
"""

from __future__ import annotations

import re

import numpy as np

from .timeseries import MAX_VALUES, ReadError, TimeSeries, check_count

__all__ = ["read_hawc2", "parse_sel"]

_FIRST_NAME_COL = 12  # where 11.x .sel files start the channel name
_NUM_RE = re.compile(r"\s*(\d+)\s+")


def parse_sel(text: str, path="sel") -> dict:
    """The header of a ``.sel`` file: scans, channels, duration [s], format, names, units,
    descriptions, scale factors (binary only) and the HAWC2 version."""
    lines = text.splitlines()
    if len(lines) < 13:
        raise ReadError(path, "length", f"{len(lines)} lines", "a HAWC2 .sel file (at least 13 lines)")
    head = lines[8].split()
    if len(head) < 4:
        raise ReadError(path, "line 9", lines[8].strip()[:60], "'scans channels duration format'")
    try:
        scans, n_ch, duration = int(head[0]), int(head[1]), float(head[2])
    except ValueError:
        raise ReadError(path, "line 9", lines[8].strip()[:60], "'scans channels duration format' numbers") from None
    check_count(path, "scans", scans, 1, MAX_VALUES)
    check_count(path, "channels", n_ch, 1, 100_000)
    if scans * n_ch > MAX_VALUES:
        raise ReadError(path, "scans x channels", scans * n_ch, f"at most {MAX_VALUES} values")
    if not (np.isfinite(duration) and duration > 0):
        raise ReadError(path, "duration", duration, "a positive number of seconds")
    fmt = head[3].upper()
    if fmt not in ("BINARY", "ASCII"):
        raise ReadError(path, "format", head[3], "BINARY or ASCII")
    table = lines[12:12 + n_ch]
    m = _NUM_RE.match(table[0]) if table else None
    if len(table) < n_ch or m is None:
        raise ReadError(path, "channel table", f"{len(table)} lines", f"{n_ch} channel lines from line 13")
    o = m.end() - _FIRST_NAME_COL
    names, units, descs = [], [], []
    for i, line in enumerate(table):
        num = _NUM_RE.match(line)
        if num is None or int(num.group(1)) != i + 1:
            raise ReadError(path, f"channel line {i + 13}", line.strip()[:40], f"channel number {i + 1}")
        names.append(line[12 + o:43 + o].strip())
        units.append(line[43 + o:54 + o].strip())
        descs.append(line[54 + o:].strip())
    scales = None
    if fmt == "BINARY":
        rest = lines[12 + n_ch:]
        k = next((j for j, line in enumerate(rest) if line.strip().lower().startswith("scale factors")), None)
        vals = rest[k + 1:k + 1 + n_ch] if k is not None else []
        if len(vals) < n_ch:
            raise ReadError(path, "scale factors", f"{len(vals)} found", f"{n_ch} after a 'Scale factors:' line")
        try:
            scales = np.array([float(v.split()[0]) for v in vals])
        except (ValueError, IndexError):
            raise ReadError(path, "scale factors", "a non-number", "one number per line") from None
        bad = np.flatnonzero(~np.isfinite(scales))
        if bad.size:
            raise ReadError(path, f"scale factor of channel {bad[0] + 1}", float(scales[bad[0]]), "a finite number")
    version = ""
    for line in lines[:8]:
        if "Version ID" in line:
            version = line.split(":", 1)[1].strip()
    return {"scans": scans, "channels": n_ch, "duration": duration, "format": fmt, "names": names,
            "units": units, "descriptions": descs, "scales": scales, "version": version}


def read_hawc2(sel_text: str, dat: bytes, path="sel") -> TimeSeries:
    """A HAWC2 result from its ``.sel`` text and ``.dat`` bytes; ReadError for anything inconsistent."""
    h = parse_sel(sel_text, path)
    n, m = h["scans"], h["channels"]
    if h["format"] == "BINARY":
        if len(dat) != 2 * n * m:
            raise ReadError(path, ".dat size", len(dat), f"{2 * n * m} bytes ({n} scans x {m} channels x int16)")
        data = (np.frombuffer(dat, "<i2").reshape(m, n) * h["scales"][:, None]).T.copy()
        fmt = "hawc2-binary"
    else:
        try:
            values = np.array(dat.decode("latin-1").split(), dtype=np.float64)
        except ValueError as exc:
            raise ReadError(path, ".dat", str(exc)[:60], "numbers only") from None
        if values.size != n * m:
            raise ReadError(path, ".dat values", values.size, f"{n * m} ({n} scans x {m} channels)")
        data = values.reshape(n, m)
        fmt = "hawc2-ascii"
    time = np.linspace(0.0, h["duration"], n + 1)[1:]
    ts = TimeSeries(time, h["names"], h["units"], h["descriptions"], data, fmt, h["version"])
    ts.check_time(path)
    return ts
