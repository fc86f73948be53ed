"""The panel's preset buttons, the current-preset note, and the in-sample label of the thresholds."""

from __future__ import annotations

from app import ids
from app.services import PANEL_ORDER, Services, params_digest, preset_names, values_of
from app.views import panel
from tlac_core.control.tlac import TlacParams, preset

ID_LIST = [ids.param(n) for n in PANEL_ORDER]


def _ids_in(component) -> list:
    out, stack = [], [component]
    while stack:
        c = stack.pop()
        if getattr(c, "id", None) is not None:
            out.append(c.id)
        kids = getattr(c, "children", None)
        stack.extend(kids if isinstance(kids, list) else [kids] if kids is not None and not isinstance(kids, str)
                     else [])
    return out


def test_preset_buttons_load_the_named_sets():
    assert set(preset_names()) == {"paper", "default"}
    assert {"type": ids.PRESET, "name": "paper"} in _ids_in(panel.layout())
    vals, mode, msg = panel.load_panel(ids.preset("paper"), None, ID_LIST, 1000)
    got = panel.panel_values(vals, ID_LIST, mode)
    assert got == values_of(preset("paper"))
    assert (got["ub_factor"], got["long_buffer"], got["p_lim"], got["quantile"]) == (1.05, False, 0.8, 0.8)
    assert "paper" in msg
    vals, mode, _ = panel.load_panel(ids.preset("default"), None, ID_LIST, 1000)
    assert panel.panel_values(vals, ID_LIST, mode) == values_of(TlacParams())
    vals, _, msg = panel.load_panel(ids.preset("fast"), None, ID_LIST, 1000)
    assert "preset" in msg.children and all(v is panel.no_update for v in vals)


def test_preset_note_names_the_current_set():
    def store(p):
        return {"values": values_of(p), "digest": params_digest(p)}
    assert panel.preset_note(store(preset("paper"))) == "Current set: preset 'paper'."
    assert panel.preset_note(store(TlacParams())) == "Current set: preset 'default'."
    assert "custom" in panel.preset_note(store(TlacParams(p_lim=0.7)))
    assert panel.preset_note(None) == ""


def test_thresholds_are_held_out_by_default_and_in_sample_is_labelled(tmp_path):
    svc = Services(tmp_path / "store", "reference")
    held = svc.threshold_note()
    assert held.startswith("Thresholds held out") and "seeds 101, 102, 103, 104, 105, 106" in held
    assert "8, 10, 12, 14, 16 m/s" in held and "evaluated on seeds 1, 2, 3, 4, 5, 6" in held
    note = svc.threshold_note("in-sample")
    assert "in-sample" in note and "seeds 1, 2, 3, 4, 5, 6" in note and "optimistic" in note
    card = panel.threshold_mode_control("in-sample", note)
    assert note in str(card) and "in-sample (the evaluated runs; optimistic)" in str(card)
