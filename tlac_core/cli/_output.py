"""Shared output helpers of the sub-commands."""

from __future__ import annotations

import json
import math
import sys
from typing import Any


def _jsonable(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if hasattr(value, "item"):  # numpy scalars
        return _jsonable(value.item())
    return value


def print_json(data: Any) -> None:
    """One JSON document on stdout (non-finite numbers become null)."""
    json.dump(_jsonable(data), sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def print_table(rows: list[dict[str, Any]], columns: list[str], formats: dict[str, str] | None = None) -> None:
    """A fixed-width text table."""
    formats = formats or {}
    cells = [[format(r[c], formats.get(c, "")) if r[c] is not None else "-" for c in columns] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) if cells else len(c) for i, c in enumerate(columns)]
    print("  ".join(c.rjust(w) for c, w in zip(columns, widths, strict=True)))
    for row in cells:
        print("  ".join(v.rjust(w) for v, w in zip(row, widths, strict=True)))
