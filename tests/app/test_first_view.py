"""The page's first view needs no callback: the layout comes with the default set's replay
preview, starts the case pickers on its top case and comes with the first tab's figures drawn;
the preview's call leaves the params store alone when it holds the set. (The browser side, that
no figure callback runs at load: test_browser.py.)"""

from __future__ import annotations

import json

from dash import no_update

from app import ids, layout
from app.ids import Ids
from app.services import default_values
from app.services.params import check_params
from app.views import estimation, preview
from app.views.panel import params_store
from tests.app.test_callbacks import ID_LIST, READY, panel_of


def _components(page) -> dict:
    """id -> props of every component of a layout (its to_plotly_json tree)."""
    out, todo = {}, [json.loads(json.dumps(page.to_plotly_json(), default=lambda o: o.to_plotly_json()))]
    while todo:
        node = todo.pop()
        if isinstance(node, dict):
            if isinstance(node.get("props"), dict) and isinstance(node["props"].get("id"), str):
                out[node["props"]["id"]] = node["props"]
            todo.extend(node.values())
        elif isinstance(node, list):
            todo.extend(node)
    return out


def test_the_page_starts_on_the_top_case_with_the_first_tab_drawn(actx):
    """What the page's first callbacks used to set comes with the page, as the callbacks set it:
    the preview of the default set, the pickers on its top case (the default-case store saying
    so) and the first tab's figures drawn for it. Dash's check-only build (settle=False) computes
    and draws nothing."""
    from app.services.case_ranking import top_case

    params = check_params(default_values()).params
    top = top_case(actx.svc, params)
    assert top != 0  # else the start case could not be told from the first one
    page = _components(layout.shell(actx))
    assert page[Ids.EST_CASE]["value"] == page[Ids.CL_CASE]["value"] == page[Ids.CMP_CASE]["value"] == top
    assert page[Ids.CASE_AUTO]["data"] == {"cl": top, "est": top}
    drawn = estimation.update(actx.svc, "estimation", READY, None, top)
    for k, name in enumerate(ids.VIEWS[ids.FIRST_TAB]):
        figure = page[ids.graph(name)]["figure"]
        assert figure["data"] and figure == json.loads(drawn[3 * k].to_json()), name
        assert page[ids.caption(name)]["children"] == drawn[3 * k + 1], name
    assert actx.svc.case_labels()[top] in page[ids.graph("estimation-timeseries")]["figure"]["layout"]["title"]["text"]
    kpis, figure, caption, config = preview.update_preview(actx.svc, params_store(params), READY)
    boxes = json.loads(json.dumps([b.to_plotly_json() for b in kpis], default=lambda o: o.to_plotly_json()))
    assert page[Ids.KPI]["children"] == boxes and "%" in json.dumps(boxes)
    assert page[ids.graph("replay-summary")]["figure"] == json.loads(figure.to_json()) and figure.data
    assert page[ids.caption("replay-summary")]["children"] == caption
    assert page[ids.graph("replay-summary")]["config"] == config
    check = _components(layout.shell(actx, settle=False))
    assert check[Ids.EST_CASE]["value"] == 0 and check[Ids.CASE_AUTO].get("data") is None
    assert all(check[ids.graph(n)]["figure"]["data"] == [] for n in ("replay-summary", *ids.VIEWS[ids.FIRST_TAB]))
    assert "%" not in json.dumps(check[Ids.KPI]["children"])


def test_the_preview_leaves_the_params_store_alone_when_it_holds_the_set(actx):
    """The page's first preview call writes nothing downstream (the views depending on the set
    would all run again); a changed set is written."""
    from app.services.params import check_params

    vals, mode = panel_of(default_values())
    same = params_store(check_params(default_values()).params)
    assert preview.preview_from_panel(actx.svc, vals, ID_LIST, mode, READY, current=same)[-1] is no_update
    vals, mode = panel_of({**default_values(), "quantile": 0.9})
    out = preview.preview_from_panel(actx.svc, vals, ID_LIST, mode, READY, current=same)[-1]
    assert out["values"]["quantile"] == 0.9 and out != same
