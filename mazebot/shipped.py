"""The example files mazebot ships: trees, mazes, robot profiles and mock scenarios.

In a wheel they are package data under `mazebot/examples/`, found with importlib.resources;
in a checkout they are the folders at its top. A shipped file can be named without a path:
`hill_climb` is `trees/hill_climb.yaml`, `paper` in `--maze` is `mazes/paper.yaml`.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from importlib.resources import files
from pathlib import Path

KINDS = ("trees", "mazes", "robots", "scenarios")


def examples_root() -> Path:
    """The folder that holds trees/, mazes/, robots/ and scenarios/."""
    shipped = Path(str(files("mazebot"))) / "examples"
    return shipped if shipped.is_dir() else Path(__file__).resolve().parent.parent


def find(name: str | Path, *kinds: str) -> Path:
    """The file a user named: the path as given if it exists, else the shipped example of
    one of `kinds` (all if none: `hill_climb`, `hill_climb.yaml` or `trees/hill_climb.yaml`),
    else the path as given, for its loader to report as missing."""
    path = Path(name)
    if path.is_absolute() or _is(path, Path.exists):
        return path
    root = examples_root()
    for kind in kinds or KINDS:
        for candidate in (root / kind / path, root / kind / f"{path}.yaml"):
            if _is(candidate, Path.is_file):
                return candidate
    return root / path if _is(root / path, Path.is_file) else path


def _is(path: Path, test: Callable[[Path], bool]) -> bool:
    """`test(path)`, False where the name itself is bad (too long, a NUL in it): its
    loader then says so."""
    try:
        return test(path)
    except (OSError, ValueError):
        return False


def copy_examples(target: Path) -> tuple[list[Path], list[Path]]:
    """Copy every shipped example into `target`, keeping files already there (they may
    be a user's edits). Returns the files (copied, kept)."""
    root = examples_root()
    copied: list[Path] = []
    kept: list[Path] = []
    for kind in KINDS:
        for source in sorted((root / kind).rglob("*")):
            if not source.is_file() or "__pycache__" in source.parts:
                continue
            destination = target / source.relative_to(root)
            if destination.exists():
                kept.append(destination)
                continue
            destination.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, destination)
            copied.append(destination)
    return copied, kept


DEFAULT_ROBOT = find("ev3_paper", "robots")
DEFAULT_MAZE = find("paper", "mazes")
DEFAULT_SCENARIO = find("paper", "scenarios")
