"""What the commands print: one JSON document with ``--json``, else tables for people.

Tables (rich) fit the terminal, or 80 columns when output is not a terminal. Numbers are
rounded to :data:`DIGITS` significant digits, trailing zeros dropped (a number of
10**DIGITS or more keeps every digit before the point). A key's unit suffix (``_m``,
``_s``, ``_n``, ...) becomes its unit: ``jump_height (m)``. ``--json`` output is unrounded
and unchanged.
"""

from __future__ import annotations

import io
import json
import math
import sys
from collections.abc import Mapping, Sequence
from datetime import datetime
from typing import Any

from rich import box
from rich.console import Console
from rich.table import Table
from rich.text import Text

DIGITS = 4
"""Significant digits of a printed float."""

UNITS = (("_nm_per_rad", "N m/rad"), ("_nms_per_rad", "N m s/rad"), ("_mps2", "m/s^2"),
         ("_mps", "m/s"), ("_nm", "N m"), ("_kg", "kg"), ("_deg", "deg"), ("_cm", "cm"),
         ("_ms", "ms"), ("_hz", "Hz"), ("_pct", "%"), ("_n", "N"), ("_m", "m"), ("_s", "s"))
"""Key suffixes and their units, longest first."""

NAMED_UNITS = {"dt": "s", "objective": "m", "penalty": "m"}
"""Units of keys that carry no suffix."""

WRAP_CHARS = 24
"""A column with a longer cell wraps; the others keep each cell on one line."""

INLINE_ITEMS = 4
"""A mapping of at most this many scalars prints on its key's row; a longer one gets a
table of its own."""


def number(value: Any) -> str:
    """``value`` as printed in a table: floats to :data:`DIGITS` significant digits
    without trailing zeros, None as ``-``, booleans as yes/no, anything else as ``str``."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if not math.isfinite(value) or value == 0:
            return str(value) if value else "0"
        if 10 ** DIGITS <= abs(value) < 1e15:
            return f"{value:.0f}"  # every digit before the point
        return f"{value:.{DIGITS}g}"
    if isinstance(value, list | tuple):
        return ", ".join(number(v) for v in value)
    return str(value)


def split_unit(key: str) -> tuple[str, str]:
    """(name, unit) of a key: ``"jump_height_m"`` -> ``("jump_height", "m")``."""
    for suffix, unit in UNITS:
        if key.endswith(suffix) and len(key) > len(suffix):
            return key[: -len(suffix)], unit
    return key, NAMED_UNITS.get(key, "")


def shown(key: str, value: Any) -> Any:
    """``value`` of ``key`` ready for :func:`number`: a time stamp (a key ending in
    ``_at``, seconds since the epoch) as local date and time."""
    if key.endswith("_at") and _is_number(value):
        return datetime.fromtimestamp(value).strftime("%Y-%m-%d %H:%M:%S")
    return value


def header(key: str) -> str:
    """A column header with its unit: ``"jump_height (m)"``."""
    name, unit = split_unit(key)
    return f"{name} ({unit})" if unit else name


def _print(renderable: Any) -> None:
    """Print on the current ``sys.stdout`` at its width (80 columns when it is not a
    terminal), without markup or colour, and without trailing blanks."""
    width = Console(file=sys.stdout).width
    buffer = io.StringIO()
    Console(file=buffer, width=width, markup=False, emoji=False, highlight=False,
            color_system=None).print(renderable)
    for line in buffer.getvalue().splitlines():
        print(line.rstrip())


def table(columns: Sequence[str], rows: Sequence[Sequence[Any]], *,
          title: str | None = None) -> None:
    """Print one table; ``columns`` are shown as given, cells through :func:`number`,
    columns whose cells are all numbers right-aligned."""
    utf = (getattr(sys.stdout, "encoding", None) or "").lower().replace("-", "") == "utf8"
    t = Table(title=title, box=box.SIMPLE_HEAD if utf else box.ASCII2, show_edge=False,
              title_justify="left", pad_edge=False)
    cells = [[number(c) for c in row] for row in rows]
    for i, name in enumerate(columns):
        numeric = bool(rows) and all(_is_number(r[i]) for r in rows if r[i] is not None)
        text = any(len(r[i]) > WRAP_CHARS for r in cells)  # free text: the one to wrap
        t.add_column(Text(name), justify="right" if numeric else "left", no_wrap=not text,
                     overflow="fold" if text else "ellipsis",
                     min_width=None if text else max((len(r[i]) for r in cells), default=0))
    for row in cells:
        t.add_row(*(Text(c) for c in row))
    if title:
        print()
    _print(t)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _scalar(value: Any) -> bool:
    return value is None or isinstance(value, str | int | float | bool)


def render(obj: Mapping[str, Any], *, title: str | None = None) -> None:
    """Print a mapping: its scalars (and lists of scalars) as a two-column table, each
    name with its unit (:func:`header`), then each longer mapping, or list of mappings,
    as a table of its own."""
    rows: list[list[Any]] = []
    later: list[tuple[str, Any]] = []
    for key, value in obj.items():
        if _scalar(value) or (isinstance(value, list) and all(map(_scalar, value))):
            rows.append([header(key), shown(key, value)])
        elif isinstance(value, Mapping) and len(value) <= INLINE_ITEMS and all(
                map(_scalar, value.values())):
            rows.append([header(key),
                         ", ".join(f"{k}: {number(v)}" for k, v in value.items())])
        else:
            later.append((key, value))
    if rows:
        table(["quantity", "value"], rows, title=title)
    for key, value in later:
        _render_nested(key, value)


def _render_nested(key: str, value: Any) -> None:
    if isinstance(value, Mapping) and all(isinstance(v, Mapping) for v in value.values()):
        records = [{"name": k, **v} for k, v in value.items()]
        records_table(records, title=key)
    elif isinstance(value, Mapping) and all(map(_scalar, value.values())):
        table(["name", header(key)], list(value.items()), title=key)
    elif isinstance(value, list) and all(isinstance(v, Mapping) for v in value):
        records_table(value, title=key)
    else:
        _print(Text(f"{key}: {json.dumps(value, default=str)}"))


def records_table(records: Sequence[Mapping[str, Any]], *, title: str | None = None,
                  columns: Mapping[str, str] | None = None) -> None:
    """Print a list of mappings as a table, one row each: ``columns`` maps the keys shown
    to their headers (default: every key, in order of appearance, headed by
    :func:`header`); nested values are shown as JSON."""
    if columns is None:
        columns = {k: header(k) for k in dict.fromkeys(k for r in records for k in r)}
    rows = [[shown(k, _cell(r.get(k))) for k in columns] for r in records]
    table(list(columns.values()), rows, title=title)


def _cell(value: Any) -> Any:
    if _scalar(value) or (isinstance(value, list) and all(map(_scalar, value))):
        return value
    return json.dumps(value, default=str)


def emit(obj: Mapping[str, Any], as_json: bool) -> None:
    """Print ``obj`` as one line of JSON, or as tables (:func:`render`)."""
    if as_json:
        print(json.dumps(obj, indent=None, default=float))
    else:
        render(obj)


NOTE_COLUMNS = 80
"""A note on stderr wraps at this width, as tables do on a pipe."""


def note(text: str) -> None:
    """``msk: text`` on stderr, wrapped to :data:`NOTE_COLUMNS` with the lines after the
    first indented: a caution about the result that a reader of the table should not miss."""
    import textwrap

    print(textwrap.fill(f"msk: {text}", width=NOTE_COLUMNS, subsequent_indent="     "),
          file=sys.stderr)
