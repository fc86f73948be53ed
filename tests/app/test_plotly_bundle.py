"""The page's plotly.js (assets/vendor/plotly-tlac.min.js, built by assets/vendor/build-plotly.sh):
the plotly.js version the installed plotly package writes figures for, every trace type the app's
figures use, and V8's compile hint on its first line. (That the page draws every trace with it:
tests/app/test_browser.py.)"""

from __future__ import annotations

import re
from pathlib import Path

import plotly.graph_objects as go
from plotly.basedatatypes import BaseTraceType
from plotly.offline import get_plotlyjs_version

ROOT = Path(__file__).resolve().parents[2]
BUNDLE = ROOT / "assets" / "vendor" / "plotly-tlac.min.js"
REBUILD = "rebuild it: assets/vendor/build-plotly.sh"
#: V8's explicit compile hint: every function compiled while the script streams in, off the main
#: thread (measured: the page's main thread 0.2-0.3 s shorter to the first tab)
COMPILE_HINT = "//# allFunctionsCalledOnLoad"


def _banner() -> tuple[str, set[str]]:
    head = BUNDLE.read_text(encoding="utf-8")[:400].removeprefix(COMPILE_HINT + "\n")
    m = re.match(r"/\* plotly\.js v(\S+), traces: ([a-z0-9 ]+) \(", head)
    assert m, f"{BUNDLE.name} has no build banner; {REBUILD}"
    return m.group(1), set(m.group(2).split())


def trace_types_in(sources: list[Path]) -> set[str]:
    """The plotly trace types (``"scatter"``, ...) of the ``go.<Trace>(`` calls in ``sources``."""
    found = set()
    for path in sources:
        for name in re.findall(r"\bgo\.([A-Z]\w*)\(", path.read_text(encoding="utf-8")):
            cls = getattr(go, name)
            if isinstance(cls, type) and issubclass(cls, BaseTraceType):
                found.add(cls().type)
    return found


def test_the_bundle_is_the_plotly_js_of_the_installed_plotly():
    version, _ = _banner()
    expected = get_plotlyjs_version()
    assert version == expected, f"{BUNDLE.name} is plotly.js {version}, plotly writes for {expected}; {REBUILD}"
    # the version plotly.js itself reports (src/version.js), not only the banner's
    assert f'.version="{expected}"' in BUNDLE.read_text(encoding="utf-8")


def test_the_bundle_holds_every_trace_type_the_figures_use():
    used = trace_types_in(sorted((ROOT / "app").rglob("*.py")))
    assert {"scatter", "bar", "table"} <= used  # the scan finds the app's traces at all
    _, bundled = _banner()
    assert used <= bundled, f"traces {sorted(used - bundled)} are not in {BUNDLE.name}: add them to " \
                            "assets/vendor/build-plotly.sh's traces and rebuild"


def test_the_scan_sees_a_trace_type_outside_the_bundle(tmp_path):
    figure = tmp_path / "figure.py"
    figure.write_text("fig.add_trace(go.Histogram(x=x))\nfig = go.Figure(go.Scatter(y=y))\n")
    assert trace_types_in([figure]) == {"histogram", "scatter"}


def test_the_bundle_starts_with_the_compile_hint():
    # V8 reads the magic comment only at the top of the script; an edit or a build that puts anything
    # before it (a banner, a licence) leaves every function compiled lazily on the main thread again
    first = BUNDLE.read_text(encoding="utf-8").split("\n", 1)[0]
    assert first == COMPILE_HINT, f"{BUNDLE.name} starts with {first[:60]!r}, not {COMPILE_HINT!r}; {REBUILD}"
