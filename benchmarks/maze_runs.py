"""Shared by the maze measurements (agreement.py, exit_mazes.py): generated mazes written to
a folder as `mazebot maze generate` writes them, and `mazebot trials --jsonl` run on them as
a user runs it, its rows read back."""

from __future__ import annotations

import contextlib
import io
import json
import shlex
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mazebot import cli

ROOT = Path(__file__).resolve().parent.parent


def generate_argv(
    size: str, goal: str, braid_pct: float, seed: int, out: str, cell_cm: float | None = None
) -> list[str]:
    """The `mazebot maze generate` arguments that write one maze."""
    argv = ["maze", "generate", "--size", size, "--goal", goal, "--braid-pct", f"{braid_pct:g}"]
    argv += ["--seed", str(seed), *(["--cell-cm", f"{cell_cm:g}"] if cell_cm else []), "-o", out]
    return argv


def write_mazes(
    folder: Path,
    size: str,
    goal: str,
    braid_pct: float,
    seeds: Sequence[int],
    suffix: str,
    cell_cm: float | None = None,
) -> list[Path]:
    """One maze a seed, written by `mazebot maze generate` (run here, in this process)."""
    paths = []
    for seed in seeds:
        path = folder / f"{goal}_{size}_braid{braid_pct:g}_seed{seed:03d}{suffix}"
        argv = generate_argv(size, goal, braid_pct, seed, str(path), cell_cm)
        with contextlib.redirect_stdout(io.StringIO()) as said:
            code = cli.main(argv)
        if code != 0:
            sys.exit(f"mazebot {shlex.join(argv)} exited {code}: {said.getvalue()}")
        paths.append(path)
    return paths


def shown(path: str | Path) -> str:
    """A path as the printed command shows it: relative to the checkout where inside it."""
    try:
        return str(Path(path).resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def trials(
    tree: str | Path, mazes: Sequence[Path], options: Sequence[str]
) -> dict[str, dict[str, Any]]:
    """`mazebot trials TREE --maze MAZES... -n 1 --jsonl OPTIONS`: its row for each maze
    (by the maze's path). Prints the command (the mazes abbreviated) first."""
    argv = ["trials", str(tree), "--maze", *map(str, mazes), "-n", "1", "--jsonl", *options]
    first, last = shown(mazes[0]), Path(mazes[-1]).name
    maze_text = first if len(mazes) == 1 else f"{first} ... {last} ({len(mazes)} mazes)"
    print(
        f"$ mazebot trials {shown(tree)} --maze {maze_text} -n 1 --jsonl {shlex.join(options)}",
        flush=True,
    )
    done = subprocess.run(
        [sys.executable, "-m", "mazebot", *argv, "--no-progress"],
        capture_output=True,
        text=True,
        check=False,
        cwd=ROOT,
    )
    if done.returncode not in (0, 1):  # 1: some run did not escape, which is measured
        sys.exit(f"mazebot trials exited {done.returncode}:\n{done.stderr}")
    rows = [json.loads(line) for line in done.stdout.splitlines() if line.strip()]
    by_maze = {row["maze"]: row for row in rows}
    missing = [str(m) for m in mazes if str(m) not in by_maze]
    if missing:
        sys.exit(f"mazebot trials gave no row for {missing[:3]}:\n{done.stderr}")
    return by_maze


def cells_driven(row: dict[str, Any], cell_cm: float) -> float:
    """The distance a trial drove, in cells."""
    return float(row["distance_cm"]) / cell_cm


def same_cells(driven: float, moves: int) -> bool:
    """A run drove the cells of a grid run: within 2 % (the body weaves a little on its way,
    and the referee ends a goal run as it enters the goal cell) and 0.75 of a cell."""
    return abs(driven - moves) <= 0.75 + 0.02 * moves
