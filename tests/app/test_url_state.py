"""The panel's values in the URL (app.services.url_state, app.views.url_state): a link reads back
to the set it was written from, and everything a link may carry that the panel would refuse is
refused by name (field, value, what is allowed) and replaced by its default."""

from __future__ import annotations

from urllib.parse import quote

import pytest
from dash import no_update
from dash.exceptions import PreventUpdate

from app import ids
from app.services import PANEL_ORDER, default_values, preset_values
from app.services.url_state import MAX_QUERY_CHARS, decode_state, encode_state
from app.views import url_state

ID_LIST = [ids.param(n) for n in PANEL_ORDER]
#: a set in which every field differs from its default (all within their ranges)
CHANGED = {"quantile": 0.95, "population": "ntm", "statistics": "std", "p_lim": 0.65, "ub_mode": "absolute",
           "ub_factor": 2.25, "ub_mean": 0.0123, "ub_std": 0.045, "t_bs": 45.5, "t_bl": 900.0, "cutoff": 0.035,
           "u_lb": 9.5, "u_ub": 18.0, "strategy": "speed", "rate_limit": 0.05, "long_buffer": False,
           "long_hysteresis": 0.8, "long_pitch_gain": 1.7}


def _controls(values: dict) -> list:
    return [(["on"] if values[n] else []) if n == "long_buffer" else values[n] for n in PANEL_ORDER]


def test_every_field_differs_from_its_default_in_the_changed_set():
    assert sorted(CHANGED) == sorted(PANEL_ORDER)
    assert all(CHANGED[n] != v for n, v in default_values().items())


@pytest.mark.parametrize("values", [default_values(), CHANGED, preset_values("paper")], ids=["default", "changed",
                                                                                             "paper"])
@pytest.mark.parametrize("mode", ["held-out", "in-sample"])
def test_a_link_reads_back_to_the_set_it_was_written_from(values, mode):
    state = decode_state(encode_state(values, mode))
    assert state.errors == () and state.given
    assert state.values == values and state.mode == mode
    assert all(type(state.values[n]) is type(v) for n, v in values.items() if v is not None)


def test_a_link_without_parameters_gives_the_defaults_silently():
    for search in (None, "", "?"):
        state = decode_state(search)
        assert state.values == default_values() and state.mode == "held-out" and state.errors == ()
        assert not state.given


def test_a_partial_link_sets_its_fields_and_keeps_the_defaults_for_the_rest():
    state = decode_state("?p_lim=0.7&strategy=speed&cutoff=0.05&long_buffer=false")
    assert state.errors == ()
    assert state.values == {**default_values(), "p_lim": 0.7, "strategy": "speed", "cutoff": 0.05,
                            "long_buffer": False}


@pytest.mark.parametrize("query, field, shown, allowed", [
    ("quantile=1.5", "quantile", "1.5", "a number >= 0.5 and <= 0.999"),
    ("p_lim=0.1", "p_lim", "0.1", "a number >= 0.3 and <= 1"),
    ("t_bs=abc", "t_bs", "'abc'", "a number >= 5 s and <= 600 s"),
    ("u_lb=nan", "u_lb", "'nan'", "a number >= 3 m/s and <= 25 m/s"),
    ("u_lb=inf", "u_lb", "'inf'", "a number >= 3 m/s and <= 25 m/s"),
    ("u_lb=" + quote("/etc/passwd"), "u_lb", "'/etc/passwd'", "a number"),
    ("population=" + quote("../../x"), "population", "'../../x'", "one of 'all', 'ntm'"),
    ("long_buffer=maybe", "long_buffer", "'maybe'", "true or false"),
    ("cutoff=2", "cutoff", "2", "<= 1 Hz"),
    ("thresholds=everything", "thresholds", "'everything'", "held-out or in-sample"),
])
def test_a_bad_value_is_refused_by_name_and_replaced_by_its_default(query, field, shown, allowed):
    state = decode_state("?p_lim=0.7&" + query if field != "p_lim" else "?" + query)
    assert len(state.errors) == 1, state.errors
    text = state.errors[0]
    assert text.startswith(f"{field}: {shown} is not accepted; allowed: ") and allowed in text, text
    expected = default_values()
    if field != "p_lim":
        expected["p_lim"] = 0.7  # the rest of the link still counts
    assert state.values == expected
    assert state.mode == "held-out"


def test_a_rule_between_fields_broken_by_the_link_falls_back_to_a_valid_set():
    state = decode_state("?u_ub=5")  # below the default u_lb = 8 m/s
    assert state.values == default_values()
    assert any(e.startswith("u_lb: 8 is not accepted; allowed: < u_ub (5 m/s)") for e in state.errors), state.errors
    assert any(e.startswith("u_ub: reset to its default 16.0") for e in state.errors)


def test_unknown_repeated_and_oversized_links_are_refused():
    state = decode_state("?colour=red&p_lim=0.7&p_lim=0.9")
    assert state.values["p_lim"] == 0.7
    assert any(e.startswith("'colour': not a parameter of the panel") for e in state.errors)
    assert any(e.startswith("p_lim: given twice") for e in state.errors)
    huge = decode_state("?p_lim=0.7&x=" + "a" * MAX_QUERY_CHARS)
    assert huge.values == default_values() and "at most 2048" in huge.errors[0]
    many = decode_state("?" + "&".join(f"k{i}=1" for i in range(200)))
    assert many.values == default_values() and "too many parameters" in many.errors[0]
    long_value = decode_state("?t_bs=" + "1" * 100)
    assert long_value.values == default_values() and long_value.errors[0].startswith("t_bs: '1111")


def test_restore_sets_the_controls_from_the_link_and_says_what_was_refused():
    current = _controls(default_values())
    vals, cut, mode, msg, restored = url_state.restore("?p_lim=0.7&cutoff=0.05&quantile=2&thresholds=in-sample",
                                                       ID_LIST, current, "auto", "held-out")
    assert vals[PANEL_ORDER.index("p_lim")] == 0.7 and vals[PANEL_ORDER.index("quantile")] == 0.8
    assert vals[PANEL_ORDER.index("cutoff")] == 0.05 and cut == "value" and mode == "in-sample" and restored
    assert "quantile: 2 is not accepted" in str(msg.children)
    with pytest.raises(PreventUpdate):  # the Location has not read the address yet
        url_state.restore(None, ID_LIST, current, "auto", "held-out")
    # the panel already shows the link's set (after url-out wrote it): nothing changes
    vals, cut, mode, msg, restored = url_state.restore(encode_state(default_values()), ID_LIST, current, "auto",
                                                       "held-out")
    assert vals == [no_update] * len(PANEL_ORDER) and cut is no_update and mode is no_update and msg == ""
    vals, *_ = url_state.restore("", ID_LIST, current, "auto", "held-out")  # no link: the panel's own state
    assert vals == [no_update] * len(PANEL_ORDER)


def test_the_url_is_written_only_after_the_page_has_read_it():
    data = {"values": {**default_values(), "p_lim": 0.7}}
    with pytest.raises(PreventUpdate):
        url_state.url_of(data, "held-out", False)
    assert url_state.url_of(data, "in-sample", True) == encode_state(data["values"], "in-sample")
    assert "p_lim=0.7&" in url_state.url_of(data, None, True)
