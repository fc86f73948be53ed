"""A bounded, thread-safe memo for the services (one computation per key even under concurrent
requests), made safe for forked job processes (fresh locks in the child)."""

from __future__ import annotations

import collections
import os
import threading
import weakref
from collections.abc import Callable, Hashable
from typing import Any

__all__ = ["Memo"]

_MEMOS: weakref.WeakSet = weakref.WeakSet()


class Memo:
    """A bounded LRU of computed values; concurrent callers of one key wait for one computation."""

    def __init__(self, maxsize: int):
        self.maxsize = maxsize
        self._data: collections.OrderedDict = collections.OrderedDict()
        self._lock = threading.Lock()
        self._inflight: dict[Hashable, threading.Event] = {}
        _MEMOS.add(self)

    def _reset_after_fork(self) -> None:
        # another thread may have held the lock at fork time; the child starts fresh locks
        self._lock = threading.Lock()
        self._inflight = {}

    def peek(self, key: Hashable):
        with self._lock:
            return self._data.get(key)

    def clear(self) -> None:
        with self._lock:
            self._data.clear()

    def get(self, key: Hashable, compute: Callable[[], Any]):
        while True:
            with self._lock:
                if key in self._data:
                    self._data.move_to_end(key)
                    return self._data[key]
                event = self._inflight.get(key)
                owner = event is None
                if owner:
                    event = self._inflight[key] = threading.Event()
            if owner:
                break
            event.wait()
        try:
            value = compute()
            with self._lock:
                self._data[key] = value
                while len(self._data) > self.maxsize:
                    self._data.popitem(last=False)
            return value
        finally:
            with self._lock:
                self._inflight.pop(key, None)
            event.set()


def _after_fork_in_child() -> None:
    for memo in list(_MEMOS):
        memo._reset_after_fork()


os.register_at_fork(after_in_child=_after_fork_in_child)
