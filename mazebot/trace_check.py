"""The shape of a trace's records, checked as they are read back: what the pictures use
has the type and range it must, or the line is an error at its file:line.

A trace mazebot wrote always passes; a trace edited by hand, cut short or garbled is
refused with the field that is wrong, never drawn half-way or crashed on.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from contextlib import suppress
from typing import Any

from mazebot.robot import NOTHING_IN_RANGE_CM

LETTERS = frozenset("SFR-")
"""The status letters of a tick (mazebot.trace.STATUS_LETTERS)."""

Check = Callable[[Any], str]
"""A field's check: '' when the value is right, else what it should be."""


def number(low: float = -math.inf, high: float = math.inf) -> Check:
    def check(value: Any) -> str:
        if isinstance(value, int | float) and not isinstance(value, bool):
            with suppress(OverflowError):  # an integer of hundreds of digits is no float
                if math.isfinite(float(value)) and low <= value <= high:
                    return ""
        span = "" if math.isinf(low) and math.isinf(high) else f" from {low:g} to {high:g}"
        return f"a finite number{span}"

    return check


def whole(low: int = 0) -> Check:
    def check(value: Any) -> str:
        ok = isinstance(value, int) and not isinstance(value, bool) and value >= low
        return "" if ok else f"a whole number of at least {low}"

    return check


def text(value: Any) -> str:
    return "" if isinstance(value, str) else "a string"


def optional(check: Check) -> Check:
    def maybe(value: Any) -> str:
        return "" if value is None else check(value) and f"{check(value)} or null"

    return maybe


def numbers(count: int) -> Check:
    def check(value: Any) -> str:
        ok = isinstance(value, list) and len(value) == count
        return "" if ok and not any(number()(v) for v in value) else f"{count} finite numbers"

    return check


def readings(value: Any) -> str:
    within = number(0.0, NOTHING_IN_RANGE_CM)
    if isinstance(value, dict) and all(
        isinstance(k, str) and not within(v) for k, v in value.items()
    ):
        return ""
    return f"distances in cm by sensor name, each from 0 to {NOTHING_IN_RANGE_CM:g}"


def status(value: Any) -> str:
    return "" if isinstance(value, str) and set(value) <= LETTERS else "letters of S, F, R, -"


def nodes(value: Any) -> str:
    ok = isinstance(value, list) and all(
        isinstance(n, list) and len(n) == 3 and all(isinstance(s, str) for s in n) for n in value
    )
    return "" if ok else "a list of [path, name, type] strings"


def mapping(value: Any) -> str:
    return "" if isinstance(value, dict) else "an object"


HEADER = {
    "tree": optional(text),
    "maze": optional(text),
    "robot": optional(text),
    "backend": optional(text),
    "cell_cm": optional(number(1, 1000)),
    "tick_s": number(0.001, 1),
    "nodes": nodes,
}
TICK = {
    "t": number(),
    "readings": readings,
    "command": numbers(2),
    "wheels": numbers(2),
    "status": status,
    "pose": numbers(3),
    "active": text,
}
REQUIRED_IN_TICK = ("t", "readings", "status")
STOP = {"t": number(), "command": numbers(2), "wheels": numbers(2), "pose": numbers(3)}
OUTCOME = {
    "outcome": text,
    "reason": text,
    "time_s": number(0),
    "turns": whole(),
    "distance_cm": number(0),
    "failed_at_turn": optional(whole(1)),
    "details": mapping,
}
DETAILS = {"cause": optional(text), "route_turns": whole(), "faults": lambda v: _faults(v)}
FAULT = {
    "kind": text,
    "t": number(0),
    "route_turn": whole(),
    "x_cm": number(),
    "y_cm": number(),
    "what": text,
}


def problem(kind: str, record: Any) -> str:
    """What is wrong with a record of `kind` (header, tick, map, stop, outcome), or ''."""
    if not isinstance(record, dict):
        return f"the {kind} must be an object"
    if kind == "map":
        return map_problem(record)
    fields = {"header": HEADER, "tick": TICK, "stop": STOP, "outcome": OUTCOME}[kind]
    if kind == "tick":
        missing = [key for key in REQUIRED_IN_TICK if key not in record]
        if missing:
            return f"a tick needs '{missing[0]}'"
    found = _fields(record, fields, kind)
    if found or kind != "outcome":
        return found
    return _fields(record.get("details") or {}, DETAILS, "outcome's details")


def _fields(record: dict[str, Any], fields: dict[str, Check], kind: str) -> str:
    for key, check in fields.items():
        if key in record and (should := check(record[key])):
            return f"the {kind}'s '{key}' must be {should}"
    return ""


MAP_MAX_CELLS = 256
"""The most columns or rows a map has (mazebot.cell_map.parse_size)."""
Span = tuple[int | None, int | None]
"""The lowest and highest whole number a place of a list takes; None: no bound."""


def _map_size(value: Any) -> str:
    ok = _within(value, [(1, MAP_MAX_CELLS), (1, MAP_MAX_CELLS)])
    return "" if ok else f"[columns, rows], whole numbers from 1 to {MAP_MAX_CELLS}"


MAP = {"size": _map_size, "cell_cm": number(0.001, 1000), "t": number(), "entry": text}
REQUIRED_IN_MAP = ("size", "cell_cm", "walls", "open", "visits")


def map_problem(record: dict[str, Any]) -> str:
    """What is wrong with a map record (mazebot.trace_maps), or ''. Its cells may be one
    outside the maze (an exit), no further; a wall or opening is the east (0) or north (1)
    side of a cell; a visit counts from 1; the pose is [col, row, heading 0-3, turns]."""
    missing = [key for key in REQUIRED_IN_MAP if key not in record]
    if missing:
        return f"a map needs '{missing[0]}'"
    if found := _fields(record, MAP, "map"):
        return found
    cols, rows = record["size"]
    place: list[Span] = [(-1, cols), (-1, rows)]
    cell = f"col from -1 to {cols}, row from -1 to {rows}"
    side = f"[col, row, side] of whole numbers ({cell}, side 0: east or 1: north)"
    lists = {
        "walls": (side, [*place, (0, 1)]),
        "open": (side, [*place, (0, 1)]),
        "visits": (
            f"[col, row, times] of whole numbers ({cell}, times from 1)",
            [*place, (1, None)],
        ),
    }
    for key, (what, spans) in lists.items():
        value = record[key]
        if not isinstance(value, list):
            return f"the map's '{key}' must be a list of {what}"
        wrong = [item for item in value if not _within(item, spans)]
        if wrong:
            return f"the map's '{key}' has {json.dumps(wrong[0])[:40]}: each must be {what}"
    if "pose" in record and not _within(record["pose"], [*place, (0, 3), (None, None)]):
        pose = f"[col, row, heading, turns] of whole numbers ({cell}, heading 0 to 3)"
        return f"the map's 'pose' must be {pose}"
    return ""


def _within(value: Any, spans: list[Span]) -> bool:
    """A list of whole numbers, one for each span, each within its span."""
    if not (isinstance(value, list) and len(value) == len(spans)):
        return False
    return all(
        isinstance(v, int)
        and not isinstance(v, bool)
        and (low is None or v >= low)
        and (high is None or v <= high)
        for v, (low, high) in zip(value, spans, strict=True)
    )


def _faults(value: Any) -> str:
    if not isinstance(value, list):
        return "a list of faults"
    for fault in value:
        if not isinstance(fault, dict):
            return "a list of fault objects"
        for key, check in FAULT.items():
            if should := check(fault.get(key)):
                return f"a list of faults whose '{key}' is {should}"
    return ""
