"""Disk cache of unit turbulence boxes (float32 .npy under ``paths.wind_dir(cache_dir)``) and
the seed rule that gives every case its own field.

Seed rule (:func:`case_seed`): the box of a case is drawn from ``numpy.random.SeedSequence(w)``
where ``w`` are the first four little-endian uint32 words of the sha256 of the canonical JSON of
``{"rule": "tlac-case-seed-1", "model", "turbulence_class", "turbine_class", "wind_speed" [m/s],
"seed", "direction" [rad]}`` of the case. So NTM and ETM of one seed number, or one seed number
at two wind speeds or directions, are independent fields; the same case is always the same box.

A box is keyed by a sha256 of the canonical JSON of its BoxConfig (dx resolved), the seed
(an integer or the words of a case), the resolved Mann length scale and
:data:`~tlac_core.wind.mann.GENERATOR_VERSION`, so a change of any of them is a new file.
Files are read with ``np.load(mmap_mode="r")``: a second request is a file read and processes
share the pages. A file holds the box node-major, float32 (nx, ny, nz, 3) with u, v, w of a node
side by side (the layout the wind sampler reads in place, a corner's three components in one
cache line); readers get the (3, nx, ny, nz) view of it. A file in the component-major layout
written before is rewritten node-major on first read. Writes are atomic (temporary file in the
same directory, fsync, ``os.replace``), so a reader never sees a partial box; a file that does
not load or has the wrong shape is deleted and regenerated.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from tlac_core.config import BoxConfig, Case
from tlac_core.paths import wind_dir, write_atomically
from tlac_core.schema import ConfigError, canonical_json
from tlac_core.wind.mann import GENERATOR_VERSION, MannTensor, length_scale_for

__all__ = ["box_key", "box_path", "case_seed", "case_boxes", "unit_box", "unit_boxes", "iter_unit_boxes",
           "load_cached", "save_box", "node_major", "component_view"]

#: Tag of the seed rule (part of the hashed text: a new rule gives new fields).
SEED_RULE = "tlac-case-seed-1"

Seed = int | tuple[int, ...]


def case_seed(case: Case) -> tuple[int, int, int, int]:
    """The entropy words of the box of ``case`` (see the module docstring for the rule)."""
    text = canonical_json({
        "rule": SEED_RULE, "model": case.model, "turbulence_class": case.turbulence_class,
        "turbine_class": case.turbine_class, "wind_speed": float(case.wind_speed), "seed": int(case.seed),
        "direction": float(case.direction),
    })
    digest = hashlib.sha256(text.encode()).digest()
    return tuple(int.from_bytes(digest[4 * i:4 * i + 4], "little") for i in range(4))


def _seed(seed) -> Seed:
    if isinstance(seed, tuple) and seed and all(
            isinstance(w, (int, np.integer)) and not isinstance(w, bool) and 0 <= w < 2**32 for w in seed):
        return tuple(int(w) for w in seed)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**31:
        raise ConfigError("seed", seed, "an integer >= 0 and <= 2147483647, or a tuple of uint32 words")
    return int(seed)


def _resolved(box: BoxConfig) -> BoxConfig:
    if box.dx is None:
        raise ConfigError("dx", None, "a resolved spacing (BoxConfig.for_case(wind_speed, duration))")
    return box


def box_key(box: BoxConfig, seed: int, length_scale: float) -> str:
    """sha256 hex digest identifying a unit box (geometry, seed, L [m], generator version)."""
    # the resolved L is keyed on its own: an explicit L equal to the default is the same box
    text = json.dumps(
        {"box": json.loads(canonical_json(_resolved(box).replace(length_scale=None))), "seed": _seed(seed),
         "length_scale": float(length_scale), "generator": GENERATOR_VERSION},
        sort_keys=True, separators=(",", ":"),
    )
    return hashlib.sha256(text.encode()).hexdigest()


def box_path(box: BoxConfig, seed: int, hub_height: float, cache_dir: Path) -> Path:
    """Where the unit box of ``seed`` lives in ``cache_dir`` (readable prefix + hash)."""
    key = box_key(box, seed, length_scale_for(box, hub_height))
    seed = _seed(seed)
    tag = f"s{seed}" if isinstance(seed, int) else "c" + format(seed[0], "08x")
    name = f"mann_{box.nx}x{box.ny}x{box.nz}_dx{box.dx:.4g}_{tag}_{key[:24]}.npy"
    return wind_dir(Path(cache_dir)) / name


def node_major(unit: np.ndarray) -> np.ndarray:
    """Unit box ``unit`` (3, nx, ny, nz) node-major: float32 (nx, ny, nz, 3), C-ordered; no copy
    when ``unit`` is the :func:`component_view` of such an array (a cached box)."""
    return np.ascontiguousarray(np.moveaxis(unit, 0, -1), dtype=np.float32)


def component_view(nodes: np.ndarray) -> np.ndarray:
    """The (3, nx, ny, nz) view of a node-major box ``nodes`` (nx, ny, nz, 3) (no copy)."""
    return np.moveaxis(nodes, -1, 0)


def load_cached(path: Path, box: BoxConfig) -> np.ndarray | None:
    """The cached box at ``path`` (a (3, nx, ny, nz) view of the file's read-only memory map), or
    None when absent. A file that fails to load or has the wrong shape or dtype is deleted (it
    will be regenerated)."""
    if not path.exists():
        return None
    try:
        arr = np.load(path, mmap_mode="r", allow_pickle=False)
        if arr.dtype == np.float32 and arr.shape == (box.nx, box.ny, box.nz, 3):
            return component_view(arr)
        if arr.dtype == np.float32 and arr.shape == (3, box.nx, box.ny, box.nz):  # the layout before
            try:
                save_box(path, arr)
            except OSError:  # a read-only cache: serve a node-major copy
                return component_view(node_major(arr))
            del arr
            return load_cached(path, box)
    except (OSError, ValueError, EOFError):
        pass
    with contextlib.suppress(FileNotFoundError):
        path.unlink()
    return None


def save_box(path: Path, array: np.ndarray) -> None:
    """Write the unit box ``array`` (3, nx, ny, nz) to ``path`` node-major (see the module
    docstring), atomically (see :func:`tlac_core.paths.write_atomically`)."""
    nodes = node_major(array)
    write_atomically(path, lambda fh: np.save(fh, nodes, allow_pickle=False))


def unit_box(box: BoxConfig, seed: Seed, hub_height: float, cache_dir: Path) -> np.ndarray:
    """The unit-sigma_u box of ``seed`` (float32 (3, nx, ny, nz), read-only memory map),
    from the cache or generated and cached. ``hub_height`` [m] sets the default Mann L."""
    return next(iter_unit_boxes(box, [seed], hub_height, cache_dir))[1]


def iter_unit_boxes(box: BoxConfig, seeds: Sequence[Seed], hub_height: float, cache_dir: Path):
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
    box: BoxConfig, seeds: Sequence[Seed], hub_height: float, cache_dir: Path, *, out: np.ndarray | None = None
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


def case_boxes(cases: Sequence[Case], box: BoxConfig, hub_height: float, cache_dir: Path):
    """Yield ``(i, resolved BoxConfig, unit box)`` for every case of ``cases`` (in geometry groups,
    not in order): the box of case i is its own field (seed :func:`case_seed`) on ``box`` with dx
    resolved for the case (:meth:`BoxConfig.for_case`). Missing boxes are generated with one
    tensor per geometry and cached; each box is a read-only memory map of its cache file."""
    groups: dict[BoxConfig, list[int]] = {}
    for i, c in enumerate(cases):
        groups.setdefault(box.for_case(c.wind_speed, c.duration), []).append(i)
    for resolved, idx in groups.items():
        for j, arr in iter_unit_boxes(resolved, [case_seed(cases[i]) for i in idx], hub_height, cache_dir):
            yield idx[j], resolved, arr
