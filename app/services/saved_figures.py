"""The baseline-only figures as the page draws them, kept on disk from one start to the next.

The page comes with its first view drawn (the replay preview and the first tab), and a start of
``tlac app`` built those figures again each time: 0.2 s of the server's start-up, spent while
the page waited for its layout. A figure of :data:`~app.views.common.BASELINE_ONLY` depends on
the baseline runs, the page state and the code only, so its drawn form (the figure JSON the page
receives, before the colour scheme, and its caption) is saved under ``<store root>/figures/``,
named by a digest of:

- the store keys of the evaluated baseline runs and of the threshold set's (an entry's content
  is fixed by its key), the services' case sets and bootstrap size, the case set's description
  and its threshold note;
- the figure's name and the whole page state (:class:`~app.views.common.ViewState`);
- the bytes of every file of the ``app`` and ``tlac_core`` packages, and the versions of the
  libraries that shape the numbers and the JSON (numpy, pandas, plotly).

Anything else reads as a miss and the figure is built (and saved). A figure whose build fails
is not saved (its placeholder says why on the page). Nothing from a client names a file: the
name is the digest. The files are JSON (nothing unpickled); at most :data:`MAX_FILES` are kept,
the least recently used removed first.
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

FORMAT = 1
MAX_FILES = 64  #: about 0.35 MB each for the first view's four figures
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
    """The digest that names figure ``name`` of ``state`` on ``svc``'s baseline runs."""
    baseline, threshold = svc.baseline_inputs()
    text = json.dumps([FORMAT, sources_digest(), name, repr(state), baseline, threshold, list(svc.init_args[1:]),
                       svc.case_set_description(), svc.threshold_note(state.thresholds)],
                      default=repr)  # a threshold set given as a CaseSet, not a name
    return hashlib.sha256(text.encode()).hexdigest()[:40]


def _load(path: Path) -> tuple | None:
    try:
        with open(path, "rb") as f:
            saved = json.loads(f.read())
        if saved.get("format") != FORMAT or not isinstance(saved.get("figure"), dict):
            raise ValueError("another format")
        figure, caption = saved["figure"], saved["caption"]
    except FileNotFoundError:
        return None
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        log.warning("saved figure %s unusable (%s); building it", path.name, exc)
        return None
    with contextlib.suppress(OSError):
        os.utime(path)  # recently used: pruned last
    return figure, caption


def _path(svc, key: str) -> Path:
    return Path(svc.store_root) / "figures" / f"{key}.json"


def load(svc, key: str) -> tuple | None:
    """(figure as a JSON dict, caption) saved under ``key``, or None (none, or unusable)."""
    return _load(_path(svc, key))


def save(svc, key: str, figure_json: str, caption: str) -> None:
    """Keep the drawn figure (its plotly JSON) and caption under ``key`` when the store is
    writable; a write that fails is logged, the page shows the figure all the same."""
    if not svc.writable:
        return
    path = _path(svc, key)
    text = f'{{"format": {FORMAT}, "caption": {json.dumps(caption)}, "figure": {figure_json}}}'
    try:
        write_atomically(path, lambda fh: fh.write(text.encode()))
        for old in least_recent(path.parent, "*.json", MAX_FILES):
            old.unlink(missing_ok=True)
    except OSError as exc:  # a read-only or full store
        log.warning("could not save figure %s (%s)", path.name, exc)
