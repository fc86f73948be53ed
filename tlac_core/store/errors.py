"""Errors raised by the results store."""

from __future__ import annotations

import errno as _errno

__all__ = ["StoreError", "StoreFormatError", "CorruptEntry", "describe_oserror"]


class StoreError(OSError):
    """A store operation failed; the message says what happened and what state the store is in.

    A subclass of :class:`OSError` so that callers which already handle I/O failures catch it;
    ``errno`` carries the underlying error number when there is one (e.g. ``errno.ENOSPC``).
    """

    def __init__(self, message: str, *, errno: int | None = None):
        super().__init__(message)
        self.errno = errno

    def __reduce__(self):  # OSError's pickling drops errno; a pool's worker raises this in the parent
        return _rebuild, (type(self), str(self), self.errno)


def _rebuild(cls: type[StoreError], message: str, errno: int | None) -> StoreError:
    return cls(message, errno=errno)


class StoreFormatError(StoreError):
    """The directory holds a store of a format this code does not understand (or no store)."""


class CorruptEntry(Exception):
    """Internal: an entry failed verification. Never escapes the store's public API."""


_WHAT = {
    _errno.ENOSPC: "disk full",
    _errno.EDQUOT: "disk quota exceeded",
    _errno.EACCES: "permission denied",
    _errno.EPERM: "operation not permitted",
    _errno.EROFS: "read-only file system",
    _errno.EIO: "I/O error",
}


def describe_oserror(exc: BaseException) -> str:
    """A short human phrase for an OSError ("disk full", "read-only file system", ...)."""
    if isinstance(exc, OSError) and exc.errno in _WHAT:
        return _WHAT[exc.errno]
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror.lower()
    return str(exc) or type(exc).__name__
