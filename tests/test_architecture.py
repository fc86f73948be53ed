"""The one-way flow of DESIGN.md section 2, checked by reading every import statement.

config -> wind -> turbine/control/estimation -> simulation -> store -> analysis -> cli -> app.
A module may import only from its own layer or layers to its left; tlac_core never imports
dash or plotly.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

LAYERS = {
    "tlac_core.schema": 0,
    "tlac_core.config": 0,
    "tlac_core.paths": 0,
    "tlac_core._numba_cache": 0,
    "tlac_core._jit": 0,
    "tlac_core._hermite": 0,
    "tlac_core.wind": 1,
    "tlac_core.turbine": 2,
    "tlac_core.turbines": 2,
    "tlac_core.control": 2,
    "tlac_core.estimation": 2,
    "tlac_core.simulation": 3,
    "tlac_core.store": 4,
    "tlac_core.io": 4,
    "tlac_core.analysis": 5,
    "tlac_core.workflow": 5.5,
    "tlac_core.cli": 6,
    "app": 7,
}
# wetb (GPL-3.0) and openfast_io are test-time oracles of tlac_core.io, never runtime dependencies
FORBIDDEN_IN_CORE = ("dash", "plotly", "flask", "wetb", "openfast_io")


def layer_of(module: str) -> int | None:
    best = None
    for prefix, rank in LAYERS.items():
        if module == prefix or module.startswith(prefix + "."):
            if best is None or len(prefix) > len(best[0]):
                best = (prefix, rank)
    return None if best is None else best[1]


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append((node.lineno, node.module))
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "import_module":
            arg = node.args[0] if node.args else None
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                found.append((node.lineno, arg.value))
            elif isinstance(arg, ast.JoinedStr) and isinstance(arg.values[0], ast.Constant):
                found.append((node.lineno, arg.values[0].value.rstrip(".")))
    return found


SOURCES = sorted(p for pkg in ("tlac_core", "app") for p in (ROOT / pkg).rglob("*.py"))


def test_every_module_has_a_layer():
    assert SOURCES, "no sources found"
    unplaced = [module_name(p) for p in SOURCES if layer_of(module_name(p)) is None
                and module_name(p) != "tlac_core"]
    assert unplaced == []


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_flow_one_way(path):
    mod = module_name(path)
    own = layer_of(mod)
    bad = []
    for line, name in imports_of(path):
        top = name.split(".")[0]
        if mod.startswith("tlac_core") and top in FORBIDDEN_IN_CORE:
            bad.append(f"line {line}: {name} (tlac_core must not import {top})")
        target = layer_of(name)
        if own is not None and target is not None and target > own:
            bad.append(f"line {line}: {name} (layer {target}) from {mod} (layer {own})")
    assert bad == []


def test_checker_catches_violations(tmp_path):
    """The checker itself: an upward import and a dash import are both seen."""
    src = tmp_path / "m.py"
    src.write_text("import dash\nfrom tlac_core.analysis import x\n")
    names = [n for _, n in imports_of(src)]
    assert names == ["dash", "tlac_core.analysis"]
    assert layer_of("tlac_core.analysis.exceedance") > layer_of("tlac_core.wind.mann")


APP_DOORS = ("app.services", "app.cli")  # the app's only doors to tlac_core
FIGURE_IMPORTS = ("tlac_core.analysis", "tlac_core.schema", "tlac_core.control.tlac")  # result types, units


@pytest.mark.parametrize("path", [p for p in SOURCES if module_name(p).startswith("app")],
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_app_reaches_tlac_core_only_through_its_services(path):
    """Views, layout, jobs and main never import tlac_core; figure builders only its result
    types and units (no store, simulation or maths); services and the CLI are the doors."""
    mod = module_name(path)
    if any(mod == d or mod.startswith(d + ".") for d in APP_DOORS):
        return
    allowed = FIGURE_IMPORTS if mod.startswith("app.figures") else ()
    bad = [f"line {line}: {name}" for line, name in imports_of(path)
           if name.split(".")[0] == "tlac_core" and not any(name == a or name.startswith(a + ".") for a in allowed)]
    assert bad == []
    if mod.startswith("app.figures"):
        assert not [n for _, n in imports_of(path) if n.split(".")[0] == "dash"], "figure builders import no Dash"
