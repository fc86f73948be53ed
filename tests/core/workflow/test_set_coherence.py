"""The coherence of a stored set kept beside its snapshot (tlac_core/workflow/set_coherence.py):
read back bit for bit without computing, named by the keys, the arguments and the code, and a
file that does not fit is computed again, never served."""

import numpy as np
import pandas as pd
import pytest

from tlac_core.analysis.coherence import estimation_coherence
from tlac_core.analysis.runs import RunData
from tlac_core.workflow import set_coherence
from tlac_core.workflow.set_coherence import coherence_path, stored_coherence

KEYS = [f"{i:064x}" for i in range(3)]


def _runs(n=3, n_t=6000, dt=0.1):
    """Actual channels and noisy, lagged estimates of them (coherence falls with frequency)."""
    rng = np.random.default_rng(5)
    t = np.arange(n_t) * dt
    ch = {}
    for name in ("u_eff", "delta_v", "delta_h"):
        x = rng.standard_normal((n, n_t)).cumsum(axis=1) * 0.05
        ch[name] = x
        ch["est_" + name] = np.roll(x, 3, axis=1) + 0.05 * rng.standard_normal((n, n_t))
    rows = [{"model": "NTM", "dlc": "1.2", "wind_speed": 10.0, "seed": i, "direction_deg": 0.0,
             "turbulence_class": "A", "transient": 50.0, "label": f"c{i}"} for i in range(n)]
    return RunData(t, ch, pd.DataFrame(rows), {})


def _equal(a, b):
    assert np.array_equal(a.freq, b.freq) and a.pairs == b.pairs and a.crossing == b.crossing
    assert (a.level, a.nperseg, a.fs) == (b.level, b.nperseg, b.fs)
    for name, _ in a.pairs:
        assert np.array_equal(a.coherence[name], b.coherence[name], equal_nan=True)
        assert np.array_equal(a.per_case[name], b.per_case[name], equal_nan=True)
    assert a.cases.equals(b.cases)


def test_a_stored_coherence_reads_back_bit_for_bit_without_computing(tmp_path, monkeypatch):
    runs = _runs()
    first = stored_coherence(tmp_path, KEYS, runs, nperseg=512)
    _equal(first, estimation_coherence(runs, nperseg=512))  # what the analysis computes
    assert coherence_path(tmp_path, KEYS, 512, first.pairs, 0.5).is_file()
    monkeypatch.setattr(set_coherence, "estimation_coherence", lambda *a, **k: pytest.fail("computed again"))
    _equal(stored_coherence(tmp_path, KEYS, runs, nperseg=512), first)


def test_other_keys_arguments_or_code_name_another_file(tmp_path, monkeypatch):
    pairs = (("u_eff", "est_u_eff"),)
    base = coherence_path(tmp_path, KEYS, 512, pairs, 0.5)
    assert base != coherence_path(tmp_path, KEYS[::-1], 512, pairs, 0.5)
    assert base != coherence_path(tmp_path, KEYS, 1024, pairs, 0.5)
    assert base != coherence_path(tmp_path, KEYS, 512, pairs, 0.4)
    assert base != coherence_path(tmp_path, KEYS, 512, (("delta_v", "est_delta_v"),), 0.5)
    monkeypatch.setattr(set_coherence, "_code_digest", lambda: "another analysis")
    assert base != coherence_path(tmp_path, KEYS, 512, pairs, 0.5)


@pytest.mark.parametrize("damage", ["truncate", "other runs"])
def test_a_file_that_does_not_fit_is_computed_again(tmp_path, damage):
    runs = _runs()
    first = stored_coherence(tmp_path, KEYS, runs, nperseg=512)
    path = coherence_path(tmp_path, KEYS, 512, first.pairs, 0.5)
    if damage == "truncate":
        path.write_bytes(path.read_bytes()[:200])
        again = stored_coherence(tmp_path, KEYS, runs, nperseg=512)
        _equal(again, first)
        _equal(stored_coherence(tmp_path, KEYS, runs, nperseg=512), first)  # and written again whole
    else:  # the file of 3 cases offered for a set of 2: shapes do not fit, so computed afresh
        fewer = RunData(runs.time, {k: v[:2] for k, v in runs.channels.items()}, runs.cases.iloc[:2], {})
        _equal(stored_coherence(tmp_path, KEYS, fewer, nperseg=512), estimation_coherence(fewer, nperseg=512))


def test_without_write_or_root_nothing_is_written(tmp_path):
    runs = _runs()
    stored_coherence(tmp_path, KEYS, runs, nperseg=512, write=False)
    stored_coherence(None, KEYS, runs, nperseg=512)
    assert not (tmp_path / "snapshots").exists()


def test_only_the_most_recently_used_coherence_files_are_kept(tmp_path, monkeypatch):
    import os

    monkeypatch.setattr(set_coherence, "MAX_FILES", 2)
    runs, sets = _runs(), [[f"{i:064x}", f"{i + 10:064x}", f"{i + 20:064x}"] for i in range(3)]
    paths = []
    for age, keys in zip((300, 200), sets[:2], strict=True):
        coh = stored_coherence(tmp_path, keys, runs, nperseg=512)
        paths.append(coherence_path(tmp_path, keys, 512, coh.pairs, 0.5))
        os.utime(paths[-1], (paths[-1].stat().st_mtime - age,) * 2)
    stored_coherence(tmp_path, sets[0], runs, nperseg=512)  # read: the first is now the most recent
    coh = stored_coherence(tmp_path, sets[2], runs, nperseg=512)
    paths.append(coherence_path(tmp_path, sets[2], 512, coh.pairs, 0.5))
    assert [p.exists() for p in paths] == [True, False, True]
