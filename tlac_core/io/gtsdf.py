"""gtsdf (DTU's General Time Series Data Format): HDF5 with blocks of data, read and written.

Layout: root attributes ``type`` = 'General time series data format', ``no_blocks``,
``no_attributes`` (channels), optional ``name``/``description``; datasets ``attribute_names``,
``attribute_units``, ``attribute_descriptions``; groups ``block0000``... each with ``data``
(n, channels), optional ``time`` (n,) and attributes ``time_start``/``time_step``
(time = time * time_step + time_start, default arange(n)); integer data come with ``gains`` and
``offsets`` per channel (value = data * gain + offset) and the type's maximum marks NaN.
"""

from __future__ import annotations

import io

import numpy as np

from .timeseries import MAX_VALUES, ReadError, TimeSeries, check_count

__all__ = ["read_gtsdf", "write_gtsdf", "GTSDF_TYPE"]

GTSDF_TYPE = "general time series data format"
_HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"


def _h5py():
    try:
        import h5py
    except ImportError:  # pragma: no cover - h5py is a dependency
        raise ReadError("gtsdf", "h5py", "not installed", "pip install h5py") from None
    return h5py


def _text(v) -> str:
    """UTF-8 (what wetb and we write), else latin-1 (older files)."""
    if not isinstance(v, bytes):
        return str(v)
    try:
        return v.decode("utf-8")
    except UnicodeDecodeError:
        return v.decode("latin-1")


def _strings(f, name: str, n: int, path) -> list[str]:
    if name not in f:
        return [""] * n
    ds = f[name]
    if ds.shape != (n,):
        raise ReadError(path, name, ds.shape, f"({n},) (one per channel)")
    return [_text(v) for v in ds[()]]


def _block(f, i: int, n_attr: int, path) -> tuple[np.ndarray, np.ndarray]:
    key = f"block{i:04d}"
    if key not in f or "data" not in f[key]:
        raise ReadError(path, key, "missing", "a group with a 'data' dataset")
    b = f[key]
    d = b["data"]
    if d.ndim != 2 or d.shape[1] != n_attr or d.dtype.kind not in "iuf":
        raise ReadError(path, f"{key}/data", f"{d.dtype} {d.shape}", f"a numeric (n, {n_attr}) array")
    n = d.shape[0]
    raw = d[()]
    data = raw.astype(np.float64)
    if raw.dtype.kind in "iu":
        data[raw == np.iinfo(raw.dtype).max] = np.nan
    for name in ("gains", "offsets"):
        if name in b:
            v = np.asarray(b[name][()], np.float64)
            if v.shape != (n_attr,) or not np.all(np.isfinite(v)):
                raise ReadError(path, f"{key}/{name}", f"shape {v.shape}", f"{n_attr} finite numbers")
            data = data * v if name == "gains" else data + v
    t = np.asarray(b["time"][()], np.float64) if "time" in b else np.arange(n, dtype=np.float64)
    if t.shape != (n,):
        raise ReadError(path, f"{key}/time", t.shape, f"({n},)")
    step, start = float(b.attrs.get("time_step", 1.0)), float(b.attrs.get("time_start", 0.0))
    if not (np.isfinite(step) and np.isfinite(start)):
        raise ReadError(path, f"{key} time_step/time_start", (step, start), "finite numbers")
    return t * step + start, data


def read_gtsdf(buf: bytes, path="hdf5") -> TimeSeries:
    """A gtsdf file from its bytes; ReadError for anything that is not a consistent gtsdf."""
    if not buf.startswith(_HDF5_MAGIC):
        raise ReadError(path, "magic", buf[:8], "an HDF5 file (\\x89HDF...)")
    h5py = _h5py()
    try:
        with h5py.File(io.BytesIO(buf), "r") as f:
            kind = _text(f.attrs.get("type", "")).lower()
            if kind != GTSDF_TYPE:
                raise ReadError(path, "type attribute", kind[:40], f"'{GTSDF_TYPE}'")
            n_blocks = check_count(path, "no_blocks", f.attrs.get("no_blocks", -1), 1, 100_000)
            d0 = f["block0000"]["data"] if "block0000" in f and "data" in f["block0000"] else None
            if d0 is None or d0.ndim != 2:
                raise ReadError(path, "block0000/data", "missing", "a 2-D dataset")
            n_attr = check_count(path, "channels", d0.shape[1], 1, 100_000)
            total = sum(f[f"block{i:04d}"]["data"].size for i in range(n_blocks) if f"block{i:04d}" in f)
            if total > MAX_VALUES:
                raise ReadError(path, "data size", total, f"at most {MAX_VALUES} values")
            parts = [_block(f, i, n_attr, path) for i in range(n_blocks)]
            names = _strings(f, "attribute_names", n_attr, path)
            units = _strings(f, "attribute_units", n_attr, path)
            descs = _strings(f, "attribute_descriptions", n_attr, path)
            description = _text(f.attrs.get("description", ""))
    except ReadError:
        raise
    except (OSError, KeyError, ValueError, TypeError, RuntimeError) as exc:  # h5py's errors on malformed files
        raise ReadError(path, "HDF5 content", f"{type(exc).__name__}: {exc}"[:70], "a readable gtsdf file") from None
    time = np.concatenate([p[0] for p in parts])
    ts = TimeSeries(time, names, units, descs, np.vstack([p[1] for p in parts]), "gtsdf", "", description)
    ts.check_time(path)
    return ts


def write_gtsdf(time: np.ndarray, names, units, descriptions, data: np.ndarray, *, name: str = "",
                description: str = "", dtype: str = "uint16") -> bytes:
    """The bytes of a one-block gtsdf file. ``uint16`` packs each channel with a gain and an
    offset (65534 steps over its range, 65535 marks NaN, as wetb writes it); ``float64`` is exact.
    A uniform ``time`` is stored as time_start/time_step, otherwise as a time dataset."""
    h5py = _h5py()
    time = np.asarray(time, np.float64)
    data = np.asarray(data, np.float64)
    n = time.size
    buf = io.BytesIO()
    with h5py.File(buf, "w") as f:
        f.attrs["type"] = "General time series data format"
        f.attrs["name"] = name
        f.attrs["description"] = description
        f.attrs["no_attributes"] = np.int32(data.shape[1])
        f.attrs["no_blocks"] = np.int32(1)
        for key, vals in (("attribute_names", names), ("attribute_units", units),
                          ("attribute_descriptions", descriptions)):
            f.create_dataset(key, data=np.array([str(v).encode("utf-8") for v in vals]))
        b = f.create_group("block0000")
        step = (time[-1] - time[0]) / (n - 1) if n > 1 else 1.0
        if n > 1 and np.allclose(np.diff(time), step, rtol=1e-9, atol=0):
            b.attrs["time_start"], b.attrs["time_step"] = np.float64(time[0]), np.float64(step)
        else:
            b.create_dataset("time", data=time)
        if dtype == "float64":
            b.create_dataset("data", data=data)
        elif dtype == "uint16":
            if np.any(np.isinf(data)):
                raise ValueError("uint16 packing does not hold inf (use dtype='float64')")
            nan = np.isnan(data)
            with np.errstate(invalid="ignore"):
                lo = np.where(nan.all(axis=0), 0.0, np.nanmin(np.where(nan, np.inf, data), axis=0))
                hi = np.where(nan.all(axis=0), 0.0, np.nanmax(np.where(nan, -np.inf, data), axis=0))
            gains = (hi - lo) / 65534.0
            scaled = np.where(gains > 0, (data - lo) / np.where(gains > 0, gains, 1.0), 0.0)
            packed = np.rint(np.nan_to_num(scaled)).astype(np.uint16)
            packed[nan] = 65535
            b.create_dataset("gains", data=gains)
            b.create_dataset("offsets", data=lo)
            b.create_dataset("data", data=packed)
        else:
            raise ValueError(f"dtype {dtype!r}: 'uint16' or 'float64'")
    return buf.getvalue()
