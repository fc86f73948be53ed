"""Content-addressed store of simulation results (DESIGN.md section 6).

A result is a dict of named numeric arrays plus JSON metadata, stored under a key that is the
sha256 of the canonical JSON of the spec that produced it (plus the store FORMAT version)::

    from tlac_core.store import Store, key_for
    store = Store()                         # the cache dir: $TLAC_CACHE_DIR or cached_runs/
    key = key_for({"case": case, "controller": params, "model_version": "0.1.0/1"})
    entry = store.get(key)                  # verified Entry, or None (miss or set-aside corrupt)
    if entry is None:
        store.put(key, {"t": t, "omega": omega}, meta={"units": {...}}, summary={"seed": 3})

Layout under the root::

    FORMAT                       store format version ("1"); an unknown one refuses to open
    objects/<k0k1>/<key>/        one immutable entry: data.npz (never pickled) + meta.json
    tmp/                         staging on the same filesystem; old leftovers swept on open
    quarantine/<key>-<stamp>/    entries that failed verification, with reason.json
    manifest.json, manifest.log  derived index (rebuildable from objects/): rows, changes since
    manifest.lock                the index's lock

Writes: temp dir, fsync payload and meta.json, fsync dir, rename into objects/, fsync parent,
update the manifest (a line appended to its log under flock). Two writers of one key: the rename decides,
the loser verifies the winner and discards its own copy. Reads verify size and sha256 (cached
per process by file signature) and parse with ``allow_pickle=False``; anything wrong is
quarantined and reads as a miss.
"""

from .entry import Entry
from .errors import StoreError, StoreFormatError
from .keys import FORMAT_VERSION, is_key, key_for, keys_varying, validate_key
from .store import Store

__all__ = [
    "FORMAT_VERSION",
    "Entry",
    "Store",
    "StoreError",
    "StoreFormatError",
    "is_key",
    "key_for",
    "keys_varying",
    "validate_key",
]
