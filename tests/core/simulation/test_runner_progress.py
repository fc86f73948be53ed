"""Progress from inside the executor's tasks: a batch running on an executor reports its time
steps (not only its end), so a long batch moves the bar while it runs."""

from concurrent.futures import ThreadPoolExecutor

import pytest

from tlac_core.config import Case
from tlac_core.simulation import runner
from tlac_core.simulation.runner import run_cases
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store


def test_a_task_progress_file_reads_back_as_its_fraction(tmp_path):
    path = str(tmp_path / "batch-0")
    assert runner._read_fraction(path) == 0.0  # before the first report
    report = runner._FileProgress(path, every_s=0.0)
    report(250, 1000)
    assert runner._read_fraction(path) == 0.25
    report(1000, 1000)
    assert runner._read_fraction(path) == 1.0


@pytest.mark.slow
def test_a_batch_on_an_executor_reports_its_steps_while_it_runs(tmp_path, monkeypatch):
    """One batch of two steady cases on a one-thread executor: the parent sees fractions of the
    batch before it ends (1/3 < reported < 1 of the batch, nondecreasing), then every case."""
    monkeypatch.setattr(runner, "TASK_REPORT_S", 0.0)
    monkeypatch.setattr(runner, "POLL_S", 0.01)
    # long enough that the 0.01 s polls see the batch at several fractions (the compiled loop runs
    # these two steady cases at about 20 000 steps a second, reporting every 200 steps)
    cases = [Case(model="steady", wind_speed=u, seed=1, duration=1800.0, transient=10.0) for u in (8.0, 12.0)]
    seen = []
    with ThreadPoolExecutor(1) as ex:
        summary = run_cases(cases, default_setup(), Store(tmp_path / "s"), executor=ex, cache_dir=tmp_path / "c",
                            progress=lambda done, total: seen.append((done, total)))
    assert summary.computed == 2
    assert seen[-1] == (2, 2) and all(t == 2 for _, t in seen)
    assert all(b >= a for (a, _), (b, _) in zip(seen, seen[1:], strict=False))
    inside = [d for d, _ in seen if 0 < d < 2]
    assert inside, f"no report while the batch ran: {seen[:3]} … {seen[-3:]}"
    assert any(d < 2 * 2 / 3 for d in inside) and any(d > 2 / 3 for d in inside)
