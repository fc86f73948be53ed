"""Reading a result file from disk: format detection, size limits and the file's sha256.

Formats (``--format``): ``openfast`` (.outb binary, .out ASCII), ``hawc2`` (.sel + .dat, binary
or ASCII, and gtsdf .hdf5), ``auto`` (by extension, then by content: HDF5 magic, an OpenFAST
FileID, a .sel header).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

from .gtsdf import read_gtsdf
from .hawc2 import read_hawc2
from .openfast import read_out, read_outb
from .timeseries import MAX_VALUES, ReadError, TimeSeries

__all__ = ["FORMATS", "SourceFile", "read_result", "MAX_FILE_BYTES"]

FORMATS = ("auto", "openfast", "hawc2")
#: Largest file read (bytes): a float64 file of MAX_VALUES values plus headers.
MAX_FILE_BYTES = 8 * MAX_VALUES + (1 << 20)


@dataclass(frozen=True)
class SourceFile:
    """What was read: the series, the file named, its sha256 and (HAWC2) the companion file's."""

    series: TimeSeries
    path: Path
    sha256: str
    companions: dict  # {file name: sha256} of the other file(s) the result is made of

    @property
    def family(self) -> str:
        """'openfast' or 'hawc2' (gtsdf counts as HAWC2's)."""
        return "openfast" if self.series.fmt.startswith("openfast") else "hawc2"


def _read_bytes(path: Path) -> bytes:
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ReadError(path, "size", size, f"at most {MAX_FILE_BYTES} bytes")
        return path.read_bytes()
    except OSError as exc:
        raise ReadError(path, "file", exc.strerror or str(exc), "a readable file") from None


def _sha(b: bytes) -> str:
    return hashlib.sha256(b).hexdigest()


def _hawc2_pair(path: Path) -> tuple[Path, Path]:
    sel, dat = path.with_suffix(".sel"), path.with_suffix(".dat")
    for p in (sel, dat):
        if not p.is_file():
            raise ReadError(path, "companion file", p.name, "a HAWC2 result as a .sel and a .dat of one name")
    return sel, dat


def _guess(path: Path, head: bytes) -> str:
    ext = path.suffix.lower()
    if ext in (".outb", ".out"):
        return "openfast"
    if ext in (".sel", ".dat", ".hdf5", ".h5"):
        return "hawc2"
    if head.startswith(b"\x89HDF"):
        return "hawc2"
    if head[:2] in (b"\x01\x00", b"\x02\x00", b"\x03\x00", b"\x04\x00"):
        return "openfast"
    raise ReadError(path, "format", path.suffix or "(no extension)",
                    "a .outb/.out (OpenFAST), .sel/.dat or .hdf5 (HAWC2) file, or --format openfast|hawc2")


def read_result(path: str | Path, fmt: str = "auto") -> SourceFile:
    """Read one result file (for HAWC2 .sel/.dat either name); ReadError on anything wrong."""
    path = Path(path)
    if fmt not in FORMATS:
        raise ReadError(path, "--format", fmt, ", ".join(FORMATS))
    if not path.is_file():
        raise ReadError(path, "file", "not found", "an existing result file")
    ext = path.suffix.lower()
    if fmt == "auto":
        with open(path, "rb") as f:
            fmt = _guess(path, f.read(8))
    if fmt == "openfast":
        buf = _read_bytes(path)
        if ext == ".out" or (ext != ".outb" and buf[:2] not in (b"\x01\x00", b"\x02\x00", b"\x03\x00", b"\x04\x00")):
            ts = read_out(buf.decode("latin-1"), path)
        else:
            ts = read_outb(buf, path)
        return SourceFile(ts, path, _sha(buf), {})
    if ext in (".hdf5", ".h5"):
        buf = _read_bytes(path)
        return SourceFile(read_gtsdf(buf, path), path, _sha(buf), {})
    sel, dat = _hawc2_pair(path)
    sel_b, dat_b = _read_bytes(sel), _read_bytes(dat)
    ts = read_hawc2(sel_b.decode("latin-1"), dat_b, sel)
    main, other = (dat, sel) if path == dat else (sel, dat)
    shas = {sel.name: _sha(sel_b), dat.name: _sha(dat_b)}
    return SourceFile(ts, path, shas[main.name], {other.name: shas[other.name]})
