"""Content checks of exported files, written independently of the exporters: a PNG decoder
(zlib + the five PNG row filters of the PNG specification, section 9), the SVG root's size and
its drawn traces, the figure JSON embedded in a standalone HTML file (plotly's typed arrays
decoded), and whether every trace's points are in a CSV table."""

from __future__ import annotations

import base64
import io
import json
import re
import struct
import xml.etree.ElementTree as ET
import zlib

import numba
import numpy as np
import pandas as pd

__all__ = ["decode_png", "png_size", "svg_root", "svg_size", "html_figure", "trace_arrays", "columns_holding",
           "read_export_csv", "blank_fraction", "table_text",
           "trace_colors", "pixels_of"]

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_CHANNELS = {0: 1, 2: 3, 4: 2, 6: 4}  # colour type -> samples per pixel (8-bit, no palette)


def _chunks(data: bytes):
    if data[:8] != _PNG_SIGNATURE:
        raise ValueError("not a PNG (bad signature)")
    pos = 8
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])
        if zlib.crc32(kind + body) != crc:
            raise ValueError(f"PNG chunk {kind!r}: CRC mismatch")
        yield kind, body
        pos += 12 + length


def png_size(data: bytes) -> tuple[int, int]:
    """(width, height) [px] from the IHDR chunk."""
    for kind, body in _chunks(data):
        if kind == b"IHDR":
            return struct.unpack(">II", body[:8])
    raise ValueError("PNG without IHDR")


@numba.njit(cache=False)
def _unfilter(rows: np.ndarray, bpp: int):
    """Undo the PNG row filters (0 none, 1 sub, 2 up, 3 average, 4 Paeth)."""
    height, stride = rows.shape[0], rows.shape[1] - 1
    out = np.zeros((height, stride), np.uint8)
    for r in range(height):
        kind = rows[r, 0]
        if kind > 4:
            raise ValueError("PNG: unknown row filter")
        for i in range(stride):
            x = np.int32(rows[r, i + 1])
            a = np.int32(out[r, i - bpp]) if i >= bpp else 0
            b = np.int32(out[r - 1, i]) if r > 0 else 0
            c = np.int32(out[r - 1, i - bpp]) if (r > 0 and i >= bpp) else 0
            if kind == 0:
                pred = 0
            elif kind == 1:
                pred = a
            elif kind == 2:
                pred = b
            elif kind == 3:
                pred = (a + b) // 2
            else:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if (pa <= pb and pa <= pc) else (b if pb <= pc else c)
            out[r, i] = (x + pred) & 0xFF
    return out


def decode_png(data: bytes) -> np.ndarray:
    """The pixels of an 8-bit, non-interlaced greyscale/RGB/RGBA PNG as a (height, width, channels)
    uint8 array (CRCs checked, every row unfiltered)."""
    idat, header = b"", None
    for kind, body in _chunks(data):
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
    if header is None:
        raise ValueError("PNG without IHDR")
    width, height, depth, colour, _comp, _filt, interlace = header
    if depth != 8 or colour not in _CHANNELS or interlace:
        raise ValueError(f"unsupported PNG: depth {depth}, colour type {colour}, interlace {interlace}")
    bpp = _CHANNELS[colour]
    raw = np.frombuffer(zlib.decompress(idat), np.uint8)
    stride = width * bpp
    if raw.size != height * (stride + 1):
        raise ValueError(f"PNG data has {raw.size} bytes, expected {height * (stride + 1)}")
    out = _unfilter(raw.reshape(height, stride + 1), bpp)
    return out.reshape(height, width, bpp)


def blank_fraction(pixels: np.ndarray) -> float:
    """The fraction of pixels with the image's most common colour (1.0: a blank image)."""
    flat = pixels.reshape(-1, pixels.shape[-1]).astype(np.uint32)
    packed = np.zeros(len(flat), np.uint32)
    for k in range(flat.shape[1]):  # one integer per colour
        packed = (packed << 8) | flat[:, k]
    _, counts = np.unique(packed, return_counts=True)
    return float(counts.max() / len(packed))


def svg_root(data: bytes) -> ET.Element:
    return ET.fromstring(data)


def svg_size(root: ET.Element) -> tuple[float, float]:
    return float(root.get("width")), float(root.get("height"))


def _typed(value):
    """plotly's typed-array JSON ({"dtype": "f8", "bdata": base64[, "shape"]}) as an array."""
    if isinstance(value, dict) and "bdata" in value and "dtype" in value:
        arr = np.frombuffer(base64.b64decode(value["bdata"]), np.dtype(value["dtype"]))
        shape = value.get("shape")
        if shape:
            arr = arr.reshape([int(s) for s in str(shape).split(",")])
        return arr
    if isinstance(value, dict):
        return {k: _typed(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_typed(v) for v in value]
    return value


def html_figure(text: str) -> dict:
    """{"data": [...], "layout": {...}} as the standalone HTML file hands them to Plotly.newPlot."""
    m = re.search(r"Plotly\.newPlot\(\s*\"[^\"]+\",\s*", text)
    if m is None:
        raise ValueError("no Plotly.newPlot call in the HTML")
    dec = json.JSONDecoder()
    data, end = dec.raw_decode(text, m.end())
    rest = re.match(r"\s*,\s*", text[end:])
    layout, _ = dec.raw_decode(text, end + rest.end())
    return {"data": _typed(data), "layout": _typed(layout)}


def _numeric(values) -> np.ndarray | None:
    try:
        arr = np.asarray(values, float).ravel()
    except (TypeError, ValueError):
        return None
    arr = arr[np.isfinite(arr)]
    return arr if arr.size else None


_NUMBER = re.compile(r"[+-]?\d[\d,]*(\.\d+)?([eE][+-]?\d+)?")


def _cells(column) -> tuple[np.ndarray, np.ndarray] | None:
    """A table column's numbers and the half-unit of their last shown digit (a table shows
    rounded text such as "1,234.5"); None when the column holds text that is not a number."""
    values, tol = [], []
    for cell in column:
        if isinstance(cell, (int, float)) and not isinstance(cell, bool):
            if np.isfinite(cell):
                values.append(float(cell))
                tol.append(0.0)
            continue
        text = str(cell).strip().replace("\u2212", "-")
        if text in ("", "–", "-", "n/a"):
            continue
        if not _NUMBER.fullmatch(text):
            return None
        values.append(float(text.replace(",", "")))
        mantissa = text.lower().split("e")[0]
        decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
        scale = 10.0 ** int(text.lower().split("e")[1]) if "e" in text.lower() else 1.0
        tol.append(0.5 * 10.0 ** -decimals * scale)
    return (np.array(values), np.array(tol)) if values else None


def trace_arrays(trace: dict) -> list[tuple[np.ndarray, np.ndarray]]:
    """The numeric point arrays a trace draws, each with its display tolerance: a scatter's or
    bar's y (else x) when it has more than two points (fewer: a marker, e.g. a crossing), a
    table's numeric cell columns; from a figure dict's trace (``fig.to_dict()["data"][k]`` or an
    HTML file's)."""
    trace = _typed(trace)
    if trace.get("type") == "table":
        cols = (trace.get("cells") or {}).get("values") or []
        return [c for c in (_cells(col) for col in cols) if c is not None]
    for key in ("y", "x"):
        arr = _numeric(trace.get(key)) if trace.get(key) is not None else None
        if arr is not None:
            return [(arr, np.zeros_like(arr))]
    return []


def table_text(trace: dict) -> list[set[str]]:
    """The text columns of a table trace (cells that are not numbers), as sets."""
    out = []
    for col in (_typed(trace).get("cells") or {}).get("values") or []:
        if _cells(col) is None:
            out.append({str(c) for c in col if str(c).strip()})
    return out


def columns_holding(table: pd.DataFrame, values: tuple[np.ndarray, np.ndarray] | np.ndarray,
                    rtol: float = 1e-6) -> list[str]:
    """The numeric columns of ``table`` that contain every value of ``values`` (each within its
    display tolerance, else to ``rtol``: single precision, as some traces are float32)."""
    want, tol = values if isinstance(values, tuple) else (values, np.zeros_like(values))
    tol = np.maximum(tol, rtol * np.abs(want)) + 1e-12
    out = []
    for name in table.columns:
        col = _numeric(pd.to_numeric(table[name], errors="coerce"))
        if col is None:
            continue
        have = np.unique(col)
        idx = np.clip(np.searchsorted(have, want), 0, len(have) - 1)
        near = np.minimum(np.abs(have[idx] - want), np.abs(have[np.maximum(idx - 1, 0)] - want))
        if np.all(near <= tol):
            out.append(name)
    return out


def read_export_csv(text: str) -> tuple[list[str], pd.DataFrame]:
    """(leading ``#`` comment lines, the table) of an exported CSV."""
    lines = text.splitlines()
    notes = [ln for ln in lines if ln.startswith("#")]
    body = "\n".join(ln for ln in lines if not ln.startswith("#"))
    return notes, pd.read_csv(io.StringIO(body))


_HEX = re.compile(r"#([0-9a-fA-F]{6})")
_RGB = re.compile(r"rgb\(\s*(\d+)\s*,\s*(\d+)\s*,\s*(\d+)\s*\)")


def _rgb(color) -> tuple[int, int, int] | None:
    """An opaque colour given as #rrggbb or rgb(r, g, b) (translucent ones blend: not matched)."""
    if not isinstance(color, str):
        return None
    if m := _HEX.fullmatch(color.strip()):
        h = m.group(1)
        return int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16)
    if m := _RGB.fullmatch(color.strip()):
        return tuple(int(v) for v in m.groups())
    return None


def trace_colors(trace: dict) -> set[tuple[int, int, int]]:
    """The opaque, not grey colours a trace is drawn with (line, marker, bar; a table's header and
    cell fills)."""
    out = set()
    if trace.get("type") == "table":
        for part in ("header", "cells"):
            fill = ((trace.get(part) or {}).get("fill") or {}).get("color")
            for c in fill if isinstance(fill, list) else [fill]:
                for cc in c if isinstance(c, list) else [c]:
                    out.add(_rgb(cc))
    elif trace.get("opacity", 1) == 1:
        out.add(_rgb((trace.get("line") or {}).get("color")))
        marker = trace.get("marker") or {}
        if marker.get("opacity", 1) == 1:
            out.add(_rgb(marker.get("color")))
    out.discard(None)
    return {c for c in out if len(set(c)) > 1}  # greys are the axes' and text's colours too


def pixels_of(pixels: np.ndarray, color: tuple[int, int, int]) -> int:
    """How many pixels have exactly ``color`` (RGB; fully opaque when there is an alpha channel)."""
    rgb = pixels[..., :3]
    hit = np.all(rgb == np.array(color, np.uint8), axis=-1)
    if pixels.shape[-1] == 4:
        hit &= pixels[..., 3] == 255
    return int(hit.sum())
