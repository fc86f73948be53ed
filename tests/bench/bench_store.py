"""Storing runs: ``Store.put`` of a run's payload (40 channels x 7,001 samples, 2.2 MB), with the
written pages released from the page cache after their fsync (``tlac_core.paths.release_written``,
the store's way) and kept there (the previous way), alternated in rounds on fresh files.

Figures: CPU and wall time per put, each way, and the ratio. A sweep of 16 sets stores 576 such
runs in the parent process while the workers use both cores. Then the writer's share when the
payload comes encoded (``Store.encoder``, which a pool's worker runs for its runs: the parent
only writes the bytes) against a put of the arrays, and the encoding's own time. Last, a batch's
manifest update on a store of 5,000 runs: appended to the manifest's log against the whole rewrite
every update was before.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path
from unittest import mock

import numpy as np

from tlac_core.store import Store, fsutil
from tlac_core.store.keys import key_for

PUTS = 40  #: runs per round and way
ROUNDS = 3


def _payload() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(1)
    arrays = {f"channel_{i}": rng.standard_normal(7001) for i in range(39)}
    arrays["time"] = np.arange(7001) * 0.1
    return arrays


def _round(root: Path, tag: str, arrays) -> tuple[float, float]:
    store = Store(root)
    keys = [key_for({"bench": tag, "i": i}) for i in range(PUTS)]
    cpu, wall = time.process_time(), time.perf_counter()
    for key in keys:
        store.put(key, arrays, summary={"kind": "run"})
    return (time.process_time() - cpu) / PUTS, (time.perf_counter() - wall) / PUTS


def main() -> dict:
    arrays = _payload()
    figures: dict[str, list] = {"released": [], "kept": []}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(ROUNDS):
            figures["released"].append(_round(Path(tmp) / f"released{r}", f"r{r}", arrays))
            with mock.patch.object(fsutil, "release_written", lambda fd: None):
                figures["kept"].append(_round(Path(tmp) / f"kept{r}", f"k{r}", arrays))
    out = {}
    for way, rows in figures.items():
        out[f"{way}_cpu_ms"] = 1e3 * statistics.median(c for c, _ in rows)
        out[f"{way}_wall_ms"] = 1e3 * statistics.median(w for _, w in rows)
    out["kept_over_released_cpu"] = out["kept_cpu_ms"] / out["released_cpu_ms"]
    with tempfile.TemporaryDirectory() as tmp:
        encoder = Store(Path(tmp) / "encoder").encoder
        t0 = time.process_time()
        encoded = [encoder(arrays) for _ in range(PUTS)]
        out["encode_cpu_ms"] = 1e3 * (time.process_time() - t0) / PUTS
        pre = [_round(Path(tmp) / f"encoded{r}", f"e{r}", encoded[0]) for r in range(ROUNDS)]
    out["encoded_cpu_ms"] = 1e3 * statistics.median(c for c, _ in pre)
    out["encoded_wall_ms"] = 1e3 * statistics.median(w for _, w in pre)
    out["encoded_over_arrays_cpu"] = out["encoded_cpu_ms"] / out["released_cpu_ms"]
    print(f"Store.put of a 2.2 MB run, median of {ROUNDS} rounds of {PUTS}: pages released after fsync "
          f"{out['released_cpu_ms']:.1f} ms CPU ({out['released_wall_ms']:.1f} ms wall), kept in the page cache "
          f"{out['kept_cpu_ms']:.1f} ms CPU ({out['kept_wall_ms']:.1f} ms wall): {out['kept_over_released_cpu']:.1f}x",
          flush=True)
    print(f"Store.put of the same run encoded beforehand (Store.encoder, in a pool's worker): "
          f"{out['encoded_cpu_ms']:.1f} ms CPU ({out['encoded_wall_ms']:.1f} ms wall), "
          f"{out['encoded_over_arrays_cpu']:.2f}x the put of the arrays; the encoding itself "
          f"{out['encode_cpu_ms']:.1f} ms CPU", flush=True)
    out.update(_manifest_updates())
    return out


def _manifest_updates(n_rows: int = 5000, batch: int = 18, rounds: int = 10) -> dict:
    """A batch's manifest update on a store of ``n_rows`` runs: a line appended to the log (now)
    against the rows file rewritten whole (read and replaced, every update before), alternated."""
    from tlac_core.store.manifest import Manifest

    row = {"created_utc": "2026-12-18T00:00:00Z", "size": 1_550_000,
           "summary": {"kind": "run", "controller": "tlac", "setup": "0" * 16, "model": "NTM", "dlc": "1.2",
                       "wind_speed": 12.0, "seed": 3, "direction_deg": 0.0, "turbulence_class": "B",
                       "duration": 700.0, "label": "NTM 12 m/s seed 3"}}
    times: dict[str, list[float]] = {"appended": [], "rewritten": []}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        (root / "tmp").mkdir()
        m = Manifest(root, root / "tmp")
        m.rewrite({key_for({"row": i}): row for i in range(n_rows)})
        for r in range(rounds):
            add = {key_for({"round": r, "i": i}): row for i in range(batch)}
            t0 = time.perf_counter()
            m.update(add, (), exists=lambda k: True, rebuild=dict)
            times["appended"].append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            with m.locked():
                rows, _ = m.load()
                rows.update(add)
                m.save(rows)
            times["rewritten"].append(time.perf_counter() - t0)
    out = {f"manifest_{way}_ms": 1e3 * statistics.median(t) for way, t in times.items()}
    out["manifest_rewritten_over_appended"] = out["manifest_rewritten_ms"] / out["manifest_appended_ms"]
    print(f"the manifest update of a batch of {batch} runs on a store of {n_rows:,}, median of {rounds} "
          f"alternated: appended to the log {out['manifest_appended_ms']:.1f} ms, the rows rewritten whole (before) "
          f"{out['manifest_rewritten_ms']:.1f} ms: {out['manifest_rewritten_over_appended']:.0f}x", flush=True)
    return out
