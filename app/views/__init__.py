"""The dashboard's views: one module per tab, plus the control panel, the replay preview strip,
the job controls and the exports. Each module keeps its callback bodies as module-level
functions (importable and callable in tests) and registers thin wrappers with ``register(app,
ctx)``.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
from collections.abc import Callable
from typing import Any

__all__ = ["AppContext", "CONTEXTS", "context_for", "register_all", "figure_builders", "prebuild_first_view",
           "start_warm_up", "REST_DELAY_S", "AFTER_JOB_S"]

log = logging.getLogger("tlac.app")

#: the other tabs' results are prepared this long after the first view's, so that they do not
#: compete for the CPU with the first page load
REST_DELAY_S = 4.0
BUSY_POLL_S = 1.0  #: how often a waiting warm-up looks whether the job ended [s]
#: the warm-up goes on this long after a job ended: the page's answer to the job's end (its
#: outcome, the views of the new runs) comes first; resumed at once, it delayed "done" by 0.6 s [s]
AFTER_JOB_S = 3.0


@dataclasses.dataclass(frozen=True, eq=False)
class AppContext:
    """What the callbacks of one app need: its services, job records and settings."""

    svc: Any  #: app.services.Services
    records: Any  #: app.jobs.JobRecords
    settings: Any  #: app.settings.AppSettings
    uid: str  #: names this app in job requests (background jobs look it up in CONTEXTS)


#: uid -> context of every app created in this process (a forked job inherits it; a Celery
#: worker creates its own app from the environment)
CONTEXTS: dict[str, AppContext] = {}


def context_for(uid: str | None) -> AppContext:
    """The context named ``uid``, else the only one of this process (a Celery worker)."""
    if uid in CONTEXTS:
        return CONTEXTS[uid]
    if len(CONTEXTS) == 1:
        return next(iter(CONTEXTS.values()))
    raise LookupError(f"no app {str(uid)[:16]!r} in this process")


def figure_builders():
    """view name -> its module's ``figures(svc, state)``, and the preview strip's."""
    from app.views import closed_loop, compare, energy, estimation, exceedance, history, preview, separation

    return {"estimation": estimation.figures, "separation": separation.figures, "closed-loop": closed_loop.figures,
            "exceedance": exceedance.figures, "energy": energy.figures, "history": history.figures,
            "compare": compare.figures, "preview": preview.figures}


def prebuild_first_view(svc, views=("preview", "estimation")) -> None:
    """Build the first view's figures (preview strip, estimation tab) for the default state: the
    default parameters, and the case the page's pickers start on (the top case by derated time),
    so that the page's layout, which carries them, finds them built and drawn (the long lines
    reduced to the screen's resolution), or read from an earlier start's (app.views.common.first_view)."""
    from app.views.case_picker import default_case
    from app.views.common import first_view, make_state, memoised

    for view in views:  # the preview's state has no case (its figure is of the whole set)
        state = make_state(None, est_case=default_case(svc) if view == "estimation" else None)
        for name, thunk in memoised(svc, state, figure_builders()[view](svc, state)).items():
            first_view(svc, state, name, thunk)


#: the warm-up's steps in the order the page shows them: (stage, its figures built too, the pause
#: of REST_DELAY_S after it)
WARM_UP_STEPS = (("preview", True, False), ("estimation", True, True), ("separation", False, False),
                 ("exceedance", False, False))


def _warm_up(svc, busy: Callable[[], bool]) -> None:
    try:
        for stage, figures, pause in WARM_UP_STEPS:
            while busy():  # a job's workers use every core: computing beside them made a Run 2x slower
                while busy():
                    time.sleep(BUSY_POLL_S)
                time.sleep(AFTER_JOB_S)
            svc.warm_up(stage)
            if figures:
                prebuild_first_view(svc, (stage,))
            if pause:
                time.sleep(REST_DELAY_S)
    except Exception:  # the page shows the same error when it asks for the data
        log.exception("warm-up failed")


def start_warm_up(svc, busy: Callable[[], bool] = lambda: False) -> threading.Thread:
    """Load the baseline runs and build the first view (preview strip, estimation tab) in a
    daemon thread, then the other tabs' baseline results, so that the first page and tab switches
    are quick; each step waits while ``busy()`` (a job runs). (The image renderer, a headless
    Chromium that takes seconds to start, is left to the first PNG/SVG export: started here it
    would take the CPU from the page.)"""
    thread = threading.Thread(target=_warm_up, args=(svc, busy), name="tlac-warm-up", daemon=True)
    thread.start()
    return thread


def register_all(app, ctx: AppContext) -> None:
    from app.views import (
        case_picker,
        closed_loop,
        compare,
        energy,
        estimation,
        exceedance,
        exports,
        help,
        history,
        imported,
        panel,
        preview,
        result,
        run,
        separation,
        url_state,
        zoom,
    )

    CONTEXTS[ctx.uid] = ctx
    for module in (panel, preview, run, result, estimation, separation, closed_loop, case_picker, exceedance, energy,
                   history, compare, help, exports, imported, url_state, zoom):
        module.register(app, ctx)
