"""The paper's run in the simulator, as a user starts it, and its backtracking variant."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from mazebot.cli import main
from mazebot.compiler import compile_tree

ROOT = Path(__file__).resolve().parent.parent
HILL_CLIMB = str(ROOT / "trees" / "hill_climb.yaml")
BACKTRACK = str(ROOT / "trees" / "hill_climb_backtrack.yaml")
PAPER = str(ROOT / "mazes" / "paper.yaml")
DEAD_END = str(ROOT / "mazes" / "dead_end.yaml")


def run_json(capsys, *args: str) -> dict:
    main(["run", *args, "--json"])
    return json.loads(capsys.readouterr().out)


def test_the_default_run_is_the_paper_robot_escaping_the_paper_maze(capsys) -> None:
    outcome = run_json(capsys, HILL_CLIMB)  # defaults: sim backend, paper maze, paper robot
    assert outcome["outcome"] == "escaped" and outcome["judged_by"] == "referee"
    assert outcome["turns"] == 6
    assert outcome["time_s"] == pytest.approx(37, rel=0.2)
    assert outcome["distance_cm"] == pytest.approx(350, rel=0.2)


def test_the_same_seed_writes_the_same_trace_and_another_seed_does_not(tmp_path, capsys) -> None:
    traces = {}
    for name, seed in (("a", "3"), ("b", "3"), ("c", "4")):
        path = tmp_path / f"{name}.jsonl"
        main(["run", HILL_CLIMB, "--preset", "paper", "--seed", seed, "--trace", str(path)])
        traces[name] = path.read_bytes()
    capsys.readouterr()
    assert traces["a"] == traces["b"]
    assert traces["a"] != traces["c"]
    fresh = tmp_path / "fresh.jsonl"
    command = [sys.executable, "-m", "mazebot", "run", HILL_CLIMB, "--preset", "paper"]
    subprocess.run(
        [*command, "--seed", "3", "--trace", str(fresh)], check=False, capture_output=True
    )
    assert fresh.read_bytes() == traces["a"]  # byte for byte, in a fresh process


def test_the_literal_hill_climber_fails_in_the_dead_end_maze_with_a_reason(capsys) -> None:
    outcome = run_json(capsys, HILL_CLIMB, "--maze", DEAD_END)
    assert outcome["outcome"] in {"collision", "stuck", "loop", "false_exit"}
    assert outcome["judged_by"] == "referee"
    assert outcome["failed_at_turn"] is not None
    assert f"failed at {outcome['failed_at_turn']}" in outcome["reason"]


@pytest.mark.parametrize("maze", [PAPER, DEAD_END])
def test_the_backtracking_tree_escapes_both_mazes(capsys, maze) -> None:
    outcome = run_json(capsys, BACKTRACK, "--maze", maze)
    assert outcome["outcome"] == "escaped", outcome["reason"]


def test_the_backtracking_tree_shares_tremauxs_marking_subtrees_by_include() -> None:
    tree = compile_tree(BACKTRACK)
    for name in ("MarkedCells", "BackFromOldCell", "TurnIfMarksBelow", "Retrace"):
        assert tree.source.trees[name].mark.file.endswith("lib/passages.yaml")
    assert "MarkedCells:" not in Path(BACKTRACK).read_text()
