"""The dashboard application: :func:`create_app` builds a Dash app for one store and case set.

``tlac app`` serves it with the built-in server on 127.0.0.1. For a WSGI server the module
exposes ``server`` (and ``celery_app`` for Celery workers), built on first access from the
environment (app.settings): ``gunicorn --bind 127.0.0.1:8050 'app.main:server'``.

Serving settings applied to the Flask server:

- Content-Security-Policy: scripts only from this origin plus the hashes of Dash's own inline
  scripts (``app.csp_hashes()``; no 'unsafe-inline' or 'unsafe-eval' for scripts); styles from
  this origin plus 'unsafe-inline' (plotly.js injects <style> elements and Dash components set
  style attributes); images also from data:/blob: (the modebar's PNG export, downloads);
  connections, fonts and workers from this origin only; no plugins, no framing, no foreign forms;
- ``X-Content-Type-Options: nosniff``, ``Referrer-Policy: no-referrer``, ``X-Frame-Options: DENY``;
- ``MAX_CONTENT_LENGTH`` (1 MiB by default): the largest request body read (callback JSON and
  the base64 parameter upload); a larger one gets HTTP 413;
- on a loopback bind, ``TRUSTED_HOSTS`` = loopback names (a DNS-rebinding page cannot talk to it);
- no debug unless asked, and never on a non-loopback host (app.settings refuses it).
"""

from __future__ import annotations

import logging
import re
import sys
import uuid
from pathlib import Path

import dash.dash
import flask
from dash import Dash

from app import layout
from app.jobs import JobRecords, jobs_dir, make_manager
from app.services import Services
from app.settings import AppSettings, is_loopback
from app.views import AppContext, register_all, start_warm_up

__all__ = ["create_app", "content_security_policy", "ASSETS", "TlacDash"]

log = logging.getLogger("tlac.app")

#: the app's stylesheets (the project's top-level assets/ folder)
ASSETS = Path(__file__).resolve().parents[1] / "assets"

_LOOPBACK_NAMES = ["127.0.0.1", "localhost", "::1", "[::1]"]


#: Dash's @babel/polyfill script tag (core-js and regenerator-runtime)
_POLYFILL_TAG = re.compile(r'<script src="[^"]*/deps/polyfill@[^"]*"></script>\s*')


class TlacDash(Dash):
    """Dash without its @babel/polyfill: the page gets ``regeneratorRuntime``, which
    dash-renderer, dcc and dash_table call, from assets/vendor/regenerator-runtime.js (an asset,
    so it loads before dash-renderer), and leaves core-js out. Its ES2015 polyfills are idle in
    the browsers the app is for, and evaluating them took about 0.1 s of the page's main
    thread before the first view (tests/app/test_browser.py checks the page without it)."""

    def __init__(self, *args, **kwargs):
        # Dash.__init__ names its calling module with dash._utils.get_caller_name, whose
        # inspect.stack() resolves the source file of every loaded module (about 1,300) for the
        # frames' context lines: 60-120 ms of each start, before the server can answer.
        # _caller_name gives the same name from the frames alone.
        dash.dash.get_caller_name = _caller_name
        try:
            super().__init__(*args, **kwargs)
        finally:
            dash.dash.get_caller_name = _dash_caller_name

    def interpolate_index(self, **kwargs):  # Dash's documented hook for the index page
        kwargs["scripts"] = _POLYFILL_TAG.sub("", kwargs.get("scripts", ""), count=1)
        return super().interpolate_index(**kwargs)


_dash_caller_name = dash.dash.get_caller_name


def _caller_name() -> str:
    """dash._utils.get_caller_name's answer (the ``__name__`` of the innermost module-level frame
    on the stack) without inspect.stack()."""
    frame = sys._getframe(1)
    while frame is not None:
        if frame.f_code.co_name == "<module>":
            return frame.f_locals.get("__name__", "__main__")
        frame = frame.f_back
    return "__main__"


def content_security_policy(script_hashes) -> str:
    directives = {
        "default-src": ["'self'"],
        "script-src": ["'self'", *script_hashes],
        "style-src": ["'self'", "'unsafe-inline'"],
        "img-src": ["'self'", "data:", "blob:"],
        "font-src": ["'self'", "data:"],
        "connect-src": ["'self'"],
        "worker-src": ["'self'", "blob:"],
        "object-src": ["'none'"],
        "base-uri": ["'self'"],
        "form-action": ["'self'"],
        "frame-ancestors": ["'none'"],
    }
    return "; ".join(f"{k} {' '.join(v)}" for k, v in directives.items())


def _secure(app: Dash, settings: AppSettings) -> None:
    server = app.server
    server.config["MAX_CONTENT_LENGTH"] = int(settings.request_max_bytes)
    if settings.secret_key:
        server.secret_key = settings.secret_key
    if is_loopback(settings.host):
        server.config["TRUSTED_HOSTS"] = _LOOPBACK_NAMES
    csp = content_security_policy(app.csp_hashes())

    @server.after_request
    def _headers(response):
        response.headers["Content-Security-Policy"] = csp
        response.headers["X-Content-Type-Options"] = "nosniff"
        response.headers["Referrer-Policy"] = "no-referrer"
        response.headers["X-Frame-Options"] = "DENY"
        return response


def create_app(settings: AppSettings | None = None, services: Services | None = None) -> Dash:
    """The dashboard for ``settings`` (default: from the environment), on ``services`` (default:
    new ones for the settings' store and case set, warmed up in a thread when ``warm_up``)."""
    settings = settings or AppSettings.from_env()
    svc = services or Services(settings.cache_dir, settings.case_set, threshold_set=settings.threshold_set)
    root = jobs_dir(svc.cache_dir)
    records = JobRecords(root / "status", max_jobs=settings.max_jobs, timeout_s=settings.job_timeout_s)
    records.sweep()  # marks jobs of a previous server that died with it, drops old records
    manager, celery_app = make_manager(settings, root)
    # Outside debug, Dash's own check of the callbacks against the layout is left to the tests
    # (tests/app/test_callbacks.py): with it, Dash builds the page once at start and sends it again
    # in every page as a 121 kB validation layout that the browser walks before the first callback
    # (0.2 s of server and 0.3 s of browser time on the way to the first view).
    app = TlacDash(__name__, title="tlac — TLAC tuning", assets_folder=str(ASSETS), update_title=None,
                   background_callback_manager=manager, serve_locally=True, compress=False,
                   suppress_callback_exceptions=not settings.debug)
    actx = AppContext(svc=svc, records=records, settings=settings, uid=uuid.uuid4().hex)
    # Dash also builds the page once at its first request, only to check it: that build must not
    # wait for the default case, or it would hold the first answer
    app.layout = lambda: layout.shell(actx, settle=_serving_page())
    app.index_string = app.index_string.replace("{%css%}", "{%css%}" + _preloads(app.config.requests_pathname_prefix))
    register_all(app, actx)
    _secure(app, settings)
    app.tlac_services, app.tlac_jobs, app.tlac_celery, app.tlac_context = svc, records, celery_app, actx
    if settings.warm_up and services is None:
        start_warm_up(svc, busy=lambda: bool(records.active()))
    return app


#: dcc's lazily loaded chunks the page's components need: asked for only once the layout has been
#: rendered, they cost a round trip after it; preloaded, they arrive with the page's scripts
PRELOADED_CHUNKS = ("datepicker", "dropdown", "graph", "slider", "upload")


def _preloads(prefix: str) -> str:
    return "".join(f'<link rel="preload" as="script" href="{prefix}_dash-component-suites/dash/dcc/async-{c}.js">'
                   for c in PRELOADED_CHUNKS)


def _serving_page() -> bool:
    return flask.has_request_context() and flask.request.path.endswith("/_dash-layout")


_LAZY: dict = {}


def __getattr__(name: str):
    """``server`` and ``celery_app`` of an app built from the environment on first access."""
    if name in ("server", "celery_app", "app"):
        if "app" not in _LAZY:
            _LAZY["app"] = create_app(AppSettings.from_env())
        app = _LAZY["app"]
        return {"server": app.server, "celery_app": app.tlac_celery, "app": app}[name]
    raise AttributeError(name)
