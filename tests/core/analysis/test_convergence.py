"""Convergence statistics and their relative errors against hand-computed values."""

import numpy as np
import pytest

from tlac_core.analysis.convergence import relative_errors, statistics


def test_statistics_after_the_transient():
    t = np.arange(6) * 1.0
    x = np.array([[100.0, 100.0, 1.0, 3.0, 1.0, 3.0]])
    s = statistics(t, {"a": x}, transient=2.0, names=("a",))
    assert s[("a", "mean")][0] == 2.0 and s[("a", "std")][0] == 1.0 and s[("a", "max")][0] == 3.0
    with pytest.raises(ValueError):
        statistics(t, {"a": x}, transient=10.0, names=("a",))


def test_relative_errors_by_hand():
    ref = {("a", "mean"): np.array([10.0, 30.0]), ("a", "std"): np.array([1.0, 3.0]),
           ("a", "max"): np.array([20.0, 40.0]),
           ("b", "mean"): np.array([0.001, -0.001]), ("b", "std"): np.array([2.0, 2.0]),
           ("b", "max"): np.array([5.0, 5.0])}
    val = dict(ref)
    val[("a", "max")] = np.array([21.0, 39.0])  # set average unchanged (30), cases 5 % and 2.5 % off
    val[("a", "std")] = np.array([1.1, 3.1])  # set average 2 -> 2.1: 5 %; worst case 10 %
    val[("b", "mean")] = np.array([0.101, 0.099])  # near-zero mean: judged against the std (2): 5 %
    c = relative_errors(val, ref)
    assert c.set[("a", "max")] == 0.0 and c.worst_case[("a", "max")] == pytest.approx(0.05)
    assert c.set[("a", "std")] == pytest.approx(0.05) and c.worst_case[("a", "std")] == pytest.approx(0.1)
    assert c.set[("b", "mean")] == pytest.approx(0.05) and c.worst_case[("b", "mean")] == pytest.approx(0.05)
    assert c.set[("a", "mean")] == 0.0
