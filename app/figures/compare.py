"""A vs B overlaid: two closed-loop TLAC parameter sets and the baseline on the extreme-load
exceedance curves, the energy loss per wind speed, the lifetime DELs and one case's time series.

Each builder takes :class:`Overlay` entries (role "A" or "B", the legend name, a tlac_core result)
and the baseline's result; the baseline, A and B keep one colour and marker each in every figure
(:data:`SET_STYLE`) and one legend entry per set.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from app.figures.closed_loop import partner_case
from app.figures.common import FigureData, case_label, check_case, column, label_of, to_display
from app.figures.exceedance import EXCEEDANCE_CHANNELS
from app.figures.theme import COLORS, apply
from tlac_core.analysis.fatigue import WOEHLER_EXPONENTS
from tlac_core.analysis.runs import RunData
from tlac_core.schema import ConfigError

__all__ = ["Overlay", "SET_STYLE", "TIMESERIES_CHANNELS", "DEL_LABELS", "compare_exceedance", "compare_energy",
           "compare_dels", "compare_timeseries"]


class Overlay(NamedTuple):
    role: str  #: "A" or "B"
    name: str  #: legend name: "A · setup <digest> (q 0.95 / p_lim 0.6)"
    value: Any  #: the tlac_core result this figure draws of the set


#: role -> colour, line dash and marker: baseline blue, A vermillion, B bluish green (Okabe-Ito),
#: told apart in greyscale by the dash and the marker as well
SET_STYLE = {
    "baseline": dict(color=COLORS["baseline"], dash="solid", symbol="circle"),
    "A": dict(color=COLORS["tlac"], dash="solid", symbol="triangle-up"),
    "B": dict(color="#009E73", dash="dash", symbol="square"),
}
#: channels the time series picker offers: key -> (label, display unit)
TIMESERIES_CHANNELS = {
    "tower_base_fa": ("tower-bottom fore-aft M<sub>x,t</sub>", "MN m"),
    "blade_root_moop_1": ("blade-1 root flap M<sub>oop,1</sub>", "MN m"),
    "shaft_resultant": ("shaft resultant moment", "MN m"),
    "power_electrical": ("electrical power P<sub>el</sub>", "MW"),
    "power_setpoint": ("power set-point P<sub>sp</sub>", "-"),
    "pitch": ("pitch angle", "deg"),
    "rotor_speed": ("rotor speed", "rpm"),
    "generator_torque": ("generator torque (HSS)", "kN m"),
    "u_eff": ("rotor-average wind U<sub>eff</sub>", "m/s"),
}
#: fatigue channel -> label with its Woehler exponent
DEL_LABELS = {
    "tower_fa": f"tower-bottom fore-aft (m = {WOEHLER_EXPONENTS['tower_fa']:g})",
    "blade_flap": f"blade-root flap (m = {WOEHLER_EXPONENTS['blade_flap']:g})",
    "shaft": f"main-shaft bending (m = {WOEHLER_EXPONENTS['shaft']:g})",
}
_ROLES = ("A", "B")


def _check(overlays: Sequence[Overlay]) -> list[Overlay]:
    out = list(overlays)
    if not out or any(o.role not in _ROLES for o in out) or len({o.role for o in out}) != len(out):
        raise ConfigError("overlays", [o.role for o in out], "one or two sets with roles 'A' and 'B'")
    return out


def _mnm(x) -> np.ndarray:
    return to_display(x, "N m", "MN m")[0]


def _plain(label: str) -> str:
    return label.replace("<sub>", "").replace("</sub>", "")


def compare_exceedance(baseline: Mapping[str, Any], overlays: Sequence[Overlay],
                       changes: Mapping[str, pd.DataFrame] | None = None) -> FigureData:
    """One panel per load channel: the fitted exceedance curve (line) and block maxima (markers)
    of the baseline, A and B; ``changes`` (role -> analysis.exceedance.compare table) writes each
    set's fitted load change at its probabilities on the panel.

    ``baseline`` and every overlay's value: channel -> ExceedanceCurve. Data (long): ``role``,
    ``set``, ``channel``, ``kind`` ("fit" or "empirical"), ``probability``, ``load_MNm``."""
    overlays = _check(overlays)
    channels = [c for c in EXCEEDANCE_CHANNELS if c in baseline and all(c in o.value for o in overlays)]
    if not channels:
        raise ConfigError("curves", sorted(baseline), "exceedance curves of a channel all sets share")
    fig = make_subplots(rows=1, cols=len(channels), horizontal_spacing=0.06,
                        subplot_titles=[label_of(c) for c in channels])
    frames = []
    entries = [("baseline", "baseline", baseline)] + [(o.role, o.name, o.value) for o in overlays]
    for col, c in enumerate(channels, start=1):
        for role, name, curves in entries:
            st, cv = SET_STYLE[role], curves[c]
            fig.add_trace(go.Scatter(
                x=_mnm(cv.fitted), y=cv.p_grid, mode="lines", name=name, legendgroup=role, showlegend=col == 1,
                line=dict(color=st["color"], dash=st["dash"], width=2),
                hovertemplate=f"{role} fit: %{{x:.3f}} MN m exceeded with p = %{{y:.3g}}<extra></extra>"),
                row=1, col=col)
            fig.add_trace(go.Scatter(
                x=_mnm(cv.values), y=cv.probability, mode="markers", name=f"{name} block maxima",
                legendgroup=role, showlegend=False,
                marker=dict(color=st["color"], symbol=st["symbol"], size=6, line=dict(color="white", width=0.5)),
                hovertemplate=f"{role}: %{{x:.3f}} MN m, p = %{{y:.3g}}<extra></extra>"), row=1, col=col)
            frames += [pd.DataFrame({"role": role, "set": name, "channel": c, "kind": "fit",
                                     "probability": cv.p_grid, "load_MNm": _mnm(cv.fitted)}),
                       pd.DataFrame({"role": role, "set": name, "channel": c, "kind": "empirical",
                                     "probability": cv.probability, "load_MNm": _mnm(cv.values)})]
        fig.update_xaxes(title_text="load [MN m]", row=1, col=col)
        fig.update_yaxes(type="log", exponentformat="power", showexponent="all", dtick=1, row=1, col=col,
                         title_text="exceedance probability per 100 s segment [-]" if col == 1 else None)
        lines = []
        for role in _ROLES:
            table = (changes or {}).get(role)
            if table is None:
                continue
            for r in table[table["channel"] == c].itertuples():
                lines.append(f"{role}: {r.change_percent:+.1f} % at p = {r.probability:g}")
        if lines:
            axis = "" if col == 1 else str(col)
            fig.add_annotation(text="vs baseline<br>" + "<br>".join(lines), xref=f"x{axis} domain",
                               yref=f"y{axis} domain", x=0.02, y=0.02, xanchor="left", yanchor="bottom",
                               align="left", bgcolor="rgba(255,255,255,0.85)", bordercolor=COLORS["grid"],
                               borderwidth=1)
    apply(fig, "Extreme-load exceedance: baseline, A and B", height=520, panel_titles=True, legend_rows=2)
    caption = ("Per load, each set's fitted extreme-value curve (line) and its block maxima (markers), "
               "exceedance probability per 100 s segment on a log axis; further left is a lower extreme load at "
               "the same probability. The box gives each set's fitted load change against the baseline.")
    return FigureData(fig, pd.concat(frames, ignore_index=True), caption)


def compare_energy(overlays: Sequence[Overlay],
                   title: str = "Energy loss per wind speed: A and B against the baseline") -> FigureData:
    """Energy loss [%] of A and B (or of one set, the Energy tab's chart) against the baseline
    per wind speed, one panel per DLC (NTM, ETM); the baseline is the 0 % line (the losses are
    measured against it).

    Overlay values: analysis.energy.EnergyLoss. Data: ``role``, ``set``, ``dlc``, ``model``,
    ``wind_speed_mps``, ``n_cases``, ``energy_baseline_MWh``, ``energy_tlac_MWh``, ``loss_MWh``,
    ``loss_percent``."""
    overlays = _check(overlays)
    models = [m for m in ("NTM", "ETM") if any((o.value.by_wind_speed["model"] == m).any() for o in overlays)]
    if not models:
        raise ConfigError("energy", "no NTM or ETM rows", "energy losses per wind speed of NTM or ETM cases")
    titles = {"NTM": "NTM (DLC 1.2)", "ETM": "ETM (DLC 1.3)"}
    fig = make_subplots(rows=1, cols=len(models), horizontal_spacing=0.08,
                        subplot_titles=[titles[m] for m in models])
    frames = []
    for col, model in enumerate(models, start=1):
        for o in overlays:
            st = SET_STYLE[o.role]
            t = o.value.by_wind_speed
            t = t[t["model"] == model].sort_values("wind_speed")
            fig.add_trace(go.Scatter(
                x=t["wind_speed"], y=t["loss_percent"], mode="lines+markers", name=o.name, legendgroup=o.role,
                showlegend=col == 1, line=dict(color=st["color"], dash=st["dash"], width=2),
                marker=dict(symbol=st["symbol"], size=8, color=st["color"]),
                hovertemplate=f"{o.role}: %{{y:.3g}} % at %{{x:g}} m/s<extra></extra>"), row=1, col=col)
            frames.append(pd.DataFrame({
                "role": o.role, "set": o.name, "dlc": t["dlc"].to_numpy(), "model": model,
                "wind_speed_mps": t["wind_speed"].to_numpy(float), "n_cases": t["n_cases"].to_numpy(),
                "energy_baseline_MWh": to_display(t["energy_baseline"], "J", "MWh")[0],
                "energy_tlac_MWh": to_display(t["energy_tlac"], "J", "MWh")[0],
                "loss_MWh": to_display(t["loss"], "J", "MWh")[0], "loss_percent": t["loss_percent"].to_numpy(float)}))
        fig.add_hline(y=0.0, line=dict(color=SET_STYLE["baseline"]["color"], width=1.5, dash="dot"), row=1, col=col)
        fig.update_xaxes(title_text="wind speed [m/s]", row=1, col=col)
        fig.update_yaxes(title_text="energy loss vs baseline [%]" if col == 1 else None, tickformat=".3~g",
                         ticksuffix=" %", row=1, col=col)
    fig.add_trace(go.Scatter(x=[None], y=[None], mode="lines", name="baseline (the 0 % reference)",
                             legendgroup="baseline", line=dict(color=SET_STYLE["baseline"]["color"], dash="dot")),
                  row=1, col=1)
    apply(fig, title, height=440, panel_titles=True, legend_rows=2)
    caption = ("Energy lost against the baseline over the post-transient time of the cases at each wind speed, "
               "in % of the baseline's energy (positive: energy lost); the dotted line is the baseline itself.")
    return FigureData(fig, pd.concat(frames, ignore_index=True), caption)


def compare_dels(overlays: Sequence[Overlay]) -> FigureData:
    """Lifetime-weighted 1 Hz damage-equivalent loads [MN m] of the baseline, A and B, one panel
    per fatigue channel, each bar of A and B labelled with its change against the baseline.

    Overlay values: analysis.fatigue.FatigueChange (its ``baseline`` DELs are the baseline's;
    the first set's are drawn). Data: ``channel``, ``role``, ``set``, ``del_MNm``,
    ``change_percent`` (NaN for the baseline)."""
    overlays = _check(overlays)
    base = overlays[0].value.baseline
    channels = [c for c in DEL_LABELS if c in base and all(c in o.value.tlac for o in overlays)]
    if not channels:
        raise ConfigError("dels", sorted(base), "DELs of a fatigue channel all sets share")
    fig = make_subplots(rows=1, cols=len(channels), horizontal_spacing=0.07,
                        subplot_titles=[DEL_LABELS[c] for c in channels])
    rows = []
    entries = [("baseline", "baseline", base, None)] + [(o.role, o.name, o.value.tlac, o.value.change_pct)
                                                         for o in overlays]
    for col, c in enumerate(channels, start=1):
        for role, name, dels, change in entries:
            value = float(_mnm(dels[c]))
            pct = None if change is None else float(change[c])
            fig.add_trace(go.Bar(
                x=[role], y=[value], name=name, legendgroup=role, showlegend=col == 1,
                marker=dict(color=SET_STYLE[role]["color"]),
                text=[f"{value:.3g}" + ("" if pct is None else f"<br>{pct:+.3g} %")], textposition="outside",
                hovertemplate=f"{role}: %{{y:.4g}} MN m<extra></extra>"), row=1, col=col)
            rows.append({"channel": c, "role": role, "set": name, "del_MNm": value,
                         "change_percent": np.nan if pct is None else pct})
        top = max(r["del_MNm"] for r in rows if r["channel"] == c)
        fig.update_yaxes(title_text="lifetime DEL, 1 Hz [MN m]" if col == 1 else None, range=[0, 1.25 * top],
                         row=1, col=col)
    apply(fig, "Lifetime damage-equivalent loads: baseline, A and B", height=440, panel_titles=True,
          legend_rows=2, barmode="overlay")
    caption = ("Rainflow DELs at 1 Hz equivalent cycles of the NTM cases, weighted over the wind-speed bins by "
               "the Rayleigh distribution of the turbine class; the label under each DEL of A and B is its change "
               "against the baseline (negative: less fatigue).")
    return FigureData(fig, pd.DataFrame(rows), caption)


def compare_timeseries(baseline: RunData, overlays: Sequence[Overlay], case: int,
                       channel: str = "tower_base_fa") -> FigureData:
    """Baseline case ``case`` and the same case of A and B (matched on model, wind speed, seed
    and direction): ``channel`` over time, in the display unit of :data:`TIMESERIES_CHANNELS`;
    a set without the channel (the baseline has no P_sp) is left out.

    Overlay values: the sets' TLAC RunData. Data: ``time_s`` and ``<role>_<channel>_<unit>``."""
    overlays = _check(overlays)
    if channel not in TIMESERIES_CHANNELS:
        raise ConfigError("channel", channel, "one of " + ", ".join(TIMESERIES_CHANNELS))
    i = check_case(baseline.n_cases, case)
    label, disp = TIMESERIES_CHANNELS[channel]
    t = baseline.time
    data: dict[str, np.ndarray] = {"time_s": t}
    fig = go.Figure()
    entries = [("baseline", "baseline", baseline, i)] + [(o.role, o.name, o.value, partner_case(baseline, o.value, i))
                                                         for o in overlays]
    for role, name, runs, k in entries:
        if not runs.has(channel):
            continue
        if runs.time.shape != t.shape or not np.allclose(runs.time, t):
            raise ConfigError(f"{role}.time", f"{runs.time.size} samples", f"the baseline's grid ({t.size})")
        si = runs.units.get(channel, ("-", ""))[0]
        values, unit = to_display(runs[channel][k], si, disp)
        st = SET_STYLE[role]
        fig.add_trace(go.Scatter(x=t, y=values, mode="lines", name=name, legendgroup=role,
                                 line=dict(color=st["color"], dash=st["dash"], width=1.4),
                                 hovertemplate=f"{role}: %{{y:.4g}} {unit}<extra></extra>"))
        data[column(f"{role}_{channel}", unit)] = values
    if len(fig.data) == 0:
        raise ConfigError("channel", channel, "a channel the runs hold")
    transient = float(baseline.cases["transient"].iloc[i])
    if transient > 0:
        fig.add_vrect(x0=float(t[0]), x1=transient, fillcolor=COLORS["transient"], line_width=0, layer="below")
    fig.update_xaxes(title_text="time [s]")
    fig.update_yaxes(title_text=f"{label} [{disp}]", range=[0.0, 1.05] if channel == "power_setpoint" else None)
    case_name = case_label(baseline.cases, i)
    apply(fig, f"{_plain(label)}, {case_name}: baseline, A and B", height=440, legend_rows=2,
          hovermode="x unified")
    caption = (f"{case_name}: {_plain(label)} of the baseline and of the same case run with A and B, on one time "
               "axis; the grey band is the discarded start-up transient.")
    return FigureData(fig, pd.DataFrame(data), caption)
