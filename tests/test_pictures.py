"""Pictures of a run: the plot (PNG) and the animation (GIF) drawn from a trace."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path
from typing import Any

import pytest
from matplotlib.collections import LineCollection
from PIL import Image

from mazebot.animate import FAULT_PX, HOLD_LAST_MS, Pixels, animate_run, frame_ticks
from mazebot.errors import MazebotError
from mazebot.maze import Maze, load_maze
from mazebot.plot import (
    FAULT_STYLES,
    decision_points,
    load_run,
    plot_run,
    run_figure,
    turn_starts,
    world_bounds,
)

ROOT = Path(__file__).resolve().parent.parent
PAPER_MAZE = ROOT / "mazes" / "paper.yaml"
ROBOT = ROOT / "robots" / "ev3_paper.yaml"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

# The nodes of a small hill climber: drive, compare, turn left or turn right.
NODES = [
    ["Climb/Sequence[0]/DriveUntil", "DriveUntil", "DriveUntil"],
    ["Climb/Fallback[0]/Sequence[0]/SensorGreater", "SensorGreater", "SensorGreater"],
    ["Climb/Fallback[0]/Sequence[1]/Turn", "Turn", "Turn"],
    ["Climb/Fallback[1]/Turn", "Turn", "Turn"],
]
DRIVING, TURNING_LEFT, TURNING_RIGHT = "R---", "SSR-", "SF-R"
DONE_LEFT, DONE_RIGHT = "SSS-", "SF-S"


def header(maze: str | None = str(PAPER_MAZE), **more: Any) -> dict[str, Any]:
    return {
        "tree": "trees/hill_climb.yaml",
        "backend": "sim",
        "maze": maze,
        "robot": str(ROBOT),
        "seed": 0,
        "params": {},
        "tick_s": 0.1,
        "nodes": NODES,
        **more,
    }


def write_trace(
    path: Path, ticks: list[dict[str, Any]], outcome: dict[str, Any] | None, **more: Any
) -> Path:
    lines = [{"header": header(**more)}, *ticks] + ([{"outcome": outcome}] if outcome else [])
    path.write_text("".join(json.dumps(line) + "\n" for line in lines), encoding="utf-8")
    return path


def route_ticks(maze: Maze, speed_cm_s: float = 10.0, tick_s: float = 0.1) -> list[dict[str, Any]]:
    """A robot that drives the maze's route cell centre to cell centre, out through the exit,
    turning 90 degrees in place (in 10 ticks) at each corner, as a trace's ticks."""
    cells = maze.route()
    (c1, r1), (c2, r2) = cells[-2], cells[-1]
    centres = [maze.cell_centre(*cell) for cell in [*cells, (2 * c2 - c1, 2 * r2 - r1)]]
    ticks: list[dict[str, Any]] = []
    heading = maze.start.heading_deg

    def tick(x: float, y: float, status: str, active: str) -> None:
        readings = {"front": 20.0, "left": 9.0, "right": 9.0}
        ticks.append(
            {
                "t": round(len(ticks) * tick_s, 4),
                "readings": readings,
                "command": [0.0, 0.0],
                "wheels": [0.0, 0.0],
                "status": status,
                "pose": [x, y, heading],
                "active": active,
            }
        )

    step = speed_cm_s * tick_s
    for (xa, ya), (xb, yb) in itertools.pairwise(centres):
        direction = math.degrees(math.atan2(yb - ya, xb - xa))
        turn = (direction - heading + 180) % 360 - 180
        if abs(turn) > 1:
            left = turn > 0
            for k in range(10):
                heading += turn / 10
                status = (TURNING_LEFT if left else TURNING_RIGHT) if k < 9 else None
                tick(xa, ya, status or (DONE_LEFT if left else DONE_RIGHT), "Turn")
        heading = direction
        n = round(math.dist((xa, ya), (xb, yb)) / step)
        for k in range(n):
            tick(xa + (xb - xa) * k / n, ya + (yb - ya) * k / n, DRIVING, "DriveUntil")
    tick(*centres[-1], DRIVING, "DriveUntil")
    return ticks


def escaped(ticks: list[dict[str, Any]], turns: int = 6) -> dict[str, Any]:
    return {
        "outcome": "escaped",
        "reason": "out of the maze",
        "time_s": ticks[-1]["t"],
        "ticks": len(ticks),
        "turns": turns,
        "distance_cm": 375.0,
        "judged_by": "referee",
        "failed_at_turn": None,
    }


@pytest.fixture(scope="module")
def paper() -> Maze:
    return load_maze(PAPER_MAZE)


@pytest.fixture
def route_trace(tmp_path: Path, paper: Maze) -> Path:
    ticks = route_ticks(paper)
    return write_trace(tmp_path / "run.jsonl", ticks, escaped(ticks))


def fault(kind: str, t: float, x_cm: float, y_cm: float, route_turn: int = 1) -> dict[str, Any]:
    """A fault as the simulator's outcome lists it in details["faults"]."""
    what = "turned 23° of 90° (slipped)" if kind == "incomplete turn" else "left read 255 cm"
    return {
        "kind": kind,
        "t": t,
        "route_turn": route_turn,
        "x_cm": x_cm,
        "y_cm": y_cm,
        "what": what,
    }


FAULTS = [
    fault("sensor misread", 1.5, 45.0, 15.0),
    fault("incomplete turn", 3.0, 75.0, 45.0, 2),
    fault("sensor misread", 4.2, 15.0, 75.0, 2),
]


@pytest.fixture
def fault_trace(tmp_path: Path, paper: Maze) -> Path:
    ticks = route_ticks(paper)
    outcome = {**escaped(ticks), "details": {"cause": "incomplete turn", "faults": FAULTS}}
    return write_trace(tmp_path / "faults.jsonl", ticks, outcome)


# -- decision points and turns


def status_ticks(*statuses: str) -> list[dict[str, Any]]:
    return [{"t": k * 0.1, "status": s} for k, s in enumerate(statuses)]


def test_decision_points_are_comparisons_that_finish_and_turns_that_start() -> None:
    ticks = status_ticks(
        "R---",  # 0 driving
        "SSR-",  # 1 left is larger: SensorGreater succeeds, the left Turn starts
        "SSR-",  # 2 still turning: nothing new
        "SSS-",  # 3 the turn is done: not a decision
        "R---",  # 4 driving again
        "SF-R",  # 5 right is larger: SensorGreater fails, the right Turn starts
        "SF-S",  # 6
        "SS--",  # 7 a comparison with no turn after it (e.g. a guard)
        "S-S-",  # 8 a turn done within one tick; SensorGreater has stayed S
        "S-R-",  # 9 the same Turn ticked afresh after its success
    )
    header = {"nodes": NODES}
    assert turn_starts(header, ticks) == [1, 5, 8, 9]
    assert decision_points(header, ticks) == [1, 5, 7, 8, 9]


def test_a_turn_running_in_the_first_tick_started_there() -> None:
    header = {"nodes": NODES}
    assert turn_starts(header, status_ticks("SSR-", "SSR-", "SSS-")) == [0]
    assert decision_points(header, status_ticks("R---", "R---")) == []


def test_the_route_trace_decides_and_turns_at_each_of_the_six_corners(route_trace: Path) -> None:
    run = load_run(route_trace)
    corners = turn_starts(run.header, run.ticks)
    assert len(corners) == 6
    assert decision_points(run.header, run.ticks) == corners
    assert [run.ticks[i]["status"] for i in corners] == [
        TURNING_RIGHT,
        TURNING_LEFT,
        TURNING_LEFT,
        TURNING_RIGHT,
        TURNING_RIGHT,
        TURNING_LEFT,
    ]  # the paper's route: R L L R R L


# -- the plot


def test_plot_writes_a_png(route_trace: Path, tmp_path: Path) -> None:
    out = tmp_path / "run.png"
    plot_run(route_trace, out)
    assert out.read_bytes()[:8] == PNG_SIGNATURE
    with Image.open(out) as image:
        assert image.width > 300 and image.height > 300


def test_plot_has_the_path_coloured_by_time_the_turns_and_the_outcome(route_trace: Path) -> None:
    fig = run_figure(route_trace)
    ax = fig.axes[0]
    paths = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert len(paths) == 1
    ticks = load_run(route_trace).ticks
    assert len(paths[0].get_segments()) == len(ticks) - 1
    colours = paths[0].get_array()
    assert colours is not None and colours[0] < colours[-1]  # coloured by time, early to late
    assert fig.axes[1].get_ylabel() == "time (s)"  # the colour bar
    assert (
        ax.get_title()
        == f"hill_climb.yaml on paper.yaml: escaped in {ticks[-1]['t']:.1f} s, 6 turns"
    )
    assert [t.get_text() for t in ax.texts] == ["1", "2", "3", "4", "5", "6"]
    assert ax.get_aspect() == 1.0
    assert ax.get_xlabel() == "x (cm)" and ax.get_ylabel() == "y (cm)"


def test_turns_that_start_in_one_place_share_a_label(tmp_path: Path) -> None:
    here, there = [15.0, 15.0, 90.0], [15.0, 60.0, 90.0]
    moves = [("R---", here), ("SSR-", here), ("SSS-", here), ("SF-R", here), ("SF-S", here)]
    moves += [("R---", there), ("SF-R", there), ("SF-S", there)]
    ticks = [
        {"t": k * 0.1, "readings": {}, "status": status, "pose": pose}
        for k, (status, pose) in enumerate(moves)
    ]
    fig = run_figure(write_trace(tmp_path / "back.jsonl", ticks, escaped(ticks, turns=3)))
    labels = {t.get_text(): t.xy for t in fig.axes[0].texts}  # type: ignore[attr-defined]
    assert labels == {"1, 2": (15.0, 15.0), "3": (15.0, 60.0)}


def test_each_fault_has_a_marker_where_it_happened_and_a_legend_entry(fault_trace: Path) -> None:
    fig = run_figure(fault_trace)
    markers = {
        line.get_label(): line for line in fig.axes[0].lines if line.get_label() in FAULT_STYLES
    }
    assert set(markers) == {"incomplete turn", "sensor misread"}
    turn, misread = markers["incomplete turn"], markers["sensor misread"]
    assert list(turn.get_xdata()) == [75.0] and list(turn.get_ydata()) == [45.0]  # type: ignore[arg-type]
    assert list(misread.get_xdata()) == [45.0, 15.0]  # type: ignore[arg-type]
    assert list(misread.get_ydata()) == [15.0, 75.0]  # type: ignore[arg-type]
    assert turn.get_marker() != misread.get_marker()
    assert turn.get_markerfacecolor() != misread.get_markerfacecolor()
    assert turn.get_linestyle() == "None"  # markers only, not a line between them
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend.count("incomplete turn") == 1 and legend.count("sensor misread") == 1


RECOVERED = [
    {**fault("incomplete turn", 1.5, 45.0, 15.0), "recovered": True},
    {**fault("incomplete turn", 3.0, 75.0, 45.0, 2), "recovered": False},
]
"""A slipped turn the robot completed before it drove on, and one it did not."""


@pytest.fixture
def recovered_trace(tmp_path: Path, paper: Maze) -> Path:
    ticks = route_ticks(paper)
    outcome = {**escaped(ticks), "details": {"cause": "incomplete turn", "faults": RECOVERED}}
    return write_trace(tmp_path / "recovered.jsonl", ticks, outcome)


def test_a_fault_the_robot_recovered_from_is_a_hollow_marker_of_its_own(
    recovered_trace: Path,
) -> None:
    fig = run_figure(recovered_trace)
    labels = ("incomplete turn", "incomplete turn, recovered")
    marks = {line.get_label(): line for line in fig.axes[0].lines if line.get_label() in labels}
    left, recovered = marks["incomplete turn"], marks["incomplete turn, recovered"]
    assert list(left.get_xdata()) == [75.0] and list(recovered.get_xdata()) == [45.0]  # type: ignore[arg-type]
    colour = FAULT_STYLES["incomplete turn"][1]
    assert (left.get_markerfacecolor(), left.get_markeredgecolor()) == (colour, "white")
    assert (recovered.get_markerfacecolor(), recovered.get_markeredgecolor()) == ("white", colour)
    assert left.get_marker() == recovered.get_marker()
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert sorted(t for t in legend if t in labels) == list(labels)  # once each


def test_gif_draws_a_fault_the_robot_recovered_from_hollow(
    recovered_trace: Path, tmp_path: Path
) -> None:
    out = tmp_path / "recovered.gif"
    animate_run(recovered_trace, out, every_s=0.5)
    px = Pixels.of(load_run(recovered_trace))
    colour = Image.new("RGB", (1, 1), FAULT_STYLES["incomplete turn"][1]).getpixel((0, 0))
    with Image.open(out) as gif:
        gif.seek(gif.n_frames - 1)
        last = gif.convert("RGB")
    centres = [px((f["x_cm"], f["y_cm"])) for f in RECOVERED]
    recovered, left = [(round(x), round(y)) for x, y in centres]
    assert last.getpixel(left) == colour
    assert last.getpixel(recovered) == (255, 255, 255)
    edge = (recovered[0] + 5, recovered[1] + 2)  # beside an arm's white middle, 2 px out
    assert last.getpixel(edge) == colour


def test_a_run_without_faults_has_no_fault_markers(route_trace: Path) -> None:
    fig = run_figure(route_trace)
    assert not [line for line in fig.axes[0].lines if line.get_label() in FAULT_STYLES]
    assert "incomplete turn" not in [t.get_text() for t in fig.legends[0].get_texts()]


def turning_at(*places: tuple[float, float]) -> list[dict[str, Any]]:
    """Ticks of a robot that turns once at each place in turn: drive, turn, done."""
    moves = []
    for x, y in places:
        pose = [x, y, 90.0]
        moves += [("R---", pose), ("SSR-", pose), ("SSS-", pose)]
    return [
        {"t": round(k * 0.1, 4), "readings": {}, "status": status, "pose": pose}
        for k, (status, pose) in enumerate(moves)
    ]


def test_a_pile_of_turns_at_one_wall_gets_one_label_first_to_last(tmp_path: Path) -> None:
    wall, elsewhere = (45.0, 45.0), (105.0, 75.0)
    jitter = [(45.0 + 0.3 * (k % 5), 45.0 - 0.2 * (k % 3)) for k in range(110)]
    ticks = turning_at((15.0, 15.0), elsewhere, wall, *jitter, elsewhere)
    trace = write_trace(tmp_path / "loop.jsonl", ticks, escaped(ticks, turns=114))
    fig = run_figure(trace)
    ax = fig.axes[0]
    labels = {t.get_text(): t.xy for t in ax.texts}  # type: ignore[attr-defined]
    assert labels == {"1": (15.0, 15.0), "2, 114": elsewhere, "3-113": wall}
    x0, y0, x1, y1 = world_bounds(load_run(trace))
    fig.canvas.draw()
    assert ax.get_xlim() == (x0, x1) and ax.get_ylim() == (y0, y1)  # the maze plus its margin
    assert ax.get_position().width > 0.5  # the axes keep their room in the figure


def test_a_few_turns_at_one_spot_are_listed(tmp_path: Path) -> None:
    a, b = (15.0, 15.0), (15.0, 75.0)
    ticks = turning_at(a, b, a, b, a)
    fig = run_figure(write_trace(tmp_path / "back.jsonl", ticks, escaped(ticks, turns=5)))
    labels = {t.get_text(): t.xy for t in fig.axes[0].texts}  # type: ignore[attr-defined]
    assert labels == {"1, 3, 5": a, "2, 4": b}


def test_a_failed_run_says_where_and_why_in_the_title(tmp_path: Path, paper: Maze) -> None:
    ticks = route_ticks(paper)[:200]
    outcome = {**escaped(ticks, turns=1), "outcome": "collision", "failed_at_turn": 2}
    fig = run_figure(write_trace(tmp_path / "crash.jsonl", ticks, outcome))
    assert fig.axes[0].get_title().endswith(f"collision at 2nd turn ({ticks[-1]['t']:.1f} s)")
    outcome["details"] = {"cause": "incomplete turn"}
    fig = run_figure(write_trace(tmp_path / "crash.jsonl", ticks, outcome))
    assert (
        fig.axes[0]
        .get_title()
        .endswith(f"collision at 2nd turn: incomplete turn ({ticks[-1]['t']:.1f} s)")
    )


@pytest.mark.parametrize(
    ("outcome", "title"),
    [
        ({"outcome": "escaped", "turns": 1}, "escaped in 9.9 s, 1 turn"),
        ({"outcome": "reached_goal", "turns": 6}, "reached the goal in 9.9 s, 6 turns"),
        (
            {"outcome": "timeout", "turns": 4, "details": {"cause": "timeout"}},
            "timeout after 9.9 s, 4 turns",
        ),
        (
            {
                "outcome": "loop",
                "failed_at_turn": 7,
                "details": {"cause": "sensor misread", "route_turns": 6},
            },
            "loop after the last (6th) turn: sensor misread (9.9 s)",
        ),
        (
            {"outcome": "false_exit", "turns": 0, "details": {"cause": "false exit"}},
            "false exit after 9.9 s, 0 turns",
        ),
        (
            {"outcome": "stuck", "turns": 3, "details": {"cause": "drift into a wall"}},
            "stuck after 9.9 s, 3 turns: drift into a wall",
        ),
        ({"outcome": "loop", "turns": 40, "failed_at_turn": 11}, "loop at 11th turn (9.9 s)"),
    ],
)
def test_the_title_says_the_outcome_with_its_one_turn_count(
    tmp_path: Path, paper: Maze, outcome: dict[str, Any], title: str
) -> None:
    ticks = route_ticks(paper)[:100]
    trace = write_trace(tmp_path / "run.jsonl", ticks, {"time_s": 9.9, **outcome})
    assert run_figure(trace).axes[0].get_title() == f"hill_climb.yaml on paper.yaml: {title}"


def test_a_trace_cut_short_has_no_outcome_in_the_title(tmp_path: Path, paper: Maze) -> None:
    fig = run_figure(write_trace(tmp_path / "cut.jsonl", route_ticks(paper)[:50], None))
    assert "no outcome" in fig.axes[0].get_title()


def test_plot_draws_the_walls_dark_and_the_floor_light(
    route_trace: Path, tmp_path: Path, paper: Maze
) -> None:
    fig = run_figure(route_trace)
    out = tmp_path / "run.png"
    fig.savefig(out, dpi=fig.dpi)
    ax = fig.axes[0]
    with Image.open(out) as image:
        rgb = image.convert("RGB")

        def brightness(x_cm: float, y_cm: float) -> int:
            px, py = ax.transData.transform((x_cm, y_cm))
            return sum(rgb.getpixel((round(px), round(rgb.height - py))))

        # a quarter along every one-cell piece of wall (the rays at the corners end half way)
        for w in paper.unit_walls():
            x, y = w.x1 + (w.x2 - w.x1) / 4, w.y1 + (w.y2 - w.y1) / 4
            assert brightness(x, y) < 200, w
        # beside the west wall, outside the maze: bare (near white) paper
        assert brightness(-8, 120) > 700


def test_the_maze_comes_from_the_argument_when_given(tmp_path: Path, paper: Maze) -> None:
    ticks = route_ticks(paper)
    trace = write_trace(tmp_path / "run.jsonl", ticks, escaped(ticks), maze=None, backend="x")
    assert run_figure(trace).axes[0].get_title().startswith("hill_climb.yaml (x backend)")
    assert "on paper.yaml" in run_figure(trace, maze=paper).axes[0].get_title()


def test_an_unknown_picture_type_is_bad_input(route_trace: Path, tmp_path: Path) -> None:
    with pytest.raises(MazebotError, match=r"unknown picture type '\.xyz'"):
        plot_run(route_trace, tmp_path / "run.xyz")


# -- without poses


def test_a_trace_without_poses_cannot_be_drawn(tmp_path: Path, paper: Maze) -> None:
    ticks = [{k: v for k, v in tick.items() if k != "pose"} for tick in route_ticks(paper)[:20]]
    trace = write_trace(tmp_path / "mock.jsonl", ticks, escaped(ticks), backend="mock", maze=None)
    for draw, out in ((plot_run, tmp_path / "run.png"), (animate_run, tmp_path / "run.gif")):
        with pytest.raises(MazebotError, match=r"the trace has no poses: .*--backend sim"):
            draw(trace, out)
        assert not out.exists()


def test_a_file_that_is_not_a_trace_is_bad_input(tmp_path: Path) -> None:
    junk = tmp_path / "junk.jsonl"
    junk.write_text("this is not JSON\n", encoding="utf-8")
    with pytest.raises(MazebotError, match=r"junk.jsonl:1:1: not a mazebot trace: not JSON"):
        plot_run(junk, tmp_path / "run.png")
    assert not (tmp_path / "run.png").exists()


# -- the animation


def test_frames_are_every_so_many_seconds_and_the_last_tick() -> None:
    times = [k * 0.05 for k in range(201)]  # 0 to 10 s
    assert frame_ticks(times, 0.5) == list(range(0, 201, 10))
    assert frame_ticks(times[:195], 0.5) == [*range(0, 195, 10), 194]  # ends at 9.7 s


def test_gif_has_a_frame_every_every_s(route_trace: Path, tmp_path: Path) -> None:
    out = tmp_path / "run.gif"
    animate_run(route_trace, out, fps=10, every_s=0.5)
    duration = load_run(route_trace).duration_s
    with Image.open(out) as gif:
        assert gif.format == "GIF"
        assert gif.n_frames == math.floor(duration / 0.5) + 1 + (duration % 0.5 > 1e-6)
        assert gif.info["duration"] == 100  # fps 10
        gif.seek(gif.n_frames - 1)
        assert gif.info["duration"] == HOLD_LAST_MS
    assert out.stat().st_size < 3_000_000


def test_gif_shows_the_walls_and_the_robot_moving(route_trace: Path, tmp_path: Path) -> None:
    out = tmp_path / "run.gif"
    animate_run(route_trace, out, every_s=1.0)
    run = load_run(route_trace)
    px = Pixels.of(run)
    body = run.profile.body
    start = run.poses[0]
    # the middle of the body: half way between the front and the back of the footprint
    middle = px((start[0], start[1] + body.front_cm - body.length_cm / 2))
    wall = px((0.0, 120.0))
    with Image.open(out) as gif:
        first = gif.convert("RGB")
        gif.seek(gif.n_frames - 1)
        last = gif.convert("RGB")
    assert sum(first.getpixel((round(wall[0]), round(wall[1])))) < 200
    robot = first.getpixel((round(middle[0]), round(middle[1])))
    assert robot == (0x9E, 0xCA, 0xE1)  # the footprint's fill
    assert last.getpixel((round(middle[0]), round(middle[1]))) != robot  # it has left


def test_gif_shows_each_fault_from_the_frame_of_its_time_on(
    fault_trace: Path, tmp_path: Path
) -> None:
    out = tmp_path / "faults.gif"
    animate_run(fault_trace, out, every_s=0.5)
    run = load_run(fault_trace)
    px = Pixels.of(run)
    seen: dict[str, list[bool]] = {}
    with Image.open(out) as gif:
        for n in range(gif.n_frames):
            gif.seek(n)
            frame = gif.convert("RGB")
            for f in FAULTS:
                x, y = px((f["x_cm"], f["y_cm"]))
                colour = Image.new("RGB", (1, 1), FAULT_STYLES[f["kind"]][1]).getpixel((0, 0))
                shown = frame.getpixel((round(x), round(y))) == colour
                seen.setdefault(f"{f['kind']} {f['t']}", []).append(shown)
    for f in FAULTS:
        first = math.ceil(f["t"] / 0.5 - 1e-9)  # the first frame at or after its time
        shows = seen[f"{f['kind']} {f['t']}"]
        assert shows == [n >= first for n in range(len(shows))], f
    assert FAULT_PX > 2


# -- a real run in the simulator


def test_pictures_of_a_real_sim_run(tmp_path: Path) -> None:
    from mazebot.session import RunSettings, run

    trace = tmp_path / "run.jsonl"
    outcome = run(RunSettings(tree=str(ROOT / "trees" / "hill_climb.yaml"), trace=str(trace)))
    plot_run(trace, tmp_path / "run.png")
    animate_run(trace, tmp_path / "run.gif")
    fig = run_figure(trace)
    assert fig.axes[0].get_title().startswith(f"hill_climb.yaml on paper.yaml: {outcome.outcome}")
    with Image.open(tmp_path / "run.gif") as gif:
        assert gif.n_frames == len(frame_ticks([t["t"] for t in load_run(trace).ticks], 0.2))
