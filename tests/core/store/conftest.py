"""Fixtures for the results-store tests (helpers live in store_helpers.py)."""

from __future__ import annotations

from pathlib import Path

import pytest
from store_helpers import arrays_for, spec_for

from tlac_core.store import Store, key_for


@pytest.fixture
def store(tmp_path: Path) -> Store:
    return Store(tmp_path / "store")


@pytest.fixture
def filled(store: Store) -> tuple[Store, list[str]]:
    """A store with three committed entries."""
    keys = []
    for i in range(3):
        spec = spec_for(i)
        k = key_for(spec)
        store.put(k, arrays_for(k), meta={"units": {"t": "s"}}, summary={"seed": i}, spec=spec)
        keys.append(k)
    return store, keys
