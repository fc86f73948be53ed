"""Written results and caches leave the page cache once they are on disk (tlac_core.paths.
release_written): a store payload and an atomically written cache file, against a file written
the plain way beside them. Residency is read with util-linux's ``fincore``."""

from __future__ import annotations

import os
import shutil
import subprocess

import numpy as np
import pytest

from tlac_core.paths import write_atomically
from tlac_core.store import Store
from tlac_core.store.keys import key_for

SIZE = 2_000_000


def resident_bytes(path) -> int:
    out = subprocess.run(["fincore", "--bytes", "--noheadings", "--output", "RES", str(path)], check=True,
                         capture_output=True, text=True).stdout
    return int(out.split()[0])


@pytest.fixture
def cached_plain(tmp_path):
    """A file written and fsynced without release, which this filesystem keeps in its cache."""
    if shutil.which("fincore") is None or not hasattr(os, "posix_fadvise"):
        pytest.skip("needs util-linux's fincore and posix_fadvise")
    plain = tmp_path / "plain.bin"
    with open(plain, "wb") as fh:
        fh.write(os.urandom(SIZE))
        fh.flush()
        os.fsync(fh.fileno())
    if resident_bytes(plain) < SIZE // 2:
        pytest.skip("this filesystem does not keep written files in the page cache")
    return plain


def test_a_stored_payload_leaves_the_page_cache(tmp_path, cached_plain):
    store = Store(tmp_path / "store")
    key = key_for({"case": 1})
    store.put(key, {"x": np.random.default_rng(0).standard_normal(SIZE // 8)})
    payloads = list((tmp_path / "store" / "objects").rglob("*.npz"))
    assert len(payloads) == 1 and payloads[0].stat().st_size > SIZE * 0.9
    assert resident_bytes(payloads[0]) < SIZE // 10
    np.testing.assert_array_equal(store.get(key).arrays["x"],
                                  np.random.default_rng(0).standard_normal(SIZE // 8))  # and reads back


def test_an_atomically_written_cache_file_leaves_the_page_cache(tmp_path, cached_plain):
    path = tmp_path / "cache" / "table.bin"
    data = os.urandom(SIZE)
    write_atomically(path, lambda fh: fh.write(data))
    assert resident_bytes(path) < SIZE // 10
    assert path.read_bytes() == data
