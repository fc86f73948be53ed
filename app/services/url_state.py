"""The panel's parameter set in the page URL's query string (a shareable link, restored on reload).

``?quantile=0.9&population=all&...&long_buffer=false&cutoff=auto&thresholds=held-out``: every
TlacParams field of the panel by its name, plus the threshold mode. Every field is written (not
only the non-default ones), so a link keeps its meaning if a default changes.

A link is untrusted text: it is parsed into numbers, booleans and the fields' own choices only
(never a path, never evaluated), checked by tlac_core's validation like a typed value, and each
refused value is named (field, value, what is allowed) and replaced by its default.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any
from urllib.parse import parse_qsl, urlencode

from app.services.data import DEFAULT_THRESHOLD_MODE, THRESHOLD_MODES
from app.services.params import PANEL_ORDER, check_params, default_values, param_fields

__all__ = ["UrlState", "encode_state", "decode_state", "MAX_QUERY_CHARS", "THRESHOLDS_KEY"]

#: a longer query string is refused as a whole (a full link is about 350 characters)
MAX_QUERY_CHARS = 2048
#: the query key of the threshold mode (not a TlacParams field)
THRESHOLDS_KEY = "thresholds"
_MAX_VALUE_CHARS = 40
_TRUE, _FALSE = "true", "false"


@dataclasses.dataclass(frozen=True)
class UrlState:
    """What a link sets: panel ``values`` (all fields; defaults where the link had none or a bad
    value), the threshold ``mode``, and one message per refused item (empty: all accepted)."""

    values: dict[str, Any]
    mode: str
    errors: tuple[str, ...] = ()
    given: bool = False  #: the link carried any parameter at all


def _text(v: Any) -> str:
    if v is None:
        return "auto"
    if isinstance(v, bool):
        return _TRUE if v else _FALSE
    if isinstance(v, float):
        return repr(v)  # the shortest text that reads back to the same float
    return str(v)


def encode_state(values: Mapping[str, Any], mode: str = DEFAULT_THRESHOLD_MODE) -> str:
    """The query string (with its leading ``?``) of panel ``values`` and threshold ``mode``."""
    pairs = [(name, _text(values.get(name))) for name in PANEL_ORDER]
    pairs.append((THRESHOLDS_KEY, mode if mode in THRESHOLD_MODES else DEFAULT_THRESHOLD_MODE))
    return "?" + urlencode(pairs)


def _shown(text: str) -> str:
    return repr(text if len(text) <= _MAX_VALUE_CHARS else text[:_MAX_VALUE_CHARS] + "…")


def _parse(f, text: str) -> tuple[Any, str | None]:
    """(value, None) or (None, the refusal) for the link's ``text`` of panel field ``f``."""
    allowed = f.allowed.replace(" or omitted", " or auto") if f.optional else f.allowed
    refused = f"{f.name}: {_shown(text)} is not accepted; allowed: {allowed}"
    if len(text) > _MAX_VALUE_CHARS:
        return None, refused
    if f.kind == "bool":
        if text.lower() in (_TRUE, _FALSE):
            return text.lower() == _TRUE, None
        return None, f"{f.name}: {_shown(text)} is not accepted; allowed: true or false"
    if f.kind == "choice":
        by_text = {str(c): c for c in f.choices}
        return (by_text[text], None) if text in by_text else (None, refused)
    if f.optional and text == "auto":
        return None, None
    try:
        x = float(text)
    except ValueError:
        return None, refused
    return (x, None) if math.isfinite(x) else (None, refused)


def decode_state(search: str | None) -> UrlState:
    """The panel state a query string asks for (see the module docstring); never raises."""
    defaults = default_values()
    query = (search or "").removeprefix("?")
    if not query:
        return UrlState(defaults, DEFAULT_THRESHOLD_MODE)
    if len(query) > MAX_QUERY_CHARS:
        return UrlState(defaults, DEFAULT_THRESHOLD_MODE,
                        (f"link: {len(query)} characters of parameters is not accepted; allowed: at most "
                         f"{MAX_QUERY_CHARS}; the defaults are used",), True)
    fields = {f.name: f for f in param_fields()}
    values, errors, seen = dict(defaults), [], set()
    mode = DEFAULT_THRESHOLD_MODE
    try:
        pairs = parse_qsl(query, keep_blank_values=True, max_num_fields=4 * len(PANEL_ORDER))
    except ValueError:
        return UrlState(defaults, mode, ("link: too many parameters; allowed: one per panel field",), True)
    for key, text in pairs:
        if key in seen:
            errors.append(f"{key[:_MAX_VALUE_CHARS]}: given twice; allowed: once (the first is used)")
            continue
        seen.add(key)
        if key == THRESHOLDS_KEY:
            if text in THRESHOLD_MODES:
                mode = text
            else:
                errors.append(f"{key}: {_shown(text)} is not accepted; allowed: {' or '.join(THRESHOLD_MODES)}")
            continue
        if key not in fields:
            errors.append(f"{_shown(key)}: not a parameter of the panel (ignored); allowed: "
                          f"{', '.join(PANEL_ORDER)}, {THRESHOLDS_KEY}")
            continue
        value, error = _parse(fields[key], text)
        if error:
            errors.append(error)
        else:
            values[key] = value
    # tlac_core's own validation (ranges, and rules between fields): each refused field falls
    # back to its default; a rule broken by a field already at its default (u_lb < u_ub with
    # u_ub=5 from the link) is settled by resetting the link's other values, last field first
    for _ in range(2 * len(PANEL_ORDER)):
        check = check_params(values)
        if check.ok:
            break
        errors.extend(e for e in check.errors.values() if e not in errors)
        stuck = all(values.get(n) == defaults.get(n) for n in check.errors)
        for name in check.errors:
            values[name] = defaults.get(name)
        if stuck:
            changed = [n for n in reversed(PANEL_ORDER) if values[n] != defaults[n]]
            if not changed:
                break
            values[changed[0]] = defaults[changed[0]]
            errors.append(f"{changed[0]}: reset to its default {_text(defaults[changed[0]])} with it")
    else:
        values = dict(defaults)
    if not check_params(values).ok:
        values = dict(defaults)
    return UrlState(values, mode, tuple(errors), True)
