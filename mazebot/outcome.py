"""The outcome of a run: what happened, when, after how many turns and how far."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from typing import Any

EXIT_CODES = {"escaped": 0, "reached_goal": 0, "no_solution": 1, "interrupted": 130}
"""Exit status of `mazebot run` per outcome; any other outcome exits 1, bad input 2.
`no_solution` (the robot saw every cell of a maze without a path to its goal) is no
success either."""

SUCCESSES = {"escaped": "escaped", "reached_goal": "reached the goal"}
"""The outcomes of a run that did what it should (exit mazes, goal mazes), in words."""


def ordinal(n: int) -> str:
    """1st, 2nd, 3rd, 4th, ..., 11th, 12th, 13th, ..., 21st."""
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def turn_phrase(turn: int, corners: int) -> str:
    """'at 2nd turn'; past the route's last corner, 'after the last (6th) turn'."""
    if 0 < corners < turn:
        return f"after the last ({ordinal(corners)}) turn"
    return f"at {ordinal(turn)} turn"


def count_turns(turns: int) -> str:
    """'1 turn', '6 turns'."""
    return f"{turns} turn" if turns == 1 else f"{turns} turns"


def success_reason(outcome: str, turns: int, time_s: float) -> str:
    """A referee's success in words: 'escaped after 6 turns at 37.35 s'."""
    return f"{SUCCESSES[outcome]} after {count_turns(turns)} at {time_s:.2f} s"


@dataclass
class Outcome:
    """`turns` counts the tree's Turn actions that succeeded, the one count every reason
    gives. `failed_at_turn` is the route turn of a failure's cause (a referee's); what the
    referee found (cause, faults, the models' slips and misreads) is in `details`.
    `overruns` counts the ticks that took longer than their period (on hardware: the link
    or the tree too slow for --tick-s)."""

    outcome: str  # escaped, reached_goal, failed, collision, stuck, loop, timeout, ...
    reason: str
    time_s: float
    ticks: int
    turns: int
    distance_cm: float
    judged_by: str  # tree, referee or runner
    failed_at_turn: int | None = None
    details: dict[str, Any] = field(default_factory=dict)
    overruns: int = 0

    @property
    def exit_code(self) -> int:
        return EXIT_CODES.get(self.outcome, 1)

    def as_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["time_s"] = round(self.time_s, 3)
        data["distance_cm"] = round(self.distance_cm, 1)
        return data

    def to_json(self) -> str:
        return json.dumps(self.as_dict(), sort_keys=False)
