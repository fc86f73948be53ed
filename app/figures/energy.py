"""The energy-loss tally: loss per DLC and wind speed, the AEP-weighted loss (NTM only), the ETM
loss apart, and the energy of each derating event, as tables."""

from __future__ import annotations

import math

import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from app.figures.common import FigureData, to_display
from app.figures.theme import COLORS, apply
from tlac_core.analysis.energy import AEPLoss, EnergyLoss

__all__ = ["energy_tables"]


def _mwh(x):
    return to_display(x, "J", "MWh")[0]


def _fmt(v, spec: str) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    return format(v, spec) if isinstance(v, (int, float)) else str(v)


def _column(values, spec: str) -> list[str]:
    return [_fmt(v.item() if hasattr(v, "item") else v, spec) for v in values]


def _loss_rows(frame: pd.DataFrame, name: str) -> pd.DataFrame:
    out = pd.DataFrame({"table": [name] * len(frame)})
    for key in ("dlc", "model", "wind_speed"):
        if key in frame:
            out[key if key != "wind_speed" else "wind_speed_mps"] = frame[key].to_numpy()
    out["n_cases"] = frame["n_cases"].to_numpy()
    for key in ("energy_baseline", "energy_tlac", "loss"):
        out[f"{key}_MWh"] = _mwh(frame[key])
    out["loss_percent"] = frame["loss_percent"].to_numpy()
    return out


#: table geometry [px]: a row, the header, the gap under a table, a subplot title (and spacing)
_ROW_PX, _HEADER_PX, _PAD_PX, _TITLE_PX = 24, 28, 6, 36


def energy_tables(loss: EnergyLoss, aep: AEPLoss, events: pd.DataFrame) -> FigureData:
    """Four tables: energy and loss per DLC; per DLC and wind speed; the AEP-weighted loss over
    the NTM wind-speed bins with its total, and the ETM loss apart; the derating events with
    the energy each cost.

    Data: the tables stacked, told apart by ``table`` (by_dlc, by_wind_speed, aep, aep_total, etm,
    etm_total, events); energies in ``*_MWh`` (events ``energy_lost_kWh``), AEP in
    ``*_MWh_per_year``, powers in ``*_MW``, speeds in ``*_mps``, times in ``*_s``."""
    by_dlc = _loss_rows(loss.by_dlc, "by_dlc")
    by_ws = _loss_rows(loss.by_wind_speed, "by_wind_speed")
    t = aep.table
    aep_rows = pd.DataFrame(
        {
            "table": "aep",
            "model": "NTM",
            "wind_speed_mps": t["wind_speed"],
            "bin_lo_mps": t["bin_lo"],
            "bin_hi_mps": t["bin_hi"],
            "probability": t["probability"],
            "power_baseline_MW": to_display(t["power_baseline"], "W", "MW")[0],
            "power_tlac_MW": to_display(t["power_tlac"], "W", "MW")[0],
            "aep_baseline_MWh_per_year": to_display(t["aep_baseline"], "J/year", "MWh/year")[0],
            "aep_tlac_MWh_per_year": to_display(t["aep_tlac"], "J/year", "MWh/year")[0],
            "aep_loss_MWh_per_year": to_display(t["aep_loss"], "J/year", "MWh/year")[0],
            "loss_percent": t["loss_percent"],
        }
    )
    total = pd.DataFrame(
        [
            {
                "table": "aep_total",
                "model": "NTM",
                "v_ave_mps": aep.v_ave,
                "aep_baseline_MWh_per_year": to_display(aep.aep_baseline, "J/year", "MWh/year")[0].item(),
                "aep_tlac_MWh_per_year": to_display(aep.aep_tlac, "J/year", "MWh/year")[0].item(),
                "aep_loss_MWh_per_year": to_display(aep.aep_loss, "J/year", "MWh/year")[0].item(),
                "loss_percent": aep.loss_percent,
            }
        ]
    )
    etm = _loss_rows(aep.etm, "etm") if not aep.etm.empty else pd.DataFrame(columns=["table"])
    etm_total = pd.DataFrame([{"table": "etm_total", "model": "ETM", "loss_percent": aep.etm_loss_percent}])
    ev = pd.DataFrame(
        {
            "table": "events",
            "label": events["label"],
            "model": events["model"],
            "dlc": events["dlc"],
            "event": events["event"],
            "t_start_s": events["t_start"],
            "t_end_s": events["t_end"],
            "duration_s": events["duration"],
            "setpoint_min": events["setpoint_min"],
            "energy_lost_kWh": to_display(events["energy_lost"], "J", "kWh")[0],
        }
    )

    specs = [[{"type": "table"}]] * 4
    n = [len(by_dlc), len(by_ws), len(aep_rows) + 2, max(len(ev), 1)]
    titles = [
        "Energy loss per DLC (post-transient, summed over cases)",
        "Energy loss per DLC and wind speed",
        f"AEP-weighted loss over the set's NTM bins (Rayleigh, V_ave = {aep.v_ave:g} m/s); ETM loss apart",
        f"Derating events ({len(ev)})",
    ]
    # every table gets the pixels its rows need (header + rows + its title), so none is clipped
    need = [_HEADER_PX + _ROW_PX * k + _PAD_PX for k in n]
    plot_px = sum(need) + _TITLE_PX * 4
    fig = make_subplots(
        rows=4,
        cols=1,
        specs=specs,
        subplot_titles=titles,
        vertical_spacing=_TITLE_PX / plot_px,
        row_heights=need,
    )
    head_loss = [
        "DLC",
        "model",
        "wind [m/s]",
        "cases",
        "E baseline [MWh]",
        "E TLAC [MWh]",
        "loss [MWh]",
        "loss [%]",
    ]

    def loss_cells(frame: pd.DataFrame, with_speed: bool) -> list[list[str]]:
        cols = [_column(frame["dlc"], ""), _column(frame["model"], "")]
        cols.append(_column(frame["wind_speed_mps"], "g") if with_speed else ["all"] * len(frame))
        cols += [
            _column(frame["n_cases"], "d"),
            _column(frame["energy_baseline_MWh"], ".2f"),
            _column(frame["energy_tlac_MWh"], ".2f"),
            _column(frame["loss_MWh"], ".3f"),
            _column(frame["loss_percent"], ".2f"),
        ]
        return cols

    fig.add_trace(
        go.Table(header=dict(values=head_loss), cells=dict(values=loss_cells(by_dlc, False))), row=1, col=1
    )
    fig.add_trace(
        go.Table(header=dict(values=head_loss), cells=dict(values=loss_cells(by_ws, True))), row=2, col=1
    )

    a = aep_rows
    aep_cells = [
        ["NTM"] * len(a) + ["NTM total", "ETM, all cases (apart)"],
        [f"{lo:g}–{hi:g}" for lo, hi in zip(a["bin_lo_mps"], a["bin_hi_mps"], strict=True)] + ["all", "all"],
        _column(a["probability"], ".4f") + ["", ""],
        _column(a["aep_baseline_MWh_per_year"], ",.0f")
        + [_fmt(total["aep_baseline_MWh_per_year"].iloc[0], ",.0f"), ""],
        _column(a["aep_loss_MWh_per_year"], ",.1f")
        + [_fmt(total["aep_loss_MWh_per_year"].iloc[0], ",.1f"), ""],
        _column(a["loss_percent"], ".3f")
        + [_fmt(aep.loss_percent, ".3f"), _fmt(aep.etm_loss_percent, ".3f")],
    ]
    bold = ["white"] * len(a) + [COLORS["table_highlight"]] * 2
    fig.add_trace(
        go.Table(
            header=dict(
                values=[
                    "",
                    "wind bin [m/s]",
                    "probability [-]",
                    "AEP baseline [MWh/yr]",
                    "AEP loss [MWh/yr]",
                    "loss [%]",
                ]
            ),
            cells=dict(values=aep_cells, fill=dict(color=[bold] * 6)),
        ),
        row=3,
        col=1,
    )

    ev_cells = [
        _column(ev["label"], ""),
        _column(ev["event"], "d"),
        _column(ev["t_start_s"], ".1f"),
        _column(ev["duration_s"], ".1f"),
        _column(ev["setpoint_min"], ".3f"),
        _column(ev["energy_lost_kWh"], ".1f"),
    ]
    if ev.empty:
        ev_cells = [["no derating event"], [""], [""], [""], [""], [""]]
    fig.add_trace(
        go.Table(
            header=dict(
                values=["case", "event", "start [s]", "duration [s]", "min P_sp [-]", "energy lost [kWh]"]
            ),
            cells=dict(values=ev_cells),
        ),
        row=4,
        col=1,
    )
    fig.update_traces(cells_height=_ROW_PX, header_height=_HEADER_PX, selector=dict(type="table"))
    apply(
        fig,
        "Energy cost of TLAC",
        height=plot_px + _TITLE_PX + 80,
        legend_rows=0,
        margin=dict(l=10, r=10, t=70, b=10),
    )
    caption = (
        "Energy lost by TLAC against the baseline (positive = lost) per DLC and wind speed; the AEP-weighted "
        "loss counts only NTM (normal operation) over the set's wind-speed bins, so its percentage is "
        "relative to those bins, and the ETM loss is shown apart. The last table lists each derating "
        "interval and the energy it cost."
    )
    data = pd.concat([by_dlc, by_ws, aep_rows, total, etm, etm_total, ev], ignore_index=True)
    return FigureData(fig, data, caption)
