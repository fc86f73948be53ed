"""Shared by the TLAC sub-commands: reading parameter files and running the TLAC workflow."""

from __future__ import annotations

from pathlib import Path

from tlac_core.schema import ConfigError, from_dict, to_dict


def add_preset_args(p) -> None:
    from tlac_core.control.tlac import PRESETS

    p.add_argument("--preset", default="default", choices=tuple(PRESETS),
                   help="named TLAC parameter set (default: default); --params keys override it")


def add_threshold_args(p) -> None:
    p.add_argument("--thresholds", default="held-out", choices=("held-out", "in-sample"),
                   help="fit thresholds on the held-out threshold set (default; seeds disjoint from the set's) "
                   "or in-sample on the evaluated cases themselves (optimistic)")


def load_params(path: str | None, preset: str = "default"):
    """TLAC parameters: the ``preset``'s, with the keys of a TOML file (keys of TlacParams, top
    level or in a [tlac] table) on top."""
    import tomllib

    from tlac_core.control.tlac import TlacParams
    from tlac_core.control.tlac import preset as named

    base = named(preset)
    if path is None:
        return base
    p = Path(path)
    if not p.is_file():
        raise ConfigError("--params", path, "an existing TOML file")
    text = p.read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError("--params", path, f"valid TOML ({err})") from None
    section = "tlac" if "tlac" in data else None
    if section and not isinstance(data["tlac"], dict):
        raise ConfigError("--params", path, "a [tlac] table")
    return from_dict(TlacParams, {**to_dict(base), **(data[section] if section else data)}, path=section or "")


def baseline_setup(args):
    from tlac_core.control.baseline import load_controller
    from tlac_core.simulation.setup import default_setup
    from tlac_core.turbine.definition import load_turbine

    return default_setup(turbine=load_turbine(getattr(args, "turbine", None)),
                         controller=load_controller(getattr(args, "controller_file", None)))
