"""A time series as read from (or written to) another tool's result file, and the read errors.

Readers return a :class:`TimeSeries`: the time axis [s] and one column per channel under the
file's own name, unit and description (units as the file states them: no conversion here; the
channel maps convert). A file that cannot be trusted raises :class:`ReadError` (a ConfigError,
so the CLI prints one line and exits 2) before anything is stored.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tlac_core.schema import ConfigError

__all__ = ["TimeSeries", "ReadError", "MAX_VALUES", "check_count"]

#: Largest number of values (samples x channels) a reader accepts: 2e8 float64 = 1.6 GB. A header
#: declaring more is refused before any allocation (a hostile "huge declared size").
MAX_VALUES = 200_000_000


class ReadError(ConfigError):
    """A result file that is not what its name or header claims (names the file and the field)."""

    def __init__(self, path, what: str, value, allowed: str):
        super().__init__(f"{path}: {what}", value, allowed)


def check_count(path, what: str, value: int, lo: int, hi: int) -> int:
    """``value`` as an int in ``lo..hi`` or ReadError naming ``what``."""
    if not (lo <= int(value) <= hi):
        raise ReadError(path, what, int(value), f"an integer in {lo}..{hi}")
    return int(value)


@dataclass(frozen=True, eq=False)
class TimeSeries:
    """``data[:, j]`` is channel ``names[j]`` (unit ``units[j]``) on ``time`` [s], float64.

    ``fmt`` names the file format (``openfast-outb-2``, ``hawc2-binary``, ``gtsdf`` ...);
    ``tool_version`` what the header says about the program that wrote it ('' if nothing);
    ``description`` the file's free-text description.
    """

    time: np.ndarray
    names: list[str]
    units: list[str]
    descriptions: list[str]
    data: np.ndarray
    fmt: str
    tool_version: str = ""
    description: str = ""
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.names)
        if self.data.ndim != 2 or self.data.shape != (self.time.size, n):
            raise ValueError(f"data shape {self.data.shape}, expected ({self.time.size}, {n})")
        if len(self.units) != n or len(self.descriptions) != n:
            raise ValueError("names, units and descriptions differ in length")

    @property
    def n_channels(self) -> int:
        return len(self.names)

    def column(self, name: str) -> np.ndarray:
        """The one column named ``name`` (KeyError if absent, ValueError if the name repeats)."""
        idx = [j for j, n in enumerate(self.names) if n == name]
        if not idx:
            raise KeyError(name)
        if len(idx) > 1:
            raise ValueError(f"channel name {name!r} occurs {len(idx)} times")
        return self.data[:, idx[0]]

    def check_time(self, path) -> None:
        """Time must be finite and strictly increasing (ReadError otherwise)."""
        t = self.time
        if t.size == 0 or not np.all(np.isfinite(t)):
            raise ReadError(path, "time", "non-finite or empty", "finite sample times")
        if t.size > 1 and not np.all(np.diff(t) > 0):
            raise ReadError(path, "time", "not increasing", "strictly increasing sample times")
