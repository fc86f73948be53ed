"""The estimate/actual coherence of a stored set, kept on disk beside the set's snapshot.

The coherence (and the automatic cut-off read off it) is the one result of a TLAC preparation
and of the dashboard's first view that needs scipy.signal's Welch spectra: importing
scipy.signal alone takes about 0.65 s (scipy 1.17), and the spectra of the reference and
threshold sets another 0.3 s, at every start. The result depends only on the set's runs (an
entry's content is fixed by its store key), the arguments and the code, so it is computed once
and kept as derived data under ``<store root>/snapshots/``, named by a digest of the keys in
order, the arguments, the analysis sources and the numpy and scipy versions. A file that is
missing, unreadable or inconsistent reads as a miss: the coherence is computed and written
again (best effort: a read-only store computes it every time). Nothing is unpickled
(``allow_pickle=False``); the arrays come back bit for bit.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import logging
import zipfile
from collections.abc import Sequence
from importlib.metadata import version
from pathlib import Path

import numpy as np

from tlac_core.analysis.coherence import DEFAULT_PAIRS, CoherenceResult, estimation_coherence
from tlac_core.analysis.runs import RunData
from tlac_core.paths import least_recent, write_atomically

__all__ = ["stored_coherence", "coherence_path", "FORMAT"]

log = logging.getLogger(__name__)

FORMAT = 1
MAX_FILES = 16  #: coherence files kept (least recently used removed first), about 0.5 MB each
_ANALYSIS = Path(__file__).resolve().parents[1] / "analysis"


@functools.cache
def _code_digest() -> str:
    """SHA-256 of the analysis sources (the coherence and what it calls) and the numerics' versions."""
    h = hashlib.sha256()
    for path in sorted(_ANALYSIS.glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    h.update(f"numpy {version('numpy')} scipy {version('scipy')}".encode())
    return h.hexdigest()[:16]


def coherence_path(root, keys: Sequence[str], nperseg: int, pairs, level: float) -> Path:
    """Where the coherence of the runs ``keys`` (in this order) lives under the store ``root``."""
    doc = json.dumps(["tlac-coherence", FORMAT, list(keys), int(nperseg), [list(p) for p in pairs],
                      float(level), _code_digest()])
    return Path(root) / "snapshots" / f"coherence-{hashlib.sha256(doc.encode()).hexdigest()[:32]}.npz"


def stored_coherence(root, keys: Sequence[str], runs: RunData, nperseg: int = 1024,
                     pairs=DEFAULT_PAIRS, level: float = 0.5, *, write: bool = True) -> CoherenceResult:
    """:func:`~tlac_core.analysis.coherence.estimation_coherence` of ``runs`` (the stored runs of
    ``keys``, in this order), read from its file under the store ``root`` when there is one, else
    computed (and, with ``write``, written there); ``root`` None computes it."""
    pairs = tuple((str(a), str(e)) for a, e in pairs)
    if root is None:
        return estimation_coherence(runs, nperseg=nperseg, pairs=pairs, level=level)
    path = coherence_path(root, keys, nperseg, pairs, level)
    hit = _load(path, runs, pairs, nperseg, level)
    if hit is not None:
        with contextlib.suppress(OSError):
            path.touch()  # recently used: pruned last
        return hit
    coh = estimation_coherence(runs, nperseg=nperseg, pairs=pairs, level=level)
    if not write:
        return coh
    try:
        _save(path, coh)
    except OSError as exc:
        log.warning("coherence %s not written (%s)", path.name, exc)
    else:
        _prune(path.parent)
    return coh


def _save(path: Path, coh: CoherenceResult) -> None:
    head = {"format": FORMAT, "pairs": [list(p) for p in coh.pairs], "crossing": dict(coh.crossing),
            "level": coh.level, "nperseg": coh.nperseg, "fs": coh.fs}
    arrays = {"header": np.array(json.dumps(head)), "freq": coh.freq}
    for i, (a, _) in enumerate(coh.pairs):
        arrays[f"coherence_{i}"] = coh.coherence[a]
        arrays[f"per_case_{i}"] = coh.per_case[a]
    write_atomically(path, lambda fh: np.savez(fh, **arrays))


def _load(path: Path, runs: RunData, pairs, nperseg: int, level: float) -> CoherenceResult | None:
    try:
        with np.load(path, allow_pickle=False) as z:
            head = json.loads(str(z["header"][()]))
            if (head["format"] != FORMAT or [tuple(p) for p in head["pairs"]] != list(pairs)
                    or head["nperseg"] != nperseg or head["level"] != level):
                raise ValueError("another format or other arguments")
            freq = np.asarray(z["freq"], float)
            coherence = {a: np.asarray(z[f"coherence_{i}"], float) for i, (a, _) in enumerate(pairs)}
            per_case = {a: np.asarray(z[f"per_case_{i}"], float) for i, (a, _) in enumerate(pairs)}
        if any(c.shape != freq.shape for c in coherence.values()) or any(
                p.shape != (runs.n_cases, freq.size) for p in per_case.values()):
            raise ValueError("shapes do not fit the runs")
        crossing = {a: None if head["crossing"][a] is None else float(head["crossing"][a]) for a, _ in pairs}
        return CoherenceResult(freq=freq, coherence=coherence, per_case=per_case, crossing=crossing, pairs=pairs,
                               cases=runs.cases.copy(), level=float(head["level"]), nperseg=int(head["nperseg"]),
                               fs=float(head["fs"]))
    except FileNotFoundError:
        return None
    except (OSError, ValueError, KeyError, TypeError, AttributeError, EOFError, zipfile.BadZipFile) as exc:
        log.warning("coherence %s unusable (%s); computing it", path.name, exc)
        return None


def _prune(directory: Path) -> None:
    """Remove all but the :data:`MAX_FILES` most recently used coherence files."""
    for old in least_recent(directory, "coherence-*.npz", MAX_FILES):
        old.unlink(missing_ok=True)
