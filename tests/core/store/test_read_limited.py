"""read_limited: a file read whole, in one read when its size holds, and refused past its limit."""

from __future__ import annotations

import os

import pytest

from tlac_core.store import fsutil


@pytest.mark.parametrize("size", [0, 1, (1 << 20) + 3, 5 << 20])
def test_the_file_comes_back_whole(tmp_path, size):
    data = os.urandom(size)
    (tmp_path / "f").write_bytes(data)
    assert fsutil.read_limited(tmp_path / "f", size) == data


def test_a_file_of_known_size_is_one_read(tmp_path, monkeypatch):
    (tmp_path / "f").write_bytes(os.urandom(3 << 20))
    reads = []
    real = os.read
    monkeypatch.setattr(fsutil.os, "read", lambda fd, n: reads.append(n) or real(fd, n))
    fsutil.read_limited(tmp_path / "f", 3 << 20)
    assert len(reads) == 2 and reads[0] == (3 << 20) + 1  # the file (and a byte more), then the end


@pytest.mark.parametrize("limit", [0, 999])
def test_a_file_over_its_limit_is_refused(tmp_path, limit):
    (tmp_path / "f").write_bytes(b"x" * 1000)
    with pytest.raises(ValueError, match="larger than"):
        fsutil.read_limited(tmp_path / "f", limit)


@pytest.mark.parametrize("limit", [(2 << 20) - 1, 2 << 20])
def test_a_file_larger_than_its_size_said_is_read_on_or_refused(tmp_path, monkeypatch, limit):
    # a file that grows between its fstat and the read: the rest comes in further reads, and the
    # limit still holds
    data = os.urandom(2 << 20)
    (tmp_path / "f").write_bytes(data)
    real = os.fstat

    class Small:
        def __init__(self, st):
            self.st_size = st.st_size // 3

    monkeypatch.setattr(fsutil.os, "fstat", lambda fd: Small(real(fd)))
    if limit < len(data):
        with pytest.raises(ValueError, match="larger than"):
            fsutil.read_limited(tmp_path / "f", limit)
    else:
        assert fsutil.read_limited(tmp_path / "f", limit) == data
