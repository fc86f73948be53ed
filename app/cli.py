"""``tlac app``: serve the dashboard (plugged into the ``tlac`` command by the ``tlac.commands``
entry point; registering the sub-command imports nothing heavy).

Serves on 127.0.0.1:8050 with debug off. Another interface only with an explicit ``--host``;
``--debug`` is refused on a non-loopback host.
"""

from __future__ import annotations

import argparse
import gc
import logging
import signal
import sys

from tlac_core.cli import CliError


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"got {text!r}; allowed: an integer in 1..65535") from None
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"got {value}; allowed: an integer in 1..65535")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"got {text!r}; allowed: a positive integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"got {value}; allowed: a positive integer")
    return value


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "app", help="serve the TLAC tuning dashboard in the browser (http://127.0.0.1:8050)",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("--host", default="127.0.0.1",
                   help="interface to bind (default 127.0.0.1; anything else exposes the app on the network)")
    p.add_argument("--port", type=_port, default=8050, help="TCP port (default 8050)")
    p.add_argument("--cache-dir", default=None,
                   help="results store and caches (default: $TLAC_CACHE_DIR, else the project's cached_runs/)")
    p.add_argument("--set", dest="case_set", default=None,
                   help="'reference' (default) or a case-matrix TOML file")
    p.add_argument("--threshold-set", dest="threshold_set", default=None,
                   help="case-matrix TOML of the held-out threshold set (default: the threshold set of --set, "
                        "seeds 101 up, as `tlac report tlac` uses)")
    p.add_argument("--max-jobs", type=_positive_int, default=None,
                   help="closed-loop jobs running at once (default 1)")
    p.add_argument("--job-timeout", type=_positive_int, default=None,
                   help="wall-clock limit of one job in seconds (default 3600)")
    p.add_argument("--job-workers", type=_positive_int, default=None,
                   help="worker processes of one closed-loop job (default: the machine's cores, at most 64; "
                        "1: in the job's own process)")
    p.add_argument("--debug", action="store_true",
                   help="Dash dev tools and the Flask debugger (loopback hosts only)")
    p.set_defaults(func=run)


def run(args) -> int:
    from app.settings import AppSettings, SettingsError

    try:
        settings = AppSettings.from_args(args)
    except SettingsError as err:
        raise CliError(str(err)) from None
    gc.disable()  # the imports leave ~125,000 lasting objects: collecting as they come cost 60-80 ms of the start
    try:
        from app.main import create_app
    finally:
        gc.freeze()  # later collections leave them alone too
        gc.enable()
    app = create_app(settings)  # starts the warm-up (a thread started before the imports slows them)
    if not settings.debug:
        # werkzeug's banner says "development server"; we serve it on loopback for one engineer
        print(f"tlac app: serving {settings.case_set!r} on http://{settings.host}:{settings.port}/ "
              f"(store {app.tlac_services.store_root}); Ctrl+C to stop", file=sys.stderr, flush=True)
    logging.getLogger("werkzeug").setLevel(logging.WARNING)  # no line per request (the page polls)
    signal.signal(signal.SIGTERM, _terminate)  # run the clean-up below on SIGTERM too
    try:
        app.run(host=settings.host, port=settings.port, debug=settings.debug, dev_tools_hot_reload=False)
    finally:
        app.tlac_jobs.shutdown()
        _kill_children()
    return 0


def _terminate(signum, frame):
    raise SystemExit(0)


def _kill_children() -> None:
    """Background jobs and the image renderer are children of the server: stop them with it."""
    import psutil

    for child in psutil.Process().children(recursive=True):
        try:
            child.kill()
        except psutil.Error:
            pass

