"""The content-addressed results store (see the package docstring for layout and protocols)."""

from __future__ import annotations

import errno
import functools
import json
import logging
import os
import uuid
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tlac_core.paths import resolve_cache_dir
from tlac_core.schema import ConfigError

from .entry import META_NAME, PAYLOAD_NAME, Entry, row_of
from .errors import CorruptEntry, StoreError, StoreFormatError, describe_oserror
from .fsutil import DIR_MODE, atomic_write, fsync_dir, read_limited, remove_tree, write_file
from .keys import FORMAT_VERSION, key_for, keys_varying, to_jsonable, validate_key
from .maintenance import list_quarantined, quarantine_entry, sweep_dir, utcnow
from .manifest import Manifest, Rows
from .payload import Encoded, check_arrays, encode_arrays, encode_checked
from .reader import check_entry, forget, load_entry, read_rows, scan_keys

__all__ = ["Store"]

log = logging.getLogger("tlac.store")

_READONLY_ERRNOS = (errno.EACCES, errno.EPERM, errno.EROFS)

# Test-only hooks, called with the entry's temp directory: "before_rename" (payload and
# meta.json written and fsynced, not yet renamed) and "before_manifest" (renamed, manifest not
# yet updated). Production code never sets them.
_HOOKS: dict[str, Callable[[Path], None]] = {}


def _sorted_rows(rows: Rows) -> list[dict[str, Any]]:
    out = [{"key": k, **v} for k, v in rows.items()]
    return sorted(out, key=lambda r: (str(r.get("created_utc")), r["key"]))


def _hook(name: str, path: Path) -> None:
    fn = _HOOKS.get(name)
    if fn is not None:
        fn(path)


class Store:
    """A content-addressed store of results under ``root`` (default: the project cache dir).

    ``readonly=None`` detects whether ``root`` is writable; ``True`` never writes (not even the
    tmp sweep or manifest repairs). ``compress`` deflates payloads (off by default: float32
    turbine channels shrink by ~15 % only, and inflating them dominated the load time). Leftovers in ``tmp/`` older
    than ``tmp_max_age`` seconds (from killed writers) are removed when the store is opened.
    Raises :class:`StoreFormatError` for a directory holding an unknown store format.
    """

    #: A pickled copy in another process of this host puts into the same directory, and puts
    #: from several processes are safe (each entry renamed into place, the manifest updated
    #: under its lock): a process pool's workers store their own batches (tlac_core.simulation.runner).
    process_safe = True

    def __init__(
        self,
        root: str | os.PathLike | None = None,
        *,
        readonly: bool | None = None,
        compress: bool = False,
        tmp_max_age: float = 600.0,
    ):
        self.root = resolve_cache_dir(root).absolute()
        self.compress = bool(compress)
        self.tmp_max_age = float(tmp_max_age)
        self._objects = self.root / "objects"
        self._tmp = self.root / "tmp"
        self._quarantine_dir = self.root / "quarantine"
        self._manifest = Manifest(self.root, self._tmp)
        self._ro_reason = ""
        self._ro_errno = errno.EROFS
        self._writable = False
        self._open(readonly)

    # ------------------------------------------------------------------ opening
    def _read_format(self) -> bool:
        """True if FORMAT exists and is ours; raises StoreFormatError if it is anything else."""
        try:
            text = read_limited(self.root / "FORMAT", 4096).decode("ascii", "replace").strip()
        except FileNotFoundError:
            return False
        except (OSError, ValueError) as exc:
            raise StoreFormatError(
                f"cannot read {self.root / 'FORMAT'}: {exc}; refusing to open the store"
            ) from exc
        if text != str(FORMAT_VERSION):
            raise StoreFormatError(
                f"the store at {self.root} has FORMAT {text[:40]!r}, but this tlac reads only FORMAT "
                f"{FORMAT_VERSION}; refusing to open it (nothing was written). Use the tlac version that "
                "wrote it, or point TLAC_CACHE_DIR / --cache-dir at another directory."
            )
        return True

    def _open(self, readonly: bool | None) -> None:
        has_format = self.root.is_dir() and self._read_format()
        if not has_format and self._objects.exists() and not self._read_format():
            raise StoreFormatError(
                f"{self.root} has an objects/ directory but no FORMAT file, so it is not a store this "
                "tlac wrote; refusing to open it (nothing was written)."
            )
        if readonly:
            self._ro_reason = "opened read-only"
            if not self.root.is_dir():
                raise StoreError(f"no store at {self.root} (opened read-only, so it was not created)")
            return
        if not has_format:
            try:
                self._initialise()
            except OSError as exc:
                if self.root.is_dir() and exc.errno in _READONLY_ERRNOS:
                    self._ro_reason, self._ro_errno = describe_oserror(exc), exc.errno
                    log.info("store %s not writable (%s); serving it read-only", self.root, self._ro_reason)
                    return
                raise StoreError(
                    f"cannot create the store at {self.root}: {describe_oserror(exc)}", errno=exc.errno
                ) from exc
        self._writable = self._probe_writable()
        if self._writable:
            self.sweep_tmp()

    def _initialise(self) -> None:
        created = not self.root.exists()
        os.makedirs(self.root, mode=DIR_MODE, exist_ok=True)
        st = os.stat(self.root)
        if created or st.st_uid == os.getuid():
            os.chmod(self.root, DIR_MODE)
        os.makedirs(self._tmp, mode=DIR_MODE, exist_ok=True)
        if not self._read_format():  # another process may have just initialised it
            atomic_write(self.root / "FORMAT", f"{FORMAT_VERSION}\n".encode(), self._tmp, "FORMAT")
        for d in (self._objects, self._quarantine_dir):
            os.makedirs(d, mode=DIR_MODE, exist_ok=True)

    def _probe_writable(self) -> bool:
        if not os.access(self.root, os.W_OK | os.X_OK):
            self._ro_reason, self._ro_errno = "permission denied", errno.EACCES
            return False
        try:
            for d in (self._tmp, self._objects, self._quarantine_dir):
                os.makedirs(d, mode=DIR_MODE, exist_ok=True)
        except OSError as exc:
            self._ro_reason, self._ro_errno = describe_oserror(exc), exc.errno or errno.EROFS
            return False
        return True

    @property
    def writable(self) -> bool:
        """False when the store was opened read-only or its directory is not writable."""
        return self._writable

    def __repr__(self) -> str:
        return f"Store({str(self.root)!r}{'' if self._writable else ', read-only'})"

    # ------------------------------------------------------------------ paths
    @staticmethod
    def key_for(spec: Mapping) -> str:
        """The key of ``spec`` in this store format (see :func:`tlac_core.store.key_for`)."""
        return key_for(spec)

    @staticmethod
    def keys_varying(spec: Mapping, field: str, values: Sequence) -> list[str]:
        """The keys of ``spec`` with ``field`` set to each of ``values`` (see
        :func:`tlac_core.store.keys_varying`)."""
        return keys_varying(spec, field, values)

    def path_of(self, key: str) -> Path:
        """Directory of entry ``key`` (validated first; the directory may not exist)."""
        key = validate_key(key)
        return self._objects / key[:2] / key

    def _scan_keys(self) -> set[str]:
        return scan_keys(self._objects)

    # ------------------------------------------------------------------ reading
    def get(self, key: str) -> Entry | None:
        """The verified entry ``key``, or None on a miss. Never raises for a bad entry: a corrupt
        one (size, checksum, parse, wrong key, pickle/object arrays) is quarantined and reads as
        a miss. Raises ConfigError only for a malformed key (before touching the filesystem)."""
        return self._read(key, load_entry)

    def verify(self, key: str) -> bool:
        """True if entry ``key`` exists and passes :meth:`get`'s checks short of decoding its arrays
        (record, payload size and sha256; a fifth of a get's time): what the runner asks of a case
        it will not recompute. A corrupt entry is quarantined, as by :meth:`get`, and gives False.
        (A payload whose checksum holds but whose arrays do not decode, which only a tampered
        entry can be, is caught by the get that reads it.)"""
        return self._read(key, check_entry) is not None

    def _read(self, key: str, reader: Callable):
        """``reader(root, key, directory, lstat)`` of entry ``key``, or None on a miss or a bad entry
        (quarantined when proven corrupt)."""
        key = validate_key(key)
        d = self._objects / key[:2] / key
        try:
            st = os.lstat(d)
        except FileNotFoundError:
            return None
        except OSError as exc:
            log.warning("entry %s… unreadable (%s); treated as a miss", key[:12], describe_oserror(exc))
            return None
        try:
            return reader(str(self.root), key, d, st)
        except CorruptEntry as exc:
            self._quarantine(key, str(exc), st.st_ino)
        except OSError as exc:
            if exc.errno == errno.ENOENT:  # deleted or quarantined by someone else meanwhile
                return None
            if exc.errno == errno.ELOOP:
                self._quarantine(key, "a file in the entry is a symlink", st.st_ino)
            else:
                log.warning("entry %s… unreadable (%s); treated as a miss", key[:12], describe_oserror(exc))
        except Exception as exc:  # a problem of this process (ImportError, MemoryError, ...), not
            # proven corruption: do not serve it, but do not move a possibly good entry either
            log.error("entry %s… could not be read (%s: %s); treated as a miss",
                      key[:12], type(exc).__name__, exc)
        return None

    def contains(self, key: str) -> bool:
        """True if an entry directory for ``key`` exists (cheap; :meth:`get` verifies it)."""
        return os.path.isdir(self.path_of(key))

    __contains__ = contains

    def keys(self) -> list[str]:
        """Keys of all entries present in objects/ (sorted; not verified)."""
        return sorted(self._scan_keys())

    # ------------------------------------------------------------------ writing
    def _require_writable(self, key: str) -> None:
        if not self._writable:
            raise StoreError(
                f"the store at {self.root} is read-only ({self._ro_reason}): entry {key[:12]}… was not "
                "written; nothing was stored; existing entries are intact",
                errno=self._ro_errno,
            )

    def _write_error(self, key: str, exc: OSError) -> StoreError:
        what = describe_oserror(exc)
        hint = " (the store is not writable here)" if exc.errno in _READONLY_ERRNOS else ""
        return StoreError(
            f"{what} while writing entry {key[:12]}… to {self.root}{hint}: nothing was stored; "
            "existing entries are intact",
            errno=exc.errno,
        )

    def put(
        self,
        key: str,
        arrays: Mapping[str, np.ndarray] | Encoded,
        *,
        meta: Mapping[str, Any] | None = None,
        summary: Mapping[str, Any] | None = None,
        spec: Mapping[str, Any] | None = None,
    ) -> bool:
        """Store ``arrays`` (or their :class:`~tlac_core.store.payload.Encoded`, see
        :attr:`encoder`) with ``meta`` under ``key``; True if this call committed it, False if a
        valid entry was already there (idempotent: ours is discarded). ``summary`` goes into the
        manifest row; ``spec``, if given, must hash to ``key`` and is kept in meta.json.
        Raises ConfigError for bad input and StoreError (nothing stored) when the write fails."""
        return self.put_many([(key, arrays, meta, summary, spec)])[0]

    def put_many(self, entries: Sequence[tuple]) -> list[bool]:
        """:meth:`put` of each ``(key, arrays, meta, summary, spec)`` of ``entries``, with one
        manifest update for them all (one line of the manifest's log, see
        :mod:`tlac_core.store.manifest`). Every entry is checked before the first is written
        (ConfigError: nothing stored); they are committed in order, so a StoreError leaves the
        earlier ones stored and indexed. Returns, per entry, whether this call committed it."""
        checked = [self._check_put(*e) for e in entries]
        rows: Rows = {}
        committed: list[bool] = []
        try:
            for key, arrays, parts in checked:
                rec = self._commit(key, arrays, parts)
                committed.append(rec is not None)
                if rec is not None:
                    rows[key] = row_of(rec)
        finally:
            if rows:
                self._manifest_update(rows, ())
        return committed

    @property
    def encoder(self) -> Callable[[Mapping[str, np.ndarray]], Encoded]:
        """``encoder(arrays)``: the arrays encoded as this store's puts encode them (picklable:
        a pool's worker can encode its results, and :meth:`put` takes the :class:`Encoded`)."""
        return functools.partial(encode_arrays, compress=self.compress)

    def _check_put(self, key, arrays, meta=None, summary=None, spec=None) -> tuple[str, Encoded | dict, dict]:
        """(key, arrays or their Encoded, the entry's record without its payload) of a valid
        put, or ConfigError."""
        key = validate_key(key)
        if not isinstance(arrays, Encoded):
            arrays = check_arrays(arrays)
        meta_j = to_jsonable(dict(meta or {}), "meta")
        summary_j = to_jsonable(dict(summary or {}), "summary")
        spec_j = None
        if spec is not None:
            spec_j = to_jsonable(spec, "spec")
            if key_for(spec_j) != key:
                raise ConfigError("spec", "(a spec)", f"the spec whose key_for() is {key[:12]}…")
        self._require_writable(key)
        return key, arrays, {"spec": spec_j, "summary": summary_j, "meta": meta_j}

    def _commit(self, key: str, arrays: Encoded | dict, parts: dict) -> dict | None:
        """Write and rename one checked entry into objects/ (its manifest row is the caller's);
        its record, or None when a valid entry was already there."""
        if self.get(key) is not None:
            return None
        enc = arrays if isinstance(arrays, Encoded) else encode_checked(arrays, self.compress)  # checked in _check_put
        payload = enc.data
        rec = {
            "store_format": FORMAT_VERSION,
            "key": key,
            "created_utc": utcnow(),
            "payload": {"file": PAYLOAD_NAME, "size": len(payload), "compressed": enc.compressed,
                        "sha256": enc.sha256},
            "arrays": enc.arrays,
            **parts,
        }
        # compact: the C encoder (indent makes json use its Python one, 3 ms an entry against 1)
        meta_bytes = json.dumps(rec, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()
        tmp = self._tmp / f"put-{key[:12]}-{uuid.uuid4().hex}"
        parent = self._objects / key[:2]
        committed = False
        try:
            os.mkdir(tmp, DIR_MODE)
            write_file(tmp / PAYLOAD_NAME, payload)
            write_file(tmp / META_NAME, meta_bytes)
            fsync_dir(tmp)
            _hook("before_rename", tmp)
            if not parent.is_dir():
                os.makedirs(parent, mode=DIR_MODE, exist_ok=True)
                fsync_dir(self._objects)
            for _ in range(3):
                try:
                    os.rename(tmp, parent / key)
                    committed = True
                    break
                except OSError as exc:
                    if exc.errno not in (errno.EEXIST, errno.ENOTEMPTY):
                        raise
                if self.get(key) is not None:  # another writer won with a valid entry
                    break
            else:
                raise StoreError(
                    f"entry {key[:12]}… is present but can neither be verified nor replaced (see the log); "
                    "nothing was stored",
                    errno=errno.EIO,
                )
        except StoreError:
            raise
        except OSError as exc:
            raise self._write_error(key, exc) from exc
        finally:
            if not committed:
                remove_tree(tmp)
        if not committed:
            return None
        try:
            fsync_dir(parent)
        except OSError as exc:
            log.warning("fsync of %s failed after committing %s…: %s", parent, key[:12], exc)
        _hook("before_manifest", parent / key)
        return rec

    def delete(self, key: str) -> bool:
        """Remove entry ``key`` (atomically: moved to tmp/, then deleted). True if it existed."""
        key = validate_key(key)
        self._require_writable(key)
        d = self._objects / key[:2] / key
        gone = self._tmp / f"del-{key[:12]}-{uuid.uuid4().hex}"
        try:
            os.rename(d, gone)
        except FileNotFoundError:
            return False
        except OSError as exc:
            what = describe_oserror(exc)
            raise StoreError(f"{what} while deleting entry {key[:12]}…", errno=exc.errno) from exc
        remove_tree(gone)
        self._forget(key)
        self._manifest_update({}, (key,))
        return True

    # ------------------------------------------------------------------ quarantine
    def _forget(self, key: str) -> None:
        forget(str(self.root), key)

    def _quarantine(self, key: str, reason: str, ino: int | None) -> None:
        """Set a corrupt entry aside (best effort; a read-only store only logs it)."""
        self._forget(key)
        if not self._writable:
            log.warning("corrupt entry %s… (%s) not served; read-only store: not quarantined",
                        key[:12], reason)
            return
        try:
            quarantine_entry(self._objects / key[:2] / key, self._quarantine_dir, key, reason, ino)
        except OSError as exc:
            log.warning("corrupt entry %s… (%s) not served; could not quarantine: %s", key[:12], reason, exc)

    def quarantined(self) -> list[dict[str, Any]]:
        """The quarantined entries: ``{"name", "key", "reason", "quarantined_utc"}``, by name."""
        return list_quarantined(self._quarantine_dir)

    def scrub(self) -> dict[str, str]:
        """Re-verify every entry fully (ignoring the verified cache); returns {quarantined key: reason}."""
        before = {q["name"] for q in self.quarantined()}
        for key in self.keys():
            self._forget(key)
            self.get(key)
        return {q["key"]: q["reason"] for q in self.quarantined() if q["name"] not in before}

    def sweep_tmp(self, max_age: float | None = None) -> int:
        """Remove leftovers in tmp/ older than ``max_age`` seconds (default ``tmp_max_age``)."""
        if not self._writable:
            return 0
        return sweep_dir(self._tmp, self.tmp_max_age if max_age is None else float(max_age))

    # ------------------------------------------------------------------ manifest
    def _read_rows(self, keys: set[str]) -> tuple[Rows, set[str]]:
        return read_rows(self._objects, keys)

    def _manifest_update(self, add: Rows, drop: tuple | set) -> None:
        if not self._writable:
            return

        def rebuild() -> Rows:
            return self._read_rows(self._scan_keys())[0]

        def exists(key: str) -> bool:
            return os.path.isdir(self.path_of(key))

        try:
            self._manifest.update(add, drop, exists=exists, rebuild=rebuild)
        except OSError as exc:
            log.warning("manifest update failed (%s); the next listing repairs it", describe_oserror(exc))

    def _manifest_rewrite(self, rows: Rows) -> None:
        if not self._writable:
            return
        try:
            self._manifest.rewrite(rows)
        except OSError as exc:
            log.warning("could not write the rebuilt manifest: %s", describe_oserror(exc))

    def entries(self) -> list[dict[str, Any]]:
        """Manifest rows ``{"key", "created_utc", "size", "summary"}`` of all entries, oldest first.

        Reconciles the manifest with objects/ first (rows for unindexed objects are added,
        rows whose object is gone are dropped, a missing/corrupt manifest is rebuilt). Rows are
        an index, not a verification: :meth:`get` verifies an entry when it is read.
        """
        keys = self._scan_keys()
        rows, ok = self._manifest.load()
        add, bad = self._read_rows(keys - rows.keys())
        drop = set(rows) - keys
        for key in bad:
            self.get(key)  # quarantines it
        if not ok:  # the manifest's files did not give its rows: rewritten whole
            self._manifest_rewrite(add)
        elif add or drop:
            self._manifest_update(add, drop)
        merged = {k: rows[k] for k in keys if k in rows}
        merged.update(add)
        return _sorted_rows(merged)

    def rebuild_manifest(self) -> list[dict[str, Any]]:
        """Rebuild manifest.json from objects/ alone (rows from every entry's meta.json)."""
        rows, bad = self._read_rows(self._scan_keys())
        for key in bad:
            self.get(key)
        self._manifest_rewrite(rows)
        return _sorted_rows(rows)

    list = entries  # alias: the brief's entries()/list()
