"""Generated mazes written as YAML files for the tests that run trees on them."""

from __future__ import annotations

from pathlib import Path

from mazebot.generate import generate
from mazebot.maze_writer import to_yaml


def generated_file(
    folder: Path,
    name: str,
    size: tuple[int, int],
    algorithm: str,
    *,
    goal: str,
    seed: int,
    braid_pct: float = 0.0,
) -> Path:
    """One generated maze of 30 cm cells, written to `folder/name.yaml`."""
    maze = generate(*size, algorithm, braid_pct=braid_pct, goal=goal, seed=seed)
    path = folder / f"{name}.yaml"
    path.write_text(to_yaml(maze, name, "a test maze", 30), encoding="utf-8")
    return path
