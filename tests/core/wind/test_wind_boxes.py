"""The disk cache of unit boxes (tlac_core.wind.boxes): reads instead of regenerating, atomic
writes, corrupt or wrong-shape files regenerated, one tensor for several missing seeds."""

import numpy as np
import pytest

from tlac_core.config import BoxConfig
from tlac_core.paths import wind_dir
from tlac_core.schema import ConfigError
from tlac_core.wind import boxes as boxes_mod
from tlac_core.wind.boxes import box_path, unit_box, unit_boxes
from tlac_core.wind.mann import MannTensor

BOX = BoxConfig(nx=128, ny=8, nz=8, dx=4.0, dy=8.0, dz=8.0)
ZH = 119.0


class Refuse:
    def __init__(self, *a, **k):
        raise AssertionError("the generator must not run: the box is cached")


def test_second_request_reads_the_file(tmp_path, monkeypatch):
    """The first request generates and caches a float32 .npy under wind_dir; the second is a
    read-only memory map of that file, with the generator patched to fail."""
    first = np.array(unit_box(BOX, 3, ZH, tmp_path))
    path = box_path(BOX, 3, ZH, tmp_path)
    assert path.parent == wind_dir(tmp_path) and path.suffix == ".npy"
    assert np.array_equal(first, MannTensor(BOX, 33.6).generate(3))
    monkeypatch.setattr(boxes_mod, "MannTensor", Refuse)
    again = unit_box(BOX, 3, ZH, tmp_path)
    assert isinstance(again, np.memmap) and not again.flags.writeable
    assert np.array_equal(again, first)
    assert [p.name for p in wind_dir(tmp_path).iterdir()] == [path.name]  # no temporary left


@pytest.mark.parametrize("damage", ["garbage", "truncated", "wrong_shape", "wrong_dtype"])
def test_damaged_cache_file_is_regenerated(tmp_path, damage):
    """A file that does not load (garbage, truncated) or holds another shape/dtype is deleted
    and the box regenerated with the right numbers."""
    good = np.array(unit_box(BOX, 5, ZH, tmp_path))
    path = box_path(BOX, 5, ZH, tmp_path)
    if damage == "garbage":
        path.write_bytes(b"not a numpy file at all")
    elif damage == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    elif damage == "wrong_shape":
        np.save(path, np.zeros((3, 4, 4, 4), np.float32))
    else:
        np.save(path, good.astype(np.float64))
    again = unit_box(BOX, 5, ZH, tmp_path)
    assert again.shape == good.shape and again.dtype == np.float32
    assert np.array_equal(again, good)


def test_files_are_node_major_and_the_component_major_layout_before_is_rewritten(tmp_path, monkeypatch):
    """The file holds (nx, ny, nz, 3) (u, v, w of a node side by side, read in place by the
    sampler); a file of the layout before, (3, nx, ny, nz), is rewritten once, not regenerated."""
    expected = MannTensor(BOX, 33.6).generate(4)
    unit_box(BOX, 4, ZH, tmp_path)
    path = box_path(BOX, 4, ZH, tmp_path)
    on_disk = np.load(path)
    assert on_disk.shape == (BOX.nx, BOX.ny, BOX.nz, 3)
    assert np.array_equal(on_disk[:, :, :, 1], expected[1])
    np.save(path, expected)  # the component-major file of the previous release
    monkeypatch.setattr(boxes_mod, "MannTensor", Refuse)
    again = unit_box(BOX, 4, ZH, tmp_path)
    assert again.shape == expected.shape and np.array_equal(again, expected)
    assert np.load(path).shape == (BOX.nx, BOX.ny, BOX.nz, 3)


def test_key_depends_on_every_input(tmp_path):
    """Seed, geometry, Gamma and the length scale (explicit or via hub height) change the file."""
    p = box_path(BOX, 1, ZH, tmp_path)
    assert box_path(BOX, 1, ZH, tmp_path) == p
    others = [box_path(BOX, 2, ZH, tmp_path), box_path(BOX.replace(dx=5.0), 1, ZH, tmp_path),
              box_path(BOX.replace(gamma=3.0), 1, ZH, tmp_path), box_path(BOX, 1, 50.0, tmp_path),
              box_path(BOX.replace(length_scale=29.4), 1, ZH, tmp_path)]
    assert len({p, *others}) == 6
    assert box_path(BOX.replace(length_scale=33.6), 1, ZH, tmp_path) == p  # same L, same numbers


def test_unit_boxes_builds_the_tensor_once_and_only_for_missing_seeds(tmp_path, monkeypatch):
    """Stacked (n_seeds, 3, nx, ny, nz); a cached seed is read, the missing ones share one tensor."""
    cached = np.array(unit_box(BOX, 2, ZH, tmp_path))
    built, generated = [], []

    class Counting(MannTensor):
        def __init__(self, *a, **k):
            built.append(1)
            super().__init__(*a, **k)

        def generate(self, seed):
            generated.append(seed)
            return super().generate(seed)

    monkeypatch.setattr(boxes_mod, "MannTensor", Counting)
    stack = unit_boxes(BOX, [1, 2, 3], ZH, tmp_path)
    assert stack.shape == (3, 3, BOX.nx, BOX.ny, BOX.nz) and stack.dtype == np.float32
    assert built == [1] and generated == [1, 3]
    assert np.array_equal(stack[1], cached)
    monkeypatch.setattr(boxes_mod, "MannTensor", Refuse)
    assert np.array_equal(unit_boxes(BOX, [3, 1], ZH, tmp_path), stack[[2, 0]])


@pytest.mark.parametrize("seed", [1.5, -1, "2", True, 2**31])
def test_bad_seed(tmp_path, seed):
    """Non-integer or out-of-range seeds raise ConfigError naming the seed."""
    with pytest.raises(ConfigError, match="seed"):
        unit_box(BOX, seed, ZH, tmp_path)
