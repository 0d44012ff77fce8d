"""The robot's map in the trace: written when it changes, read back and checked, and true.

A wall follower on a small generated maze writes its map into the trace; the last map must
agree with the maze's real walls wherever the robot has been (SenseWalls, seen through the
trace); a malformed map record is refused at its line.
"""

from __future__ import annotations

import contextlib
import io
import itertools
import json
from pathlib import Path
from typing import Any

import pytest

from mazebot.blackboard import RunBlackboard
from mazebot.cell_map import STEPS, CellMap, CellPose
from mazebot.cli import main
from mazebot.errors import MazebotError
from mazebot.maze import Maze, load_maze
from mazebot.maze_grid import between
from mazebot.trace import Trace, TraceWriter, load_trace
from mazebot.trace_check import problem
from mazebot.trace_maps import MapWriter

ROOT = Path(__file__).resolve().parent.parent
WALL_FOLLOWER = ROOT / "trees" / "wall_follower.yaml"
HILL_CLIMB = ROOT / "trees" / "hill_climb.yaml"


def mazebot(*argv: str) -> tuple[int, str]:
    """Run a mazebot command in this process: (exit status, what it printed)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        code = main(list(argv))
    return code, out.getvalue()


def wall_follower_run(folder: Path) -> tuple[Path, Path]:
    """(maze file, trace file) of the left-hand wall follower on a generated 5x5 exit maze."""
    maze = folder / "m.yaml"
    trace = folder / "run.jsonl"
    generate = ["maze", "generate", "--size", "5x5", "--goal", "exit", "--cell-cm", "30"]
    assert mazebot(*generate, "--seed", "1", "-o", str(maze))[0] == 0
    code, out = mazebot("run", str(WALL_FOLLOWER), "--maze", str(maze), "--trace", str(trace))
    assert code == 0, out  # escaped: the map below is of a whole way out
    return maze, trace


@pytest.fixture(scope="module")
def run_files(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    return wall_follower_run(tmp_path_factory.mktemp("wall_follower"))


@pytest.fixture(scope="module")
def trace(run_files: tuple[Path, Path]) -> Trace:
    return load_trace(run_files[1])


def true_wall(maze: Maze, cell: tuple[int, int], side: int) -> bool:
    """Whether the maze has a wall on the east (0) or north (1) side of a cell."""
    size = maze.cell_cm

    def post(x: float, y: float) -> tuple[int, int]:
        return round(x / size), round(y / size)

    walls = {tuple(sorted((post(w.x1, w.y1), post(w.x2, w.y2)))) for w in maze.unit_walls()}
    other = cell[0] + STEPS[side][0], cell[1] + STEPS[side][1]
    return between(cell, other) in walls


def known_sides(record: dict[str, Any]) -> dict[tuple[int, int, int], bool]:
    """(col, row, side 0 or 1) -> wall, for every side the map knows."""
    known = {(c, r, s): True for c, r, s in record["walls"]}
    known.update({(c, r, s): False for c, r, s in record["open"]})
    return known


# -- what the runner writes


def test_a_wall_follower_writes_its_map_as_it_changes(trace: Trace) -> None:
    assert len(trace.maps) >= 10  # a map a cell at least: 12 cells entered on the way out
    first, last = trace.maps[0], trace.final_map()
    assert last is trace.maps[-1] and last["entry"] == "map"
    assert first["size"] == [5, 5] and first["cell_cm"] == 30.0
    assert first["pose"] == [0, 0, 1, 0]  # the start: cell 0,0 facing north, no turns yet
    assert [0, 0, 1] in first["visits"]
    times = [record["t"] for record in trace.maps]
    assert trace.stop is not None
    assert times == sorted(times) and times[-1] == trace.stop["t"]
    content = [{k: v for k, v in r.items() if k != "t"} for r in trace.maps]
    assert all(a != b for a, b in itertools.pairwise(content)), "a map written twice"
    visits = [sum(n for *_, n in record["visits"]) for record in trace.maps]
    assert visits == sorted(visits) and visits[-1] > visits[0]  # entries only ever add up


def test_a_map_follows_the_tick_that_changed_it_and_the_last_comes_before_the_stop(
    run_files: tuple[Path, Path],
) -> None:
    lines = [json.loads(line) for line in run_files[1].read_text().splitlines()]
    kinds = [
        next((k for k in ("header", "map", "stop", "outcome") if k in r), "tick") for r in lines
    ]
    assert kinds[0] == "header" and kinds[-2:] == ["stop", "outcome"]
    assert kinds[-3] == "map"  # the final map, its last pose (the run ends mid-move)
    for i, kind in enumerate(kinds[:-3]):
        if kind == "map":
            before = lines[i - 1]
            assert "status" in before, f"line {i + 1}: a map not after its tick"
            assert lines[i]["map"]["t"] == before["t"]


def test_the_last_map_agrees_with_the_maze_wherever_the_robot_went(
    run_files: tuple[Path, Path], trace: Trace
) -> None:
    maze = load_maze(run_files[0])
    record = trace.final_map()
    assert record is not None
    known = known_sides(record)
    visited = {(c, r) for c, r, _ in record["visits"] if 0 <= c < 5 and 0 <= r < 5}
    assert len(visited) >= 9  # the shortest way out is 9 cells
    checked = 0
    for col, row in visited:
        sides = [(col, row, 0), (col, row, 1), (col - 1, row, 0), (col, row - 1, 1)]
        seen = [side for side in sides if side in known]
        assert len(seen) >= 3, f"cell {col},{row}: the robot knows {len(seen)} of its sides"
        for c, r, s in seen:
            truth = true_wall(maze, (c, r), s)
            assert known[c, r, s] == truth, (
                f"the map says {'a wall' if known[c, r, s] else 'open'} on the "
                f"{'east' if s == 0 else 'north'} side of {c},{r}; the maze says otherwise"
            )
            checked += 1
    assert checked >= 3 * len(visited)


def test_a_tree_without_a_map_writes_none(tmp_path: Path) -> None:
    trace = tmp_path / "hill.jsonl"
    assert mazebot("run", str(HILL_CLIMB), "--trace", str(trace))[0] == 0
    assert '"map"' not in trace.read_text()
    loaded = load_trace(trace)
    assert loaded.maps == [] and loaded.final_map() is None


# -- the writer on its own


def blackboard_with_map(*poses: str) -> tuple[RunBlackboard, CellMap]:
    board = RunBlackboard(["map", *poses])
    cell_map = CellMap(3, 2, 18.0, 1.2, "exit")
    board.set("map", cell_map)
    for k, name in enumerate(poses):
        board.set(name, CellPose((k, 0), 1))
    return board, cell_map


def written(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line)["map"] for line in path.read_text().splitlines()]


def test_a_map_is_written_when_it_changed_and_at_the_end_when_the_pose_did(
    tmp_path: Path,
) -> None:
    board, cell_map = blackboard_with_map("pose")
    writer = TraceWriter(tmp_path / "maps.jsonl")
    maps = MapWriter(board, writer)
    maps.write_changed(0.0)
    maps.write_changed(0.05)  # nothing changed
    cell_map.set_wall((0, 0), 0, True)
    maps.write_changed(0.1)
    maps.write_final(0.15)  # as the last record says
    board.get("pose").turn(-1)
    maps.write_final(0.2)  # the pose turned
    board.set("map", CellMap(3, 2, 18.0, 1.2, "exit"))  # a new map, its count 0 again
    maps.write_changed(0.25)
    board.close()
    writer.close()
    records = written(tmp_path / "maps.jsonl")
    assert [r["t"] for r in records] == [0.0, 0.1, 0.2, 0.25]
    assert records[0]["walls"] == [] and records[1]["walls"] == [[0, 0, 0]]
    assert records[2]["pose"] == [0, 0, 0, -1] and records[3]["walls"] == []
    assert all(r["entry"] == "map" and problem("map", r) == "" for r in records)


@pytest.mark.parametrize(
    ("poses", "expected"), [(("a", "pose"), [1, 0, 1, 0]), (("other",), [0, 0, 1, 0]), ((), None)]
)
def test_the_pose_written_is_the_entry_pose_else_the_only_one(
    tmp_path: Path, poses: tuple[str, ...], expected: list[int] | None
) -> None:
    board, _ = blackboard_with_map(*poses)
    writer = TraceWriter(tmp_path / "maps.jsonl")
    MapWriter(board, writer).write_changed(1.0)
    board.close()
    writer.close()
    (record,) = written(tmp_path / "maps.jsonl")
    assert record.get("pose") == expected


def test_a_snapshot_holds_its_own_runs_entries_that_have_values() -> None:
    board, _ = blackboard_with_map("pose")
    other = RunBlackboard(["map", "pose", "later"])  # another run's entries of the same names
    other.set("map", 1)
    try:
        assert board.snapshot() == {k: board.get(k) for k in board.keys if board.exists(k)}
        assert isinstance(board.snapshot()["map"], CellMap)  # not the other run's 1
        assert other.snapshot() == {"map": 1}
    finally:
        board.close()
        other.close()


# -- reading back


def trace_with_map(path: Path, record: Any) -> Path:
    tick = {"t": 0.0, "readings": {}, "status": ""}
    lines = [{"header": {"nodes": []}}, tick, {"map": record}]
    path.write_text("".join(json.dumps(line) + "\n" for line in lines), encoding="utf-8")
    return path


GOOD = {
    "size": [3, 2],
    "cell_cm": 18.0,
    "walls": [[-1, 0, 0], [0, 0, 1]],
    "open": [[0, 0, 0]],
    "visits": [[0, 0, 1], [1, 0, 2]],
    "pose": [1, 0, 0, -1],
    "t": 0.0,
    "entry": "map",
}


def test_a_good_map_record_is_read_back(tmp_path: Path) -> None:
    loaded = load_trace(trace_with_map(tmp_path / "run.jsonl", GOOD))
    assert loaded.maps == [GOOD] and loaded.final_map() == GOOD and len(loaded.ticks) == 1


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"walls": None}, "a map needs 'walls'"),
        ({"size": [0, 2]}, "the map's 'size' must be [columns, rows], whole numbers from 1 to 256"),
        ({"cell_cm": "18"}, "the map's 'cell_cm' must be a finite number"),
        ({"walls": [[0, 0, 2]]}, "the map's 'walls' has [0, 0, 2]: each must be [col, row, side]"),
        ({"open": [[0, 0]]}, "the map's 'open' has [0, 0]: each must be [col, row, side]"),
        ({"walls": [[4, 0, 0]]}, "col from -1 to 3, row from -1 to 2"),
        (
            {"visits": [[0, 0, 0]]},
            "the map's 'visits' has [0, 0, 0]: each must be [col, row, times]",
        ),
        ({"visits": {"0,0": 1}}, "the map's 'visits' must be a list of [col, row, times]"),
        ({"pose": [0, 0, 4, 0]}, "the map's 'pose' must be [col, row, heading, turns]"),
        ({"pose": [0.5, 0, 1, 0]}, "the map's 'pose' must be"),
        ({"entry": 3}, "the map's 'entry' must be a string"),
    ],
)
def test_a_malformed_map_record_is_refused_at_its_line(
    tmp_path: Path, change: dict[str, Any], message: str
) -> None:
    record = {k: v for k, v in {**GOOD, **change}.items() if v is not None}
    path = trace_with_map(tmp_path / "run.jsonl", record)
    with pytest.raises(MazebotError) as error:
        load_trace(path)
    said = str(error.value)
    assert said.startswith(f"{path}:3:1: not a mazebot trace: "), said
    assert message in said


def test_a_map_record_that_is_no_object_is_refused(tmp_path: Path) -> None:
    with pytest.raises(MazebotError, match=r"run\.jsonl:3:1: .*the map must be an object"):
        load_trace(trace_with_map(tmp_path / "run.jsonl", [1, 2]))
