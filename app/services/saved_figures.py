"""The page's first view as it was drawn, kept on disk from one start to the next.

The page comes with its first view drawn (the replay preview with its KPIs, and the first tab),
and a start of ``tlac app`` computed it again each time: the figures took 0.2 s of the server's
start-up, and the KPIs, the pickers' top case and the set's name (in the modebar's file names)
waited on the warm-up's detector statistics and replay (0.3 s alone, up to 1 s beside the page's
own loading), while the page waited for its layout. These depend on the baseline runs, the page
state and the code only (the figures of :data:`~app.views.common.BASELINE_ONLY`), so each one's
JSON value (a figure as the page receives it, before the colour scheme, with its caption; the
KPIs' numbers; the top case; the name) is saved under ``<store root>/figures/``, named by a
digest of:

- the store keys of the evaluated baseline runs and of the threshold set's (an entry's content
  is fixed by its key), the services' case sets and bootstrap size, the case set's description
  and its threshold note;
- the value's name and the whole page state (:class:`~app.views.common.ViewState`);
- the bytes of every file of the ``app`` and ``tlac_core`` packages, and the versions of the
  libraries that shape the numbers and the JSON (numpy, pandas, plotly).

Anything else reads as a miss and the value is computed (and saved). A value whose computation
fails is not saved (the page says why). Nothing from a client names a file: the name is the
digest. The files are JSON (nothing unpickled); at most :data:`MAX_FILES` are kept, the least
recently used removed first.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import logging
import os
from pathlib import Path

from tlac_core.paths import least_recent, write_atomically

__all__ = ["load", "save", "figure_key", "sources_digest", "FORMAT", "MAX_FILES"]

log = logging.getLogger("tlac.app")

FORMAT = 2  # 2: any JSON value (the KPIs, the top case and the set's name beside the figures)
#: eight first views (four figures, the KPIs, the top case, two names: about 0.35 MB each view)
MAX_FILES = 64
_PACKAGES = [Path(__file__).resolve().parents[1], Path(__file__).resolve().parents[2] / "tlac_core"]


@functools.cache  # once per process: 170 files, about 6 ms
def sources_digest() -> str:
    """SHA-256 of the path and bytes of every file of app/ and tlac_core/ (bytecode left out) and
    of the versions of numpy, pandas and plotly."""
    import numpy
    import pandas
    import plotly

    h = hashlib.sha256(f"numpy {numpy.__version__} pandas {pandas.__version__} plotly {plotly.__version__}".encode())
    for package in _PACKAGES:
        for path in sorted(p for p in package.rglob("*") if p.is_file() and "__pycache__" not in p.parts):
            h.update(path.relative_to(package.parent).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def figure_key(svc, state, name: str) -> str:
    """The digest that names value ``name`` (a figure's, the KPIs...) of ``state`` on ``svc``'s
    baseline runs."""
    baseline, threshold = svc.baseline_inputs()
    text = json.dumps([FORMAT, sources_digest(), name, repr(state), baseline, threshold, list(svc.init_args[1:]),
                       svc.case_set_description(), svc.threshold_note(state.thresholds)],
                      default=repr)  # a threshold set given as a CaseSet, not a name
    return hashlib.sha256(text.encode()).hexdigest()[:40]


def _path(svc, key: str) -> Path:
    return Path(svc.store_root) / "figures" / f"{key}.json"


def load(svc, key: str):
    """The JSON value saved under ``key``, or None (none, or unusable)."""
    path = _path(svc, key)
    try:
        with open(path, "rb") as f:
            saved = json.loads(f.read())
        if not isinstance(saved, dict) or saved.get("format") != FORMAT or "value" not in saved:
            raise ValueError("another format")
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as exc:
        log.warning("saved first-view value %s unusable (%s); building it", path.name, exc)
        return None
    with contextlib.suppress(OSError):
        os.utime(path)  # recently used: pruned last
    return saved["value"]


def save(svc, key: str, value_json: str) -> None:
    """Keep a value (its JSON text) under ``key`` when the store is writable; a write that fails
    is logged, the page shows the value all the same."""
    if not svc.writable:
        return
    path = _path(svc, key)
    text = f'{{"format": {FORMAT}, "value": {value_json}}}'
    try:
        write_atomically(path, lambda fh: fh.write(text.encode()))
        for old in least_recent(path.parent, "*.json", MAX_FILES):
            old.unlink(missing_ok=True)
    except OSError as exc:  # a read-only or full store
        log.warning("could not save first-view value %s (%s)", path.name, exc)
