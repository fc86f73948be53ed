"""numba, imported at the first call of a compiled kernel rather than at tlac_core's import.

Importing numba costs 0.3 s of every start, and the dashboard's server, which imports most of
tlac_core for its configuration and analysis, never calls a kernel. So the kernels of tlac_core
are declared with :func:`njit`, and the other numba objects they use at module level (an
intrinsic, ``numba.carray``) with :func:`deferred`: each is a stand-in until any one of them is
called or looked into. That first use imports numba, points its on-disk cache at tlac_core's
(:func:`tlac_core._numba_cache.configure`, which must precede every cached dispatcher), builds
every declared object, and puts the real ones in place of the stand-ins in the globals of every
loaded tlac_core module: numba's compiler finds the kernels a kernel calls there, and a
stand-in is not a type it knows. Declarations after that return the real objects at once.
"""

from __future__ import annotations

import functools
import sys
import threading
from collections.abc import Callable
from typing import Any

_lock = threading.RLock()  # the server's callbacks run in threads
_pending: list[Deferred] = []
_active = False


class Deferred:
    """A stand-in for a numba object that ``factory()`` builds once numba is imported; calling
    it, or reading an attribute it lacks, builds every pending object first."""

    def __init__(self, factory: Callable[[], Any], like: Callable | None = None):
        self._factory = factory
        self._target: Any = None
        if like is not None:
            functools.update_wrapper(self, like, updated=())

    def resolve(self) -> Any:
        if self._target is None:
            activate()
        return self._target

    def __call__(self, *args, **kwargs):
        return self.resolve()(*args, **kwargs)

    def __getattr__(self, name: str):
        if name.startswith("__") or name in ("_factory", "_target"):
            raise AttributeError(name)  # copy/pickle/inspect probes must not import numba
        return getattr(self.resolve(), name)


def deferred(factory: Callable[[], Any], like: Callable | None = None) -> Any:
    """``factory()`` now if numba is loaded, else a :class:`Deferred` that builds it on first use."""
    with _lock:
        if _active:
            return factory()
        stand_in = Deferred(factory, like)
        _pending.append(stand_in)
        return stand_in


def njit(fn: Callable | None = None, **options) -> Any:
    """``numba.njit(**options)(fn)``, deferred as above; usable as ``@njit(...)`` or ``@njit``."""
    if fn is None:
        return functools.partial(njit, **options)

    def build():
        import numba

        return numba.njit(**options)(fn)

    return deferred(build, like=fn)


def activate() -> None:
    """Import numba, set its cache directory, build every pending object and put it in place."""
    global _active
    with _lock:
        if _active:
            return
        from tlac_core import _numba_cache

        _numba_cache.configure()
        for stand_in in _pending:
            stand_in._target = stand_in._factory()
        for name, module in list(sys.modules.items()):
            if module is not None and (name == "tlac_core" or name.startswith("tlac_core.")):
                names = vars(module)
                for key, value in list(names.items()):
                    if type(value) is Deferred:
                        names[key] = value._target
        _pending.clear()
        _active = True
