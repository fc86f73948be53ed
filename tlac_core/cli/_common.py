"""Options and helpers shared by the sub-commands that touch the store or run cases."""

from __future__ import annotations

import contextlib
import math
import sys

from tlac_core.paths import resolve_cache_dir
from tlac_core.schema import ConfigError


def add_cache_dir(p) -> None:
    p.add_argument("--cache-dir", default=None,
                   help="results store and caches (default: $TLAC_CACHE_DIR, else the project's cached_runs/)")


def add_machine_args(p) -> None:
    p.add_argument("--turbine", default=None, help="turbine definition TOML (default: the packaged DTU 10 MW)")
    p.add_argument("--controller-file", default=None, help="baseline controller constants TOML (default: DTUWEC)")


def open_store(args):
    from tlac_core.store import Store

    return Store(resolve_cache_dir(args.cache_dir))


def number(flag: str, text: str, kind: type = float, lo: float | None = None, hi: float | None = None,
           allowed: str | None = None):
    """Parse a number given on the command line; errors name the flag and the range (``allowed``
    overrides the text, e.g. with a field's own range that its validator checks later)."""
    if allowed is None:
        allowed = ("an integer" if kind is int else "a number") + (
            f" in {lo:g}..{hi:g}" if lo is not None and hi is not None else "")
    try:
        value = kind(text)
    except (TypeError, ValueError):
        raise ConfigError(flag, text, allowed) from None
    if (kind is float and not math.isfinite(value)) or (lo is not None and value < lo) or (
            hi is not None and value > hi):
        raise ConfigError(flag, text, allowed)
    return value


@contextlib.contextmanager
def progress_bar(total: int, label: str, enabled: bool = True):
    """A terminal progress bar on stderr (tqdm); yields update(done, total)."""
    if not enabled:
        yield lambda done, total: None
        return
    from tqdm import tqdm

    bar = tqdm(total=total, desc=label, unit="case", file=sys.stderr, leave=True,
               mininterval=0.2 if sys.stderr.isatty() else 5.0,
               bar_format="{l_bar}{bar}| {n:.1f}/{total} cases [{elapsed}<{remaining}]")
    last = [0.0]

    def update(done: float, total_: int) -> None:
        bar.update(done - last[0])
        last[0] = done

    try:
        yield update
    finally:
        bar.close()
