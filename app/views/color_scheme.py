"""The colour scheme of the browser that sent the current callback request: ``light`` or ``dark``,
from the cookie ``assets/color-scheme.js`` sets from ``prefers-color-scheme``. Light outside a
request (exports built for files, tests) and for anything but "dark"."""

from __future__ import annotations

from app.figures.theme import SCHEMES

__all__ = ["COOKIE", "request_scheme"]

COOKIE = "tlac_color_scheme"


def request_scheme() -> str:
    """The scheme the figures of this request are drawn in."""
    try:
        import flask

        if not flask.has_request_context():
            return "light"
        value = flask.request.cookies.get(COOKIE, "light")
    except ImportError:  # pragma: no cover - flask comes with dash
        return "light"
    return value if value in SCHEMES else "light"
