"""The case picker: the ranking of a hand-built table, the per-case table against quantities
computed here from the raw channels, and its callbacks (default case followed until a case is
picked by hand, the jump buttons, the ranked table)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
from dash import no_update
from dash.exceptions import PreventUpdate

from app import ids
from app.services import Services
from app.services.case_ranking import case_table, rank_cases, ranking_basis, top_case
from app.views import case_picker
from app.views.panel import params_store

READY = {"ready": True, "missing": 0, "total": 8}
NAN = float("nan")


def _table(closed=(NAN,) * 5, tower=(NAN,) * 5) -> pd.DataFrame:
    return pd.DataFrame({
        "case": range(5), "label": list("abcde"),
        "derated_replay": [0.10, 0.50, 0.00, 0.50, 0.30],
        "derated_closed": list(closed),
        "tower_fa_change_pct": list(tower), "blade_flap_change_pct": [NAN] * 5, "shaft_change_pct": [NAN] * 5,
        "energy_loss_pct": [NAN] * 5})


# ----------------------------------------------------------------------------- ranking
def test_derated_ranking_of_a_hand_built_table_uses_the_replay_before_a_run():
    ranked = rank_cases(_table(), "derated")
    # 0.5 (b), 0.5 (d: a tie keeps the set's order), 0.3 (e), 0.1 (a), 0.0 (c)
    assert list(ranked["label"]) == ["b", "d", "e", "a", "c"]
    assert list(ranked["rank"]) == [1, 2, 3, 4, 5]
    assert ranking_basis(_table(), "derated") == "derated_replay"


def test_derated_ranking_uses_the_closed_loop_once_every_case_ran():
    closed = (0.20, 0.40, 0.05, 0.60, 0.0)
    ranked = rank_cases(_table(closed=closed), "derated")
    assert list(ranked["label"]) == ["d", "b", "a", "c", "e"]
    assert ranking_basis(_table(closed=closed), "derated") == "derated_closed"
    # one case without its closed-loop run: the whole ranking stays on the replay
    partial = rank_cases(_table(closed=(0.2, 0.4, NAN, 0.6, 0.0)), "derated")
    assert list(partial["label"]) == ["b", "d", "e", "a", "c"]


def test_load_ranking_orders_by_the_size_of_the_change_and_puts_missing_values_last():
    ranked = rank_cases(_table(tower=(-2.0, 5.0, NAN, -7.5, 0.5)), "tower_fa")
    # |-7.5| > |5| > |-2| > |0.5|; the case without a value last, unranked
    assert list(ranked["label"]) == ["d", "b", "a", "e", "c"]
    assert list(ranked["rank"]) == [1, 2, 3, 4, 0]


def test_an_unknown_ranking_is_refused_with_the_choices():
    with pytest.raises(Exception, match="rank by.*derated"):
        rank_cases(_table(), "energy")


# ----------------------------------------------------------------------------- the per-case table
@pytest.fixture(scope="module")
def svc(env):
    return Services(env.cache, str(env.set_file), threshold_set=str(env.thr_file), n_boot=0)


def test_before_a_run_only_the_replay_column_is_filled_and_the_top_case_derates_most(svc, env):
    table = case_table(svc, env.params)
    assert table["derated_closed"].isna().all() and table["tower_fa_change_pct"].isna().all()
    frac = svc.preview(env.params).replay.derated_fraction
    assert top_case(svc, env.params) == int(np.argmax(frac))
    assert frac[top_case(svc, env.params)] > frac[0]  # the small set's first case is not where TLAC derates most


def _post(runs, i):
    return runs.time >= runs.cases["transient"].iloc[i] - 1e-6


# ----------------------------------------------------------------------------- callbacks
def test_the_pickers_follow_the_top_case_until_one_is_picked_by_hand(svc, env):
    top = top_case(svc, env.params)
    data = params_store(env.params)
    cl, est, auto = case_picker.default_cases(svc, data, READY, 0, 0, None)  # the page's first call
    assert (cl, est, auto) == (top, top, {"cl": top, "est": top})
    # the engineer picks case 0 in the Closed-loop view; a new set moves only the Estimation case
    changed = dataclasses.replace(env.params, quantile=0.99)
    top2 = top_case(svc, changed)
    picked = 0 if top != 0 else 1
    cl, est, auto2 = case_picker.default_cases(svc, params_store(changed), READY, picked, top, auto)
    assert cl is no_update
    assert est == (no_update if top2 == top else top2)
    assert auto2 in (no_update, {"cl": top, "est": top2})
    with pytest.raises(PreventUpdate):  # no baseline: no default
        case_picker.default_cases(svc, data, {"ready": False}, 0, 0, None)


def test_a_ranking_button_shows_its_case():
    assert case_picker.jump_to(ids.case_jump(5), 1) == 5
    with pytest.raises(PreventUpdate):  # the buttons' creation (n_clicks 0) is not a click
        case_picker.jump_to(ids.case_jump(5), 0)
    with pytest.raises(PreventUpdate):
        case_picker.jump_to(None, 1)


def test_the_ranked_table_lists_every_case_with_the_shown_one_marked(svc, env):
    top = top_case(svc, env.params)
    note, table = case_picker.ranking_view(svc, params_store(env.params), "derated", top, READY)
    assert "derated time the replay predicts" in str(note)
    rows = table.children[1].children
    assert len(rows) == len(env.case_set.cases())
    assert rows[0].className == "current" and rows[0].children[-1].children.disabled
    assert case_picker.ranking_view(svc, None, "derated", 0, {"ready": False})[0].children.startswith("The ranking")


# ----------------------------------------------------------------------------- after a run (last: it stores runs)
@pytest.mark.slow
def test_after_a_run_the_columns_match_the_raw_channels(svc, env):
    svc.run_closed_loop(env.params)
    table = case_table(svc, env.params)
    cl = svc.closed_loop(env.params)
    base, tl = cl.baseline, cl.tlac
    seg = int(round(100.0 / base.dt))  # the one complete 100 s segment after the 50 s transient
    for i in range(base.n_cases):
        after = _post(tl, i)
        psp = np.asarray(tl["power_setpoint"])[i]
        assert table["derated_closed"].iloc[i] == pytest.approx(np.mean(psp[after] < 1 - 1e-9))
        i0 = int(np.argmax(_post(base, i)))
        window = slice(i0, i0 + seg)
        b = np.asarray(base["tower_base_fa"])[i, window].max()
        t = np.asarray(tl["tower_base_fa"])[i, window].max()
        assert table["tower_fa_change_pct"].iloc[i] == pytest.approx(100 * (t - b) / b, rel=1e-6, abs=1e-6)
        flap_b = max(np.asarray(base[f"blade_root_moop_{k}"])[i, window].max() for k in (1, 2, 3))
        flap_t = max(np.asarray(tl[f"blade_root_moop_{k}"])[i, window].max() for k in (1, 2, 3))
        change = 100 * (flap_t - flap_b) / flap_b
        assert table["blade_flap_change_pct"].iloc[i] == pytest.approx(change, rel=1e-6, abs=1e-6)
        e_b = np.trapezoid(np.asarray(base["power_electrical"])[i, after], tl.time[after])
        e_t = np.trapezoid(np.asarray(tl["power_electrical"])[i, after], tl.time[after])
        assert table["energy_loss_pct"].iloc[i] == pytest.approx(100 * (e_b - e_t) / e_b, rel=1e-6)
    closed = table["derated_closed"].to_numpy()
    assert top_case(svc, env.params) == int(np.argmax(closed))
    view = case_picker.ranking_view(svc, params_store(env.params), "tower_fa", 0, READY)
    assert "Ranked by the change of each case's tower-bottom fore-aft maximum" in str(view[0])
    rows = view[1].children[1].children
    order = np.argsort(-np.abs(table["tower_fa_change_pct"].to_numpy()), kind="stable")
    assert [r.children[1].children for r in rows] == list(table["label"].iloc[order])
