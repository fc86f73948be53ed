"""The page's first view needs no callback: the layout starts the case pickers on the default
set's top case and comes with the first tab's figures drawn; the preview's first call starts
nothing downstream. (The browser side, that no figure callback runs at load: test_browser.py.)"""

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
    """What the page's first callbacks used to set comes with the page: the pickers on the default
    set's top case (the default-case store saying so) and the first tab's figures drawn for it,
    as its callback draws them. Dash's check-only build (settle=False) computes and draws nothing."""
    from app.services.case_ranking import top_case

    top = top_case(actx.svc, check_params(default_values()).params)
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
    check = _components(layout.shell(actx, settle=False))
    assert check[Ids.EST_CASE]["value"] == 0 and check[Ids.CASE_AUTO].get("data") is None
    assert all(check[ids.graph(n)]["figure"]["data"] == [] for n in ids.VIEWS[ids.FIRST_TAB])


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
