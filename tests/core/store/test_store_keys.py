"""Keys: canonical, order-independent, sensitive to every value and to the store format."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tlac_core.config import Case
from tlac_core.schema import ConfigError
from tlac_core.store import FORMAT_VERSION, is_key, key_for, keys_varying, validate_key


def test_key_is_order_independent():
    assert key_for({"a": 1.0, "b": 2}) == key_for({"b": 2, "a": 1})
    assert key_for({"a": 1.0, "b": 2}) == key_for({"b": 2, "a": 1.0})
    assert key_for({"x": {"p": 1, "q": [1, 2]}, "y": "s"}) == key_for({"y": "s", "x": {"q": (1, 2), "p": 1}})
    assert is_key(key_for({"a": 1.0}))


def test_numbers_hash_by_value_but_bools_do_not():
    # as in Python, 1 == 1.0 == -0.0 + 1: a TOML "12" and a validated 12.0 are the same case
    assert key_for({"a": 1}) == key_for({"a": 1.0})
    assert key_for({"a": 0.0}) == key_for({"a": -0.0}) == key_for({"a": 0})
    assert key_for({"a": 1.5}) != key_for({"a": 1})
    assert key_for({"a": True}) != key_for({"a": 1})
    assert key_for({"a": 2.0**60}) != key_for({"a": 2**60 + 1})


@settings(max_examples=60, deadline=None)
@given(st.dictionaries(st.text(min_size=1, max_size=8),
                       st.one_of(st.integers(), st.floats(allow_nan=False, allow_infinity=False),
                                 st.text(max_size=5), st.booleans(), st.none()),
                       min_size=1, max_size=8),
       st.randoms(use_true_random=False))
def test_any_permutation_gives_the_same_key(d, rnd):
    items = list(d.items())
    rnd.shuffle(items)
    assert key_for(dict(items)) == key_for(d)


_JSON = st.recursive(
    st.one_of(st.integers(), st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=5), st.booleans(),
              st.none()),
    lambda inner: st.one_of(st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=4), inner, max_size=3)),
    max_leaves=12)


@settings(max_examples=80, deadline=None)
@given(st.dictionaries(st.text(max_size=6), _JSON, max_size=5), st.text(max_size=6), st.lists(_JSON, max_size=4))
def test_keys_varying_are_the_keys_of_the_full_specs(shared, field, values):
    # keys_varying splices encodings; key_for encodes each whole spec (the field may sort anywhere,
    # and a shared entry of the same name is replaced, as {**shared, field: v} does)
    expected = [key_for({**shared, field: v}) for v in values]
    assert keys_varying(shared, field, values) == expected
    assert keys_varying(shared, field, values, format_version=FORMAT_VERSION + 1) == [
        key_for({**shared, field: v}, format_version=FORMAT_VERSION + 1) for v in values]


def test_a_sets_run_keys_are_its_cases_key_specs_keys(tmp_path):
    from tlac_core.simulation.cases import resolve_case_set
    from tlac_core.simulation.setup import default_setup
    from tlac_core.store import Store
    from tlac_core.workflow.runs import run_keys

    setup, cases = default_setup(), resolve_case_set("reference").cases()[:5]
    assert run_keys(Store(tmp_path / "store"), setup, cases) == [key_for(setup.key_spec(c)) for c in cases]


@pytest.mark.parametrize("change", [
    {"wind_speed": 12.000000000000002}, {"seed": 4}, {"model": "ETM"}, {"extra": None}, {"seed": True},
])
def test_key_changes_with_any_value(change):
    base = {"model": "NTM", "wind_speed": 12.0, "seed": 3}
    assert key_for({**base, **change}) != key_for(base)


def test_key_changes_with_format_version():
    spec = {"a": 1.0}
    assert key_for(spec) == key_for(spec, format_version=FORMAT_VERSION)
    assert key_for(spec, format_version=FORMAT_VERSION + 1) != key_for(spec)


def test_numpy_scalars_and_params_are_normalised():
    assert key_for({"u": np.float64(11.5), "n": np.int32(3)}) == key_for({"u": 11.5, "n": 3})
    case = Case(model="ETM", wind_speed=14.0, seed=3)
    from tlac_core.schema import to_dict
    assert key_for({"case": case}) == key_for({"case": to_dict(case, edge=False)})


@pytest.mark.parametrize("bad", [{"a": math.nan}, {"a": [math.inf]}, {"a": {1: 2}}, {"a": object()},
                                 {"a": np.zeros(3)}])
def test_bad_specs_are_rejected(bad):
    with pytest.raises(ConfigError):
        key_for(bad)


@pytest.mark.parametrize(("bad", "place"), [
    ({"a": [1, math.inf]}, "spec.a[1]"), ({"a": {"b": {3: 1}}}, "spec.a.b.3"),
    ({"x": {"y": [0, (1, object())]}}, "spec.x.y[1][1]"), ({"case": {"seeds": (1, 2, np.float64("nan"))}},
                                                          "spec.case.seeds[2]"),
])
def test_a_rejected_value_is_named_by_its_place(bad, place):
    # the place is gathered on the way out of the walk, not built for every value on the way in
    with pytest.raises(ConfigError) as err:
        key_for(bad)
    assert err.value.field == place


def test_spec_must_be_a_mapping():
    with pytest.raises(ConfigError):
        key_for([1, 2])  # type: ignore[arg-type]


BAD_KEYS = ["../../etc/passwd", "abc", "g" * 64, "A" * 64, "0" * 63, "0" * 65, "0" * 63 + "/",
            "../" + "0" * 61, "", None, 123, "0" * 64 + "\n"]


@pytest.mark.parametrize("bad", BAD_KEYS, ids=repr)
def test_invalid_keys_rejected_before_any_filesystem_call(store, monkeypatch, bad):
    def boom(*a, **k):
        raise AssertionError(f"filesystem touched with key {bad!r}")

    with pytest.raises(ConfigError, match="key"):
        validate_key(bad)
    calls = [lambda: store.get(bad), lambda: store.contains(bad), lambda: store.path_of(bad),
             lambda: store.put(bad, {"x": np.zeros(2)}), lambda: store.delete(bad)]
    for call in calls:
        with monkeypatch.context() as m:
            for name in ("open", "stat", "lstat", "mkdir", "makedirs", "rename", "replace", "scandir",
                         "listdir", "unlink", "access"):
                m.setattr(os, name, boom)
            with pytest.raises(ConfigError):
                call()
