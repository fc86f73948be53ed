"""Disk cache of unit turbulence boxes (float32 .npy under ``paths.wind_dir(cache_dir)``).

A box is keyed by a sha256 of the canonical BoxConfig JSON, the seed, the resolved Mann length
scale and :data:`~tlac_core.wind.mann.GENERATOR_VERSION`, so a change of any of them is a new
file. Files are read with ``np.load(mmap_mode="r")``: a second request is a file read and
processes share the pages. Writes are atomic (temporary file in the same directory, fsync,
``os.replace``), so a reader never sees a partial box; a file that does not load or has the wrong
shape is deleted and regenerated.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from tlac_core.config import BoxConfig
from tlac_core.paths import wind_dir, write_atomically
from tlac_core.schema import ConfigError, canonical_json
from tlac_core.wind.mann import GENERATOR_VERSION, MannTensor, length_scale_for

__all__ = ["box_key", "box_path", "unit_box", "unit_boxes", "iter_unit_boxes", "load_cached", "save_box"]


def _seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**31:
        raise ConfigError("seed", seed, "an integer >= 0 and <= 2147483647")
    return int(seed)


def box_key(box: BoxConfig, seed: int, length_scale: float) -> str:
    """sha256 hex digest identifying a unit box (geometry, seed, L [m], generator version)."""
    # the resolved L is keyed on its own: an explicit L equal to the default is the same box
    text = json.dumps(
        {"box": json.loads(canonical_json(box.replace(length_scale=None))), "seed": _seed(seed),
         "length_scale": float(length_scale), "generator": GENERATOR_VERSION},
        sort_keys=True, separators=(",", ":"),
    )
    return hashlib.sha256(text.encode()).hexdigest()


def box_path(box: BoxConfig, seed: int, hub_height: float, cache_dir: Path) -> Path:
    """Where the unit box of ``seed`` lives in ``cache_dir`` (readable prefix + hash)."""
    key = box_key(box, seed, length_scale_for(box, hub_height))
    name = f"mann_{box.nx}x{box.ny}x{box.nz}_s{_seed(seed)}_{key[:24]}.npy"
    return wind_dir(Path(cache_dir)) / name


def load_cached(path: Path, box: BoxConfig) -> np.ndarray | None:
    """The cached box at ``path`` (read-only memory map), or None when absent. A file that fails
    to load or has the wrong shape or dtype is deleted (it will be regenerated)."""
    if not path.exists():
        return None
    shape = (3, box.nx, box.ny, box.nz)
    try:
        arr = np.load(path, mmap_mode="r", allow_pickle=False)
        if arr.shape == shape and arr.dtype == np.float32:
            return arr
    except (OSError, ValueError, EOFError):
        pass
    with contextlib.suppress(FileNotFoundError):
        path.unlink()
    return None


def save_box(path: Path, array: np.ndarray) -> None:
    """Write ``array`` to ``path`` atomically (see :func:`tlac_core.paths.write_atomically`)."""
    write_atomically(path, lambda fh: np.save(fh, np.ascontiguousarray(array, dtype=np.float32),
                                              allow_pickle=False))


def unit_box(box: BoxConfig, seed: int, hub_height: float, cache_dir: Path) -> np.ndarray:
    """The unit-sigma_u box of ``seed`` (float32 (3, nx, ny, nz), read-only memory map),
    from the cache or generated and cached. ``hub_height`` [m] sets the default Mann L."""
    return next(iter_unit_boxes(box, [seed], hub_height, cache_dir))[1]


def iter_unit_boxes(box: BoxConfig, seeds: Sequence[int], hub_height: float, cache_dir: Path):
    """Yield ``(i, unit box of seeds[i])`` in order, always as a read-only memory map of the
    cache file: cached boxes are read, the missing ones generated with one shared tensor (built
    at most once), cached and mapped (so a caller holding many boxes holds no box memory)."""
    tensor = None
    for i, seed in enumerate([_seed(s) for s in seeds]):
        path = box_path(box, seed, hub_height, cache_dir)
        arr = load_cached(path, box)
        if arr is None:
            if tensor is None:
                tensor = MannTensor(box, length_scale_for(box, hub_height))
            fresh = tensor.generate(seed)
            try:
                save_box(path, fresh)
            except OSError:  # read-only or full cache: still serve the box, from memory
                yield i, fresh
                continue
            arr = load_cached(path, box)
            if arr is None:
                raise OSError(f"could not read back the box just written to {path}")
        yield i, arr


def unit_boxes(
    box: BoxConfig, seeds: Sequence[int], hub_height: float, cache_dir: Path, *, out: np.ndarray | None = None
) -> np.ndarray:
    """Unit boxes of several seeds stacked: float32 (n_seeds, 3, nx, ny, nz).

    Cached boxes are read; the missing ones are generated with one shared tensor (built at most
    once) and cached. ``out`` may be a preallocated array of that shape to fill."""
    shape = (len(seeds), 3, box.nx, box.ny, box.nz)
    if out is None:
        out = np.empty(shape, dtype=np.float32)
    elif out.shape != shape or out.dtype != np.float32:
        raise ValueError(f"out must be float32 {shape}, got {out.dtype} {out.shape}")
    for i, arr in iter_unit_boxes(box, seeds, hub_height, cache_dir):
        out[i] = arr
    return out
