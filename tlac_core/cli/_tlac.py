"""Shared by the TLAC sub-commands: reading parameter files and running the TLAC workflow."""

from __future__ import annotations

from pathlib import Path

from tlac_core.schema import ConfigError, load_toml


def load_params(path: str | None):
    """TLAC parameters from a TOML file (keys of TlacParams, top level or in a [tlac] table), or
    the defaults."""
    import tomllib

    from tlac_core.control.tlac import TlacParams

    if path is None:
        return TlacParams()
    p = Path(path)
    if not p.is_file():
        raise ConfigError("--params", path, "an existing TOML file")
    text = p.read_text(encoding="utf-8")
    try:
        section = "tlac" if "tlac" in tomllib.loads(text) else None
    except tomllib.TOMLDecodeError as err:
        raise ConfigError("--params", path, f"valid TOML ({err})") from None
    return load_toml(TlacParams, text, section=section)


def baseline_setup(args):
    from tlac_core.control.baseline import load_controller
    from tlac_core.simulation.setup import default_setup
    from tlac_core.turbine.definition import load_turbine

    return default_setup(turbine=load_turbine(getattr(args, "turbine", None)),
                         controller=load_controller(getattr(args, "controller_file", None)))
