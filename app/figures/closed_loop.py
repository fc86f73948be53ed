"""Closed-loop time series of one case, baseline vs TLAC, every row on one linked time axis."""

from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from app.figures.common import (
    DERATED_BELOW,
    FigureData,
    case_label,
    check_case,
    column,
    intervals,
    shade_intervals,
    to_display,
)
from app.figures.theme import COLORS, DASH, apply
from tlac_core.analysis.energy import MATCH_KEYS
from tlac_core.analysis.runs import RunData
from tlac_core.schema import ConfigError

__all__ = ["closed_loop_timeseries", "ROWS", "partner_case"]

#: (row key, axis title, SI unit, display unit) top to bottom; rows without data are left out.
ROWS = (
    ("u_eff", "U<sub>eff</sub>", "m/s", "m/s"),
    ("delta_mean", "mean δ", "1/s", "1/s"),
    ("delta_std", "std δ", "1/s", "1/s"),
    ("power_setpoint", "P<sub>sp</sub>", "-", "-"),
    ("power_electrical", "P<sub>el</sub>", "W", "MW"),
    ("generator_torque", "Q<sub>gen</sub> HSS", "N m", "kN m"),
    ("rotor_speed", "Ω rotor", "rad/s", "rpm"),
    ("pitch", "pitch", "rad", "deg"),
    ("blade_root_moop_1", "flap M<sub>oop,1</sub>", "N m", "MN m"),
    ("tower_base_fa", "tower M<sub>x,t</sub>", "N m", "MN m"),
)
_RANK = {"actual": 1, "baseline": 2, "tlac": 3, "threshold": 4}
_RUN_STYLE = {
    "baseline": dict(color=COLORS["baseline"], width=1.3),
    "tlac": dict(color=COLORS["tlac"], width=1.3),
}


def partner_case(baseline: RunData, tlac: RunData, case: int) -> int:
    """Row of ``tlac.cases`` with the same model, wind speed, seed and direction as baseline ``case``."""
    row = baseline.cases.iloc[case]
    other = tlac.cases
    same = np.ones(len(other), bool)
    for key in MATCH_KEYS:
        if key in ("wind_speed", "direction_deg"):
            same &= np.isclose(other[key].to_numpy(float), float(row[key]))
        else:
            same &= (other[key] == row[key]).to_numpy()
    hits = np.flatnonzero(same)
    if hits.size == 0:
        raise ConfigError(
            "tlac",
            case_label(baseline.cases, case),
            "TLAC runs holding the baseline case (matched on " + ", ".join(MATCH_KEYS) + ")",
        )
    return int(hits[0])


def _line(x, y, name, group, show, style, dash="solid", hover="", **kw) -> go.Scatter:
    return go.Scatter(
        x=x,
        y=y,
        name=name,
        legendgroup=group,
        showlegend=show,
        mode="lines",
        line=dict(**style, dash=dash),
        hovertemplate=f"{hover}%{{y:.4g}}<extra>{name}</extra>",
        **kw,
    )


def _traces(key: str, si: str, disp: str, base: RunData, i: int, tlac: RunData | None, j: int | None):
    """(trace, data column, values) of one row."""
    out = []
    if key == "u_eff":  # the estimates first, the actual value drawn over them
        for run, src, k in (("baseline", base, i), ("tlac", tlac, j)):
            if src is not None and src.has("est_u_eff"):
                out.append(
                    (
                        f"{run} estimate",
                        run,
                        _RUN_STYLE[run],
                        DASH["estimated"],
                        column(f"{run}_est_u_eff", si),
                        src["est_u_eff"][k],
                    )
                )
        if base.has("u_eff"):
            out.append(
                (
                    "actual U_eff",
                    "actual",
                    dict(color=COLORS["actual"], width=1.2),
                    "solid",
                    column("u_eff", si),
                    base["u_eff"][i],
                )
            )
        return out
    if key in ("delta_mean", "delta_std"):
        if tlac is not None and tlac.has(f"tlac_{key}"):
            out.append(
                (
                    f"TLAC {key.replace('_', ' ')}",
                    "tlac",
                    _RUN_STYLE["tlac"],
                    "solid",
                    column(f"tlac_{key}", si),
                    tlac[f"tlac_{key}"][j],
                )
            )
        name = "tlac_threshold_" + key.split("_")[1]
        if tlac is not None and tlac.has(name):
            out.append(
                (
                    "threshold",
                    "threshold",
                    dict(color=COLORS["threshold"], width=1.4),
                    DASH["threshold"],
                    column(name, si),
                    tlac[name][j],
                )
            )
        return out
    for run, src, k in (("baseline", base, i), ("tlac", tlac, j)):
        if src is not None and src.has(key):
            values, _ = to_display(src[key][k], si, disp)
            out.append(
                (
                    run if run == "baseline" else "TLAC",
                    run,
                    _RUN_STYLE[run],
                    "solid",
                    column(f"{run}_{key}", disp),
                    values,
                )
            )
    return out


def closed_loop_timeseries(baseline: RunData, tlac: RunData | None, case: int) -> FigureData:
    """Baseline vs TLAC of baseline case ``case``: U_eff (actual and estimated), the TLAC shear
    statistics with their thresholds, P_sp, electrical power, generator torque, rotor speed [rpm],
    pitch [deg], blade-1 flap and tower-bottom fore-aft moments [MN m]; the intervals where the
    TLAC run derates (P_sp < 1) are shaded across all rows. ``tlac`` None: baseline only.

    Data: ``time_s``, ``u_eff_mps`` (actual), then ``<run>_<channel>_<unit>`` for run baseline /
    tlac in display units (e.g. ``baseline_tower_base_fa_MNm``, ``tlac_rotor_speed_rpm``,
    ``tlac_pitch_deg``, ``tlac_power_setpoint``, ``tlac_threshold_mean_per_s``) and
    ``tlac_derated`` (the shaded mask)."""
    i = check_case(baseline.n_cases, case)
    j = partner_case(baseline, tlac, i) if tlac is not None else None
    if tlac is not None and not (
        tlac.time.shape == baseline.time.shape and np.allclose(tlac.time, baseline.time)
    ):
        raise ConfigError(
            "tlac.time", f"{tlac.time.size} samples", f"the baseline's grid ({baseline.time.size})"
        )
    rows = [(r, _traces(r[0], r[2], r[3], baseline, i, tlac, j)) for r in ROWS]
    rows = [(r, tr) for r, tr in rows if tr]
    fig = make_subplots(rows=len(rows), cols=1, shared_xaxes=True, vertical_spacing=0.012)
    t = baseline.time
    data: dict[str, np.ndarray] = {"time_s": t}
    seen: set[str] = set()
    for n, ((key, title, _si, disp), traces) in enumerate(rows, start=1):
        for name, group, style, dash, col, values in traces:
            legend_name = {"baseline": "baseline", "tlac": "TLAC"}.get(group, name)
            fig.add_trace(
                _line(
                    t,
                    values,
                    legend_name,
                    group,
                    group not in seen,
                    style,
                    dash,
                    hover=f"{key}: ",
                    legendrank=_RANK.get(group, 5),
                ),
                row=n,
                col=1,
            )
            seen.add(group)
            data[col] = values
        fig.update_yaxes(title_text=f"{title}<br>[{disp}]", row=n, col=1, title_font=dict(size=11))
        if key == "power_setpoint":  # a set-point lives in (0, 1]: autoscale ran the axis to 2
            fig.update_yaxes(range=[0.0, 1.05], row=n, col=1)
    fig.update_xaxes(title_text="time [s]", row=len(rows), col=1)
    transient = float(baseline.cases["transient"].iloc[i])
    if transient > 0:
        shade_intervals(fig, intervals(t, t < transient), COLORS["transient"], "transient (discarded)")
    derated_spans = []
    if tlac is not None and tlac.has("power_setpoint"):
        derated = np.asarray(tlac["power_setpoint"][j], float) < DERATED_BELOW
        derated_spans = intervals(t, derated)
        shade_intervals(fig, derated_spans, COLORS["derated"], "TLAC derating (P<sub>sp</sub> < 1)")
        data["tlac_derated"] = derated
    label = case_label(baseline.cases, i)
    apply(
        fig,
        f"Closed loop, baseline vs TLAC — {label}"
        if tlac is not None
        else f"Closed loop, baseline — {label}",
        height=110 * len(rows) + 170,
        hovermode="x unified",
    )
    if tlac is None:
        caption = (
            f"{label}, baseline controller only: no closed-loop TLAC run exists for these parameters yet, so "
            "there is nothing to compare; run the TLAC cases to overlay them. The grey band is the discarded "
            "start-up transient."
        )
    else:
        caption = (
            f"{label}: baseline (blue) and TLAC (orange) on one linked time axis, zoom any row to zoom all; "
            "the dashed lines are the TLAC thresholds of its shear statistics, and the shaded intervals are "
            f"where TLAC derates (P_sp < 1, {len(derated_spans)} interval(s))."
        )
    return FigureData(fig, pd.DataFrame(data), caption)
