"""app.main.TlacDash builds a Dash app without inspect.stack(): its stand-in for Dash's
get_caller_name gives Dash's own answer, and Dash's function is back in place afterwards."""

import inspect

import dash.dash
import pytest
from dash._utils import get_caller_name

from app.main import TlacDash, _caller_name


def _both():
    def nested():
        return _caller_name(), get_caller_name()
    return nested()


@pytest.mark.parametrize("module", ["tlac_fake.module", "__main__"])
def test_the_stand_in_names_the_innermost_module_frame_as_dash_does(module):
    scope = {"__name__": module, "both": _both}
    exec(compile("names = both()", "<fake module>", "exec"), scope)  # a module-level frame named `module`
    ours, dash_s = scope["names"]
    assert ours == dash_s == module


def test_the_app_is_built_without_inspect_stack(monkeypatch):
    def stack(*_a, **_k):
        raise AssertionError("inspect.stack() called while building the app")

    monkeypatch.setattr(inspect, "stack", stack)
    app = TlacDash(__name__)
    assert app.config.name == __name__
    assert dash.dash.get_caller_name is get_caller_name  # restored for any other Dash app
