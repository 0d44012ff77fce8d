"""The settings of one run: every input that decides it, as the command line gives them."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from mazebot.shipped import DEFAULT_ROBOT


@dataclass(frozen=True)
class RunSettings:
    """Everything that decides a run."""

    tree: str
    backend: str = "sim"
    maze: str | None = None
    cell_cm: float | None = None  # --cell-cm: a text maze's cell size, or a YAML maze's override
    robot: str = str(DEFAULT_ROBOT)
    scenario: str | None = None
    seed: int = 0
    preset: str | None = None
    address: str | None = None
    link: str = "agent"  # --link: the brick agent, or RPyC
    overrides: dict[str, Any] = field(default_factory=dict)
    model: dict[str, float] = field(default_factory=dict)  # --model: section.field -> number
    tick_s: float = 0.05
    time_limit_s: float = 300.0
    trace: str | None = None
