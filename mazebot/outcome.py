"""The outcome of a run: what happened, when, after how many turns and how far."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from typing import Any

EXIT_CODES = {"escaped": 0, "interrupted": 130}
"""Exit status of `mazebot run` per outcome; any other outcome exits 1, bad input 2."""


@dataclass
class Outcome:
    """`turns` counts the tree's completed Turn actions; a referee's own count of the
    robot's 90 degree heading changes, and what its models did, are in `details`."""

    outcome: str  # escaped, failed, collision, stuck, loop, timeout, interrupted
    reason: str
    time_s: float
    ticks: int
    turns: int
    distance_cm: float
    judged_by: str  # tree, referee or runner
    failed_at_turn: int | None = None
    details: dict[str, Any] = field(default_factory=dict)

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
