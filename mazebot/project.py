"""Where the project's own files live: the default robot, maze and scenario."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_ROBOT = ROOT / "robots" / "ev3_paper.yaml"
DEFAULT_MAZE = ROOT / "mazes" / "paper.yaml"
