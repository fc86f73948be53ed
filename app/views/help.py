"""Help for a first-time user: a glossary of the method's terms (after Dong & Lio's TLAC paper and
this workbench's README) and a three-step "first tuning" guide. Static text in the Help tab; the
header's Help button opens it. No callback computes anything here."""

from __future__ import annotations

from dash import Input, Output, html
from dash.exceptions import PreventUpdate

from app.ids import Ids

__all__ = ["GLOSSARY", "FIRST_TUNING", "TAB", "layout", "button", "open_help", "register", "term_id"]

#: the Help tab's value in the page's tabs
TAB = "help"

#: (term, definition) in reading order; the panel's labels use the same symbols
GLOSSARY = (
    ("TLAC", "Turbulence-based load alleviation control: the turbine estimates the wind's shear from its own "
             "blade-root moments and lowers its power set-point while the shear looks extreme, to cut the "
             "extreme loads of extreme turbulence at little energy cost in normal turbulence."),
    ("NTM", "Normal Turbulence Model of IEC 61400-1: turbulence standard deviation σ1 = I_ref (0.75 V_hub + 5.6) "
            "m/s. The turbine's everyday wind: TLAC should almost never derate here."),
    ("ETM", "Extreme Turbulence Model of IEC 61400-1: a larger σ1 that grows with the site's mean wind "
            "(class A, I_ref 0.16). The wind that drives the extreme loads TLAC is meant to cut."),
    ("DLC 1.2", "Design load case 1.2: power production in NTM (fatigue and energy). Its cases give the energy "
                "loss and the AEP-weighted loss."),
    ("DLC 1.3", "Design load case 1.3: power production in ETM (extreme loads). Its cases give most of the extreme "
                "loads; the load changes are evaluated on the 100 s segments of both DLCs."),
    ("U_eff", "Rotor-effective wind speed [m/s]: the uniform part of the linear inflow model u = U_eff + δ_h y + "
              "δ_v z over the rotor. Estimated from the blade-root moments by a thrust balance and a Coleman "
              "transform; the band [U_LB, U_UB] is read on its filtered estimate."),
    ("δ_v, δ_h", "Vertical and horizontal linear shear [1/s] of the inflow over the rotor (slopes of u in z and "
                 "y), estimated like U_eff."),
    ("δ (delta)", "Resultant shear [1/s]: δ = sqrt(δ_h² + δ_v²) of the low-pass filtered estimates. The detector "
                  "watches its running mean (δ_mean) and standard deviation (δ_std) over the short buffer; ETM "
                  "separates from NTM better in δ than in the turbulence intensity I_eff (Separation view)."),
    ("filter cut-off", "Corner frequency [Hz] of the second-order low-pass on the estimates. 'auto': where the "
                       "estimate's coherence with the actual rotor average falls to 0.5 (Estimation view); above it "
                       "the estimate is mostly noise."),
    ("T_BS", "Short buffer length [s] (60 s in the paper): the window of the running mean and std of δ that "
             "triggers the derating of single extreme episodes. Shorter reacts sooner but on noisier statistics."),
    ("T_BL", "Long buffer length [s] (10 min in the paper): the window of the long-buffer mode."),
    ("threshold δ_t(U)", "Wind-speed-dependent threshold [1/s] of each statistic: derating starts where the "
                         "statistic exceeds it. Taken as the q-quantile of the statistic per wind-speed bin over "
                         "baseline runs (the threshold population: all cases or NTM only)."),
    ("q (threshold quantile)", "The quantile that sets the thresholds (0.8 in the paper). Lower q: lower "
                               "thresholds, TLAC triggers more often, in NTM too (more energy lost, more load cut)."),
    ("held-out thresholds", "Thresholds (and the automatic cut-off) fitted on a separate threshold set of "
                            "baseline runs whose seeds are disjoint from the evaluated set, so the evaluation does "
                            "not see its own turbulence. The default; 'in-sample' fits them on the evaluated runs "
                            "themselves and is optimistic by construction."),
    ("P_sp", "Power set-point as a fraction of rated power (1 = rated). Per statistic X it falls linearly from 1 "
             "at the threshold to p_lim at δ_UB; the smaller of the two statistics' values is sent, rate-limited, "
             "to the baseline controller."),
    ("p_lim", "The lowest set-point TLAC may ask for (0.8 in the paper: 80 % of rated power). Lower p_lim: deeper "
              "derating, larger load cut and energy loss."),
    ("δ_UB", "Upper bound [1/s] of a statistic where P_sp reaches p_lim: a factor over the threshold ('factor' "
             "mode: 1.05 in the paper preset, so the set-point drops almost at once) or absolute values per "
             "statistic."),
    ("U_LB, U_UB", "The active wind-speed band [m/s] (8 to 16 m/s): TLAC derates only while the filtered "
                   "estimated wind speed is inside it, around rated (11.4 m/s) where the extreme loads occur."),
    ("down-regulation", "How the baseline controller follows P_sp < 1: torque-based (keep the rotor speed, lower "
                        "the generator torque, pitch takes the rest) or rotor-speed-based (lower the speed "
                        "reference)."),
    ("long-buffer mode", "When the long buffer's statistics exceed their thresholds (a long extreme episode), the "
                         "derating is held instead of switching on and off, and the pitch PI gains are scaled by "
                         "the long-mode pitch gain; it ends when the statistics fall below the hysteresis fraction "
                         "of their thresholds."),
    ("replay preview", "The detector run open loop on the stored baseline estimates: where and how long TLAC "
                       "would derate and an estimate of the energy it would cost, in a fraction of a second. The "
                       "closed loop differs where the derating feeds back into the estimates."),
    ("derated time", "Fraction of the post-transient time with P_sp < 1, per DLC (result strip, replay) or per "
                     "case (case ranking in the Closed-loop view)."),
    ("exceedance probability", "Probability that a 100 s segment's maximum load exceeds a value. The load "
                               "changes compare the loads at p = 0.01 (fitted Gumbel or GEV) of TLAC and baseline, "
                               "with a 90 % paired-seed bootstrap interval; significant when it excludes 0."),
    ("setup <digest>", "The one name of a parameter set (with its threshold mode and baseline): it names the "
                       "stored runs, the History entries, the TOML and the export files."),
)

#: the first-tuning guide: (title, what to do)
FIRST_TUNING = (
    ("Check what the detector can see",
     "Open Estimation: the coherence plot gives the filter cut-off (where it falls to 0.5). Open Separation: "
     "δ_mean and δ_std against wind speed with the live thresholds, and the ROC AUC per statistic. Keep the "
     "statistics (panel: statistics used) whose ETM and NTM points separate best."),
    ("Set the thresholds and the derating law on the preview",
     "Start from the 'paper' preset (q 0.8, p_lim 0.8, δ_UB 1.05 x threshold). Move q, p_lim and the δ_UB factor "
     "and watch the replay preview above the tabs: the derated time in ETM should be large and in NTM small, "
     "with a small predicted energy cost. Keep the thresholds held out."),
    ("Run the closed loop and judge the trade-off",
     "Press Run closed loop. The result strip next to Run shows the extreme-load changes at p = 0.01 with their "
     "90 % intervals, the DEL changes and the energy loss (AEP-weighted NTM) against the preview's prediction. "
     "Look at the top-ranked cases in Closed loop, the curves in Exceedance and the losses in Energy; compare "
     "sets in History and iterate from step 2."),
)


def term_id(term: str) -> str:
    """The anchor of a glossary entry."""
    return "glossary-" + "".join(c if c.isalnum() else "-" for c in term.lower()).strip("-")


def button() -> html.Button:
    """The header's Help button (opens the Help tab)."""
    return html.Button("Help", id=Ids.HELP_BUTTON, n_clicks=0, className="secondary help-button",
                       title="glossary and a first-tuning guide")


def layout(_svc=None) -> html.Div:
    steps = html.Ol(className="help-steps", children=[
        html.Li([html.Strong(title + ". "), text]) for title, text in FIRST_TUNING])
    glossary = html.Dl(className="glossary", children=[
        item for term, text in GLOSSARY for item in (html.Dt(term, id=term_id(term)), html.Dd(text))])
    return html.Div(className="view help", children=[
        html.Section(className="help-section", **{"aria-labelledby": "help-first-tuning"}, children=[
            html.H2("First tuning in three steps", id="help-first-tuning"), steps]),
        html.Section(className="help-section", **{"aria-labelledby": "help-glossary"}, children=[
            html.H2("Glossary", id="help-glossary"), glossary]),
        html.P(className="help-source", children=[
            "After L. Dong and W. H. Lio (DTU Wind Energy), turbulence-based load alleviation control, and this "
            "workbench's README. Keyboard: the first Tab press reaches 'Skip to Run'; Enter moves to Run."]),
    ])


def open_help(n_clicks) -> str:
    """The tab the Help button opens."""
    if not n_clicks:
        raise PreventUpdate
    return TAB


def register(app, actx) -> None:
    @app.callback(Output(Ids.TABS, "value"), Input(Ids.HELP_BUTTON, "n_clicks"), prevent_initial_call=True)
    def _open(n_clicks):
        return open_help(n_clicks)
