"""Warm starts (tlac_core/simulation/warm_start.py): a TLAC batch resumed from its baseline runs'
checkpoints stores the channels of the full run bit for bit, resumes each case at the last
checkpoint before its supervisor first acts, and runs from the start when the checkpoints are
missing, stale or damaged."""

import dataclasses
import itertools
import shutil

import numpy as np
import pytest

from tlac_core.config import BoxConfig, Case
from tlac_core.control.tlac import ThresholdTable, TlacParams
from tlac_core.simulation import warm_start
from tlac_core.simulation.runner import _deal, run_batch, run_case_sets, run_cases
from tlac_core.simulation.setup import default_setup
from tlac_core.simulation.tlac_setup import TlacSetup
from tlac_core.store import Store

DURATION = 60.0  # 1,200 steps: checkpoints at steps 400 and 800
NTM10, ETM14, NTM12 = (Case(model="NTM", wind_speed=10.0, seed=1, duration=DURATION, transient=10.0),
                       Case(model="ETM", wind_speed=14.0, seed=2, duration=DURATION, transient=10.0),
                       Case(model="NTM", wind_speed=12.0, seed=3, duration=DURATION, transient=10.0))


def _thresholds(mean: float) -> ThresholdTable:
    return ThresholdTable(wind_speeds=(8.0, 16.0), mean=(mean, mean), std=(mean / 2.5, mean / 2.5),
                          long_mean=(mean, mean), long_std=(mean / 2.5, mean / 2.5))


@pytest.fixture(scope="module")
def setups():
    base = default_setup(box=BoxConfig(nx=2048))
    fields = {f.name: getattr(base, f.name) for f in dataclasses.fields(base)}
    tlac = TlacSetup(**fields, tlac=TlacParams(t_bs=10.0, t_bl=30.0, rate_limit=0.05), thresholds=_thresholds(0.01),
                     cutoff=0.1)
    # 0.01 derates ETM14 and NTM12 when the 10 s buffer fills; 0.017-0.0172 derate NTM10 between
    # 30 and 35 s (its running mean crosses them then); 0.9 and 1 never derate
    return base, [dataclasses.replace(tlac, thresholds=_thresholds(m)) for m in (0.01, 0.017, 0.0171, 0.0172, 0.9, 1.0)]


def _first_departure_steps(res, decimation: int) -> list[int | None]:
    """From a full run's recorded channels: the step range where each case's power set-point or
    pitch gain first leaves 1 (the recorder's triangle spans steps 2i - 1 .. 2i + 1 at sample i)."""
    out = []
    for psp, gain in zip(res.channels["power_setpoint"], res.channels["pitch_gain_factor"], strict=True):
        moved = np.flatnonzero((psp != 1.0) | (gain != 1.0))
        out.append(None if moved.size == 0 else (decimation * moved[0] - 1, decimation * moved[0] + 1))
    return out


@pytest.mark.slow
def test_a_warm_started_batch_stores_the_full_runs_channels(tmp_path, setups):
    """Six runs of three cases under six threshold sets (twins, as in a sweep) that depart at
    different times: resumed at steps 0, 400 and 800 in three loops, every channel is the full
    run's bit for bit, and each case resumed at the last checkpoint before its departure."""
    base, runs = setups
    cases = [ETM14, NTM10, NTM10, NTM10, NTM12, NTM12]
    baseline = run_batch(base, cases, tmp_path, capture=True)
    assert [c["steps"].tolist() for c in baseline.checkpoints] == [[400, 800]] * 6
    full = run_batch(runs[0], cases, tmp_path, setups=runs)
    warm = run_batch(runs[0], cases, tmp_path, setups=runs,
                     warm=(baseline.checkpoints, lambda i: baseline.case(i)))
    assert warm.channels.keys() == full.channels.keys()
    for name, v in full.channels.items():
        assert np.array_equal(warm.channels[name], v), name
    # the resume step each case had: the last checkpoint at or before its departure (a case that
    # never departs: the last checkpoint)
    expected = []
    for span in _first_departure_steps(full, base.sim.decimation):
        if span is None:
            expected.append(800)
        else:
            lo, hi = span
            assert lo // 400 == hi // 400, "a departure this close to a checkpoint makes the test ambiguous"
            expected.append(min(400 * (lo // 400), 800))
    assert expected == [0, 400, 400, 400, 800, 800]  # the three groups the test is about
    assert warm.resumed_steps == sum(expected)


def _store(tmp_path, name: str) -> Store:
    """A store of its own (its checkpoints too) sharing the turbulence boxes and tables."""
    root = tmp_path / name
    root.mkdir()
    for cache in ("wind", "tables"):
        (tmp_path / cache).mkdir(exist_ok=True)
        (root / cache).symlink_to(tmp_path / cache)
    return Store(root)


@pytest.mark.slow
def test_the_runner_resumes_tlac_runs_from_the_stored_baselines(tmp_path, setups):
    """run_cases: the baseline runs leave their checkpoints in the cache; a TLAC run of a sweep
    (two threshold sets) resumes from them and stores what a run without them stores; stale or
    damaged checkpoints are not used."""
    base, runs = setups
    mid, high = runs[1], runs[4]
    cases = [NTM10, ETM14, NTM12]
    store, cold, third = (_store(tmp_path, name) for name in "abc")
    keys = run_cases(cases, base, store).keys
    assert all(warm_start.load(store.root, k) is not None for k in keys)
    short = run_cases([NTM10.replace(duration=15.0, transient=5.0)], base, store).keys  # 300 steps
    assert not warm_start.path_of(store.root, short[0]).exists()  # too short for a checkpoint
    run_cases(cases, base, cold)
    shutil.rmtree(cold.root / "warm")
    jobs = [(mid, cases), (high, cases)]
    warm = run_case_sets(jobs, store)
    full = run_case_sets(jobs, cold)
    assert warm.resumed_s > 0 and full.resumed_s == 0
    assert warm.keys == full.keys
    for key in warm.keys:
        a, b = store.get(key).arrays, cold.get(key).arrays
        assert a.keys() == b.keys()
        for name in a:
            assert np.array_equal(a[name], b[name]), name
    # checkpoints from other kernels (another digest), or a damaged file: the batch starts at 0
    stale = warm_start.load(store.root, keys[0])
    stale["digest"] = np.str_("0" * 12)
    warm_start.save(store.root, keys[0], stale)
    for p_lim, damage in ((0.7, None), (0.71, keys[1])):
        if damage:
            warm_start.save(store.root, keys[0], warm_start.load(cold.root, keys[0]) or {})  # valid again
            warm_start.path_of(store.root, damage).write_bytes(b"PK\x03\x04 not a zip")
        # the high thresholds' runs never derate: with their checkpoints they would resume at 40 s
        again = run_case_sets([(dataclasses.replace(high, tlac=dataclasses.replace(high.tlac, p_lim=p_lim)), cases)],
                              store)
        assert again.computed == 3 and again.resumed_s == 0
    fresh = run_case_sets([(dataclasses.replace(high, tlac=dataclasses.replace(high.tlac, p_lim=0.72)), cases)],
                          cold)
    assert fresh.resumed_s == 0  # cold has no checkpoints
    run_cases(cases, base, third)
    resumed = run_case_sets([(dataclasses.replace(high, tlac=dataclasses.replace(high.tlac, p_lim=0.72)), cases)],
                            third)
    assert resumed.resumed_s == 3 * 40.0  # and with them, every case resumes at the last checkpoint


def test_a_case_resumes_at_the_last_checkpoint_before_its_supervisor_acts(setups):
    """Constant estimates in the band and zero thresholds: the supervisor demands less power at
    the step its short buffer fills, T_BS / dt - 1 (steps 0, 1, ...); a case whose buffer fills at
    step 399 resumes at 0, at step 400 or 401 at the checkpoint 400, and one whose supervisor
    never acts (thresholds above its estimates) at the last checkpoint."""
    _, runs = setups
    zero = dataclasses.replace(runs[0], thresholds=_thresholds(0.0))
    dt = zero.sim.dt
    sets = [dataclasses.replace(zero, tlac=dataclasses.replace(zero.tlac, t_bs=n * dt, t_bl=1000 * dt))
            for n in (400, 401, 402)] + [runs[-1]]
    k_max = 1200
    inputs = np.tile([12.0, 0.02, 0.0], (k_max, 1))  # U_eff [m/s], delta_v, delta_h [1/s]
    ck = {"steps": np.array([400, 800, 1200]), "inputs": inputs, "reset": inputs[0].copy()}
    starts = warm_start.resume_steps(zero.supervisor_stage(sets), [ck] * len(sets), dt)
    assert starts.tolist() == [0, 400, 400, 1200]


def test_grouped_starts_is_the_least_cost_grouping():
    """Against every contiguous grouping of the sorted resume steps, enumerated."""
    rng = np.random.default_rng(7)
    n_steps = 14_000
    for _ in range(40):
        starts = rng.choice(np.arange(0, n_steps, 400), size=rng.integers(1, 9))
        got = warm_start.grouped_starts(starts, n_steps, step_cost=1.0)
        ks = np.unique(starts)
        best = np.inf
        for cuts in itertools.product([False, True], repeat=ks.size - 1):
            groups, cur = [], [ks[0]]
            for k, cut in zip(ks[1:], cuts, strict=True):
                if cut:
                    groups.append(cur)
                    cur = []
                cur.append(k)
            groups.append(cur)
            best = min(best, sum((n_steps - g[0]) * (np.isin(starts, g).sum() + 1.0) for g in groups))
        cost = sum((n_steps - k) * ((got == k).sum() + 1.0) for k in np.unique(got))
        assert cost == best
        assert np.all(got <= starts)  # no case resumes after its own step
        assert set(np.unique(got)) <= set(ks)  # every group starts at a member's checkpoint


def test_cases_are_dealt_round_the_batches_with_their_twins():
    """The fewest batches of at most the batch size, their sizes within one; neighbouring cases in
    different batches; a sweep's case with its sets (twins) in one batch; every item once; the same
    batches every time."""
    idx = list(range(36))
    assert _deal(idx, idx, 18) == [list(range(0, 36, 2)), list(range(1, 36, 2))]  # NTM and ETM mixed
    assert [len(b) for b in _deal(list(range(19)), list(range(19)), 18)] == [10, 9]
    sweep = list(range(48))
    batches = _deal(sweep, [i // 16 for i in sweep], 18)  # 3 cases x 16 sets
    assert [sorted({i // 16 for i in b}) for b in batches] == [[0], [1], [2]]
    for n, size in ((1, 18), (37, 18), (100, 7)):
        items = list(range(n))
        ranks = [i // 3 for i in items]
        batches = _deal(items, ranks, size)
        assert sorted(i for b in batches for i in b) == items
        assert len(batches) == -(-n // size) and max(map(len, batches)) - min(map(len, batches)) <= 1
        assert batches == _deal(items, ranks, size)
