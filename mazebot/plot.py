"""Plots of a run from its trace: the maze, the path coloured by time, the sensor rays at
each decision, the turns numbered, the faults (incomplete turns, sensor misreads) where they
happened, the start and final footprints, the outcome and its cause in the title; for a
cell-by-cell robot, its final map over the maze: the walls it saw, the cells it entered, and
where it believed it was.

The geometry helpers here (walls, footprints, sensor rays, decision points) also serve
`mazebot.animate`. Matplotlib runs on its Agg canvas only: no pyplot, no global state.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mazebot.cell_map import STEPS
from mazebot.errors import MazebotError, Problem
from mazebot.maze import Maze, Wall, load_maze
from mazebot.outcome import SUCCESSES, count_turns, turn_phrase
from mazebot.profile import Body, RobotProfile, load_profile
from mazebot.robot import NOTHING_IN_RANGE_CM
from mazebot.shipped import DEFAULT_MAZE, DEFAULT_ROBOT, find
from mazebot.trace import load_trace

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

Point = tuple[float, float]
PoseTuple = tuple[float, float, float]

DECIDING_NODES = frozenset({"SensorGreater"})
"""Node types whose result is a decision: the rays are drawn where one succeeds or fails."""
TURNING_NODES = frozenset({"Turn"})
"""Node types that turn the robot: each start is a numbered turn (and a decision point)."""

NO_ECHO_CM = 15.0
"""How long a ray is drawn (dotted, dashed in a GIF) when its sensor reads 255: no echo."""
SENSOR_COLOURS = {"front": "#d62728", "left": "#1f77b4", "right": "#ff7f0e"}
OTHER_COLOURS = ("#9467bd", "#8c564b", "#e377c2", "#17becf")
WALL_COLOUR = "#222222"
GOAL_COLOUR = "#2ca02c"
FAILED_COLOUR = "#d62728"
FAULT_STYLES = {"incomplete turn": ("X", "#e6550d"), "sensor misread": ("D", "#6a3d9a")}
"""The marker and colour of each kind of fault; a kind not listed is drawn as OTHER_FAULT."""
OTHER_FAULT = ("o", "#7f7f7f")
LISTED_TURNS = 3
MAP_WALL_COLOUR = "#00b4d8"
"""The walls of the robot's map, drawn over the true walls (WALL_COLOUR) in a contrast."""
MAP_VISIT_COLOUR = "#4a90d9"
MAP_VISIT_ALPHA = 0.12
"""The cells the robot entered are shaded this lightly."""
MAP_POSE_COLOUR = "#c51b8a"
"""A turn label lists up to this many numbers ("3, 5, 9"); more are "3-114"."""


@dataclass(frozen=True)
class Run:
    """A trace read back with what it needs to be drawn: every tick here has a pose."""

    header: dict[str, Any]
    ticks: list[dict[str, Any]]
    outcome: dict[str, Any] | None
    maze: Maze | None
    profile: RobotProfile
    map: dict[str, Any] | None = None
    """The robot's final map (a trace's map record, mazebot.trace_maps), if it kept one."""

    @cached_property
    def poses(self) -> list[PoseTuple]:
        return [(p[0], p[1], p[2]) for p in (tick["pose"] for tick in self.ticks)]

    @property
    def duration_s(self) -> float:
        return float(self.ticks[-1]["t"] - self.ticks[0]["t"])


@dataclass(frozen=True)
class Fault:
    """A fault of the run (from the outcome's details): what kind, when, where, and what."""

    kind: str
    t: float
    place: Point
    what: str
    recovered: bool = False  # the robot completed the turn before it drove on

    @property
    def style(self) -> tuple[str, str]:
        """(matplotlib marker, colour)."""
        return FAULT_STYLES.get(self.kind, OTHER_FAULT)

    @property
    def label(self) -> str:
        """Its legend entry: the kind, and whether the robot recovered from it."""
        return f"{self.kind}, recovered" if self.recovered else self.kind


@dataclass(frozen=True)
class Ray:
    """One sensor's reading drawn in the world: from its mount along its heading."""

    sensor: str
    start: Point
    end: Point
    reading_cm: float

    @property
    def in_range(self) -> bool:
        return self.reading_cm < NOTHING_IN_RANGE_CM


def load_run(
    trace_path: str | Path, maze: Maze | None = None, profile: RobotProfile | None = None
) -> Run:
    """Read a trace; the maze and robot profile come from its header unless given."""
    trace = load_trace(trace_path)
    header, ticks, outcome = trace.header, trace.ticks, trace.outcome
    if not isinstance(header, dict) or not isinstance(outcome, dict | None):
        raise MazebotError(
            f"{trace_path}: not a mazebot trace (its header or outcome is no object)"
        )
    if not ticks:
        raise MazebotError(f"{trace_path}: the trace has no ticks")
    if not all("pose" in tick for tick in ticks):
        raise MazebotError(
            f"{trace_path}: the trace has no poses: plots need a backend that knows the pose, "
            "e.g. --backend sim"
        )
    if maze is None:
        maze_file = header.get("maze") or (DEFAULT_MAZE if header.get("backend") == "sim" else None)
        cell_cm = header.get("cell_cm")  # the run's --cell-cm, if it had one

        def load_at_cell_size(path: str) -> Maze:
            return load_maze(path, cell_cm)

        maze = _from_header(trace_path, "maze", maze_file, load_at_cell_size, "mazes")
    if profile is None:
        robot_file = header.get("robot") or DEFAULT_ROBOT
        profile = _from_header(trace_path, "robot", robot_file, load_profile, "robots")
    return Run(header, ticks, outcome, maze, profile, trace.final_map())


def _from_header(trace_path: str | Path, what: str, name: Any, load: Any, kind: str) -> Any:
    """The maze or robot a trace's header names, loaded; an error says the trace needs it."""
    if not name:
        return None
    try:
        return load(find(str(name), kind))
    except MazebotError as error:
        needs = Problem(None, f"{trace_path}: cannot draw it without the {what} its header names")
        raise MazebotError([needs, *error.problems]) from None


# -- what happened when


def _columns(header: dict[str, Any], types: frozenset[str]) -> list[int]:
    return [i for i, node in enumerate(header.get("nodes", [])) if node[2] in types]


def _steps(ticks: Sequence[dict[str, Any]]) -> Iterator[tuple[int, str, str]]:
    """(index, previous status string, this status string) for each tick; idle before the first."""
    previous = "-" * len(ticks[0]["status"]) if ticks else ""
    for i, tick in enumerate(ticks):
        yield i, previous, tick["status"]
        previous = tick["status"]


def turn_starts(header: dict[str, Any], ticks: Sequence[dict[str, Any]]) -> list[int]:
    """Indices of the ticks where a Turn node started: it went running, or finished at once."""
    columns = _columns(header, TURNING_NODES)

    def started(before: str, now: str) -> bool:
        return (now == "R" and before != "R") or (now in "SF" and before == "-")

    return [i for i, was, now in _steps(ticks) if any(started(was[c], now[c]) for c in columns)]


def decision_points(header: dict[str, Any], ticks: Sequence[dict[str, Any]]) -> list[int]:
    """Indices of the ticks where a SensorGreater became S or F, or where a Turn started."""
    columns = _columns(header, DECIDING_NODES)
    decided = {
        i
        for i, was, now in _steps(ticks)
        if any(now[c] in "SF" and now[c] != was[c] for c in columns)
    }
    return sorted(decided.union(turn_starts(header, ticks)))


# -- geometry


def to_world(pose: PoseTuple, x_cm: float, y_cm: float) -> Point:
    """A point of the robot frame (x forward, y left, from the axle) in the world."""
    x, y, heading = pose
    c, s = math.cos(math.radians(heading)), math.sin(math.radians(heading))
    return x + x_cm * c - y_cm * s, y + x_cm * s + y_cm * c


def footprint(pose: PoseTuple, body: Body) -> list[Point]:
    """The corners of the robot's body rectangle in the world, front left first."""
    front, back, half = body.front_cm, body.front_cm - body.length_cm, body.width_cm / 2
    return [
        to_world(pose, x, y)
        for x, y in ((front, half), (back, half), (back, -half), (front, -half))
    ]


def sensor_rays(pose: PoseTuple, readings: dict[str, float], profile: RobotProfile) -> list[Ray]:
    """Each sensor's reading as a ray from its mount; NO_ECHO_CM long when it reads 255."""
    rays = []
    for name, mount in profile.sensors.items():
        if name not in readings:
            continue
        reading = float(readings[name])
        start = to_world(pose, mount.x_cm, mount.y_cm)
        length = reading if reading < NOTHING_IN_RANGE_CM else NO_ECHO_CM
        heading = math.radians(pose[2] + mount.heading_deg)
        end = start[0] + length * math.cos(heading), start[1] + length * math.sin(heading)
        rays.append(Ray(name, start, end, reading))
    return rays


def wall_polygon(wall: Wall, thickness_cm: float) -> list[Point]:
    """A wall as the rectangle it covers: its thickness across, half of it past each post."""
    length = wall.length_cm or 1.0
    dx, dy = (wall.x2 - wall.x1) / length, (wall.y2 - wall.y1) / length
    h = thickness_cm / 2
    ax, ay, bx, by = wall.x1 - dx * h, wall.y1 - dy * h, wall.x2 + dx * h, wall.y2 + dy * h
    nx, ny = -dy * h, dx * h
    return [(ax + nx, ay + ny), (bx + nx, by + ny), (bx - nx, by - ny), (ax - nx, ay - ny)]


def goal_cells(maze: Maze) -> list[tuple[int, int]]:
    """The cells to reach: the goal cells, or the cells inside the exits."""
    return sorted(maze.goal_cells or maze.exit_cells)


def world_bounds(run: Run) -> tuple[float, float, float, float]:
    """(x min, y min, x max, y max) in cm: the maze and the whole path, with a margin."""
    reach = max(run.profile.body.length_cm, run.profile.body.width_cm)
    xs = [p[0] for p in run.poses]
    ys = [p[1] for p in run.poses]
    if run.maze is not None:
        xs += [0.0, run.maze.width_cm]
        ys += [0.0, run.maze.height_cm]
    return min(xs) - reach, min(ys) - reach, max(xs) + reach, max(ys) + reach


def faults(run: Run) -> list[Fault]:
    """The faults of the outcome's details, in time order; those without a place are left out."""
    details = (run.outcome or {}).get("details") or {}
    found = []
    for fault in details.get("faults") or []:
        try:
            place = (float(fault["x_cm"]), float(fault["y_cm"]))
            t = float(fault.get("t", 0.0))
        except (KeyError, TypeError, ValueError, AttributeError):
            continue
        kind, what = str(fault.get("kind", "fault")), str(fault.get("what", ""))
        found.append(Fault(kind, t, place, what, fault.get("recovered") is True))
    return sorted(found, key=lambda f: f.t)


def succeeded(run: Run) -> bool:
    return run.outcome is not None and run.outcome.get("outcome") in SUCCESSES


def sensor_colour(name: str, order: int) -> str:
    return SENSOR_COLOURS.get(name, OTHER_COLOURS[order % len(OTHER_COLOURS)])


def summary(run: Run) -> str:
    """What the title says: '<tree> on <maze>: escaped in 37.2 s, 6 turns'."""
    tree = Path(run.header.get("tree") or "tree").name
    where = (
        f"on {Path(run.maze.file).name}"
        if run.maze
        else f"({run.header.get('backend', 'unknown')} backend)"
    )
    return f"{tree} {where}: {outcome_text(run)}"


def outcome_text(run: Run) -> str:
    """'escaped in 37.2 s, 6 turns', 'collision at 2nd turn: incomplete turn (12.3 s)',
    'timeout after 300.0 s, 4 turns'."""
    o = run.outcome
    if o is None:
        return f"no outcome (the trace ends at {run.ticks[-1]['t']:.1f} s)"
    counted = count_turns(int(o.get("turns") or 0))
    time_s = float(o.get("time_s", run.ticks[-1]["t"]))
    kind = str(o.get("outcome", "unknown"))
    if kind in SUCCESSES:
        return f"{SUCCESSES[kind]} in {time_s:.1f} s, {counted}"
    said = kind.replace("_", " ")
    details = o.get("details") or {}
    cause = details.get("cause")
    why = f": {cause}" if cause and cause != said else ""
    if o.get("failed_at_turn"):
        where = turn_phrase(int(o["failed_at_turn"]), int(details.get("route_turns") or 0))
        return f"{said} {where}{why} ({time_s:.1f} s)"
    return f"{said} after {time_s:.1f} s, {counted}{why}"


# -- the plot


def run_figure(
    trace_path: str | Path, maze: Maze | None = None, profile: RobotProfile | None = None
) -> Figure:
    """The plot of a run as a matplotlib Figure on an Agg canvas (see `plot_run`)."""
    return figure(load_run(trace_path, maze, profile))


def figure(run: Run) -> Figure:
    """The plot of a run that is read already."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    x0, y0, x1, y1 = world_bounds(run)
    fig = Figure(figsize=_figure_size((x1 - x0) / (y1 - y0)), dpi=120, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set(aspect="equal", xlim=(x0, x1), ylim=(y0, y1), xlabel="x (cm)", ylabel="y (cm)")
    ax.set_title(summary(run), fontsize=11)
    ax.grid(True, color="#dddddd", lw=0.5)
    ax.set_axisbelow(True)
    handles = _draw_maze(ax, run.maze) if run.maze else []
    handles += _draw_map(ax, run.map) if run.map else []
    fig.colorbar(_draw_path(ax, run), ax=ax, label="time (s)", shrink=0.6)
    handles += _draw_rays(ax, run)
    _draw_turns(ax, run)
    handles += _draw_faults(ax, run)
    handles += _draw_robots(ax, run)
    fig.legend(handles=handles, loc="outside lower center", ncols=3, fontsize=8, frameon=False)
    return fig


def _draw_maze(ax: Axes, maze: Maze) -> list[Artist]:
    """The goal or exit cells shaded, the exits dashed, the walls with their thickness."""
    from matplotlib.collections import PolyCollection
    from matplotlib.patches import Rectangle

    size = maze.cell_cm
    for col, row in goal_cells(maze):
        ax.add_patch(
            Rectangle((col * size, row * size), size, size, color=GOAL_COLOUR, alpha=0.18, lw=0)
        )
    for gap in maze.exits:
        ax.plot([gap.x1, gap.x2], [gap.y1, gap.y2], color=GOAL_COLOUR, lw=3, ls=(0, (2, 1.5)))
    walls = [wall_polygon(w, maze.wall_thickness_cm) for w in maze.walls]
    ax.add_collection(
        PolyCollection(walls, facecolors=WALL_COLOUR, edgecolors=WALL_COLOUR, lw=0.3, zorder=2)
    )
    label = "goal" if maze.goal_cells else "exit"
    return [Rectangle((0, 0), 1, 1, color=GOAL_COLOUR, alpha=0.35, label=label)]


def map_wall_segments(record: dict[str, Any]) -> list[list[Point]]:
    """The walls of a map record as segments in cm: [col, row, 0] the east side of a
    cell, [col, row, 1] its north side."""
    size = float(record["cell_cm"])
    segments = []
    for col, row, side in record["walls"]:
        x, y = (col + 1) * size, (row + 1) * size
        segments.append([(x, y - size), (x, y)] if side == 0 else [(x - size, y), (x, y)])
    return segments


def _draw_map(ax: Axes, record: dict[str, Any]) -> list[Artist]:
    """The robot's map: the cells it entered shaded, the walls it saw over the true ones,
    and an arrow in the cell where it believed it was, along its believed heading."""
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    size = float(record["cell_cm"])
    cells = [_square(col, row, size) for col, row, _ in record["visits"]]
    visits = PolyCollection(cells, facecolors=MAP_VISIT_COLOUR, alpha=MAP_VISIT_ALPHA, lw=0)
    visits.set_zorder(1)
    ax.add_collection(visits)
    seen = LineCollection(
        map_wall_segments(record), colors=MAP_WALL_COLOUR, linewidths=1.6, zorder=2.5
    )
    ax.add_collection(seen)
    handles: list[Artist] = [
        Rectangle((0, 0), 1, 1, color=MAP_VISIT_COLOUR, alpha=0.3, label="cells entered"),
        Line2D([], [], color=MAP_WALL_COLOUR, lw=1.6, label="walls seen"),
    ]
    if "pose" in record:
        handles.append(_draw_believed_pose(ax, record["pose"], size))
    return handles


def _square(col: int, row: int, size: float) -> list[Point]:
    """The corners of a cell, in cm."""
    x, y = col * size, row * size
    return [(x, y), (x + size, y), (x + size, y + size), (x, y + size)]


def _draw_believed_pose(ax: Axes, pose: Sequence[int], size: float) -> Artist:
    """An arrow across the cell the robot believed it was in, along its believed heading;
    the legend's handle for it."""
    from matplotlib.lines import Line2D

    col, row, heading = pose[:3]
    dx, dy = STEPS[heading]
    x, y, reach = (col + 0.5) * size, (row + 0.5) * size, size * 0.3
    ax.annotate(
        "",
        xy=(x + dx * reach, y + dy * reach),
        xytext=(x - dx * reach, y - dy * reach),
        arrowprops={"arrowstyle": "-|>", "color": MAP_POSE_COLOUR, "lw": 1.6},
        zorder=5.5,
    )
    return Line2D([], [], color=MAP_POSE_COLOUR, lw=1.6, marker=">", label="believed pose")


def _draw_path(ax: Axes, run: Run) -> LineCollection:
    """The path as one segment between each two ticks, coloured by time."""
    from matplotlib.collections import LineCollection

    poses, times = run.poses, [float(tick["t"]) for tick in run.ticks]
    segments = [[poses[i][:2], poses[i + 1][:2]] for i in range(len(poses) - 1)]
    path = LineCollection(segments, cmap="viridis", linewidths=2.2, zorder=3, capstyle="round")
    path.set_array([(times[i] + times[i + 1]) / 2 for i in range(len(segments))])
    path.set_clim(times[0], times[-1])
    ax.add_collection(path)
    return path


def _draw_rays(ax: Axes, run: Run) -> list[Artist]:
    """Each sensor's reading at each decision point: solid to the echo, dotted for 255."""
    from matplotlib.lines import Line2D

    names = list(run.profile.sensors)
    for i in decision_points(run.header, run.ticks):
        for ray in sensor_rays(run.poses[i], run.ticks[i]["readings"], run.profile):
            colour = sensor_colour(ray.sensor, names.index(ray.sensor))
            xs, ys = (ray.start[0], ray.end[0]), (ray.start[1], ray.end[1])
            style = "-" if ray.in_range else ":"
            ax.plot(xs, ys, color=colour, lw=0.9, ls=style, alpha=0.85, zorder=4)
            if ray.in_range:
                ax.plot(*ray.end, "o", color=colour, ms=2.5, zorder=4)
    return [
        Line2D([], [], color=sensor_colour(n, k), lw=1.2, label=f"{n} sensor")
        for k, n in enumerate(names)
    ]


def turn_labels(run: Run, near_cm: float = 8.0) -> list[tuple[Point, str]]:
    """Where the turns started and their numbers (1, 2, 3...). A turn that starts within
    near_cm of an earlier label joins it: '2, 3', or '3-114' for a pile of them."""
    groups: list[tuple[Point, list[int]]] = []
    for number, i in enumerate(turn_starts(run.header, run.ticks), start=1):
        place = run.poses[i][:2]
        near = next((g for g in groups if math.dist(g[0], place) < near_cm), None)
        if near is None:
            groups.append((place, [number]))
        else:
            near[1].append(number)
    return [(place, label_text(numbers)) for place, numbers in groups]


def label_text(numbers: Sequence[int]) -> str:
    """'3', '3, 5, 9', or the first and the last of more than LISTED_TURNS: '3-114'."""
    if len(numbers) <= LISTED_TURNS:
        return ", ".join(map(str, numbers))
    return f"{numbers[0]}-{numbers[-1]}"


def _draw_turns(ax: Axes, run: Run) -> None:
    """The turn numbers in circles where the turns started."""
    for place, text in turn_labels(run):
        ax.annotate(
            text,
            place,
            xytext=(-14, 10),
            textcoords="offset points",
            fontsize=9,
            fontweight="bold",
            ha="center",
            va="center",
            zorder=6,
            bbox={
                "boxstyle": "circle,pad=0.25" if len(text) == 1 else "round,pad=0.3",
                "fc": "white",
                "ec": "#444444",
                "lw": 0.8,
            },
        )


def _draw_faults(ax: Axes, run: Run) -> list[Artist]:
    """Each fault where it happened, one marker a fault, one legend entry a kind; those
    the robot recovered from hollow."""
    by_label: dict[str, list[Fault]] = {}
    for fault in faults(run):
        by_label.setdefault(fault.label, []).append(fault)
    handles: list[Artist] = []
    for label, found in by_label.items():
        marker, colour = found[0].style
        face, edge = ("white", colour) if found[0].recovered else (colour, "white")
        xs, ys = [f.place[0] for f in found], [f.place[1] for f in found]
        (line,) = ax.plot(
            xs, ys, ls="none", marker=marker, ms=9, mfc=face, mec=edge, mew=1.5, zorder=7
        )
        line.set_label(label)
        handles.append(line)
    return handles


def _draw_robots(ax: Axes, run: Run) -> list[Artist]:
    """The footprint at the start (dashed) and at the end (green on a success, else red)."""
    from matplotlib.patches import Polygon

    body, poses = run.profile.body, run.poses
    colour = GOAL_COLOUR if succeeded(run) else FAILED_COLOUR
    start = Polygon(footprint(poses[0], body), fill=False, ec="#555555", ls="--", label="start")
    end = Polygon(footprint(poses[-1], body), fc=colour, alpha=0.55, ec=colour, label="final pose")
    for pose, patch in ((poses[0], start), (poses[-1], end)):
        patch.set(lw=1.2, zorder=5)
        ax.add_patch(patch)
        nose = to_world(pose, body.front_cm, 0.0)
        ax.plot(
            [pose[0], nose[0]], [pose[1], nose[1]], color=patch.get_edgecolor(), lw=1.2, zorder=5
        )
    return [start, end]


def _figure_size(aspect: float, box_in: tuple[float, float] = (12.0, 9.0)) -> tuple[float, float]:
    """Inches for axes of this width/height ratio inside `box_in`, with room for the labels."""
    extra_w, extra_h = 2.2, 1.8  # the colour bar and y label; the title, x label and legend
    width = min(box_in[0] - extra_w, (box_in[1] - extra_h) * aspect)
    return max(width + extra_w, 5.0), max(width / aspect + extra_h, 4.0)


def picture_types() -> list[str]:
    """The suffixes (without the dot) a plot can be saved as: png, svg, pdf, ..."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    return sorted(FigureCanvasAgg.get_supported_filetypes())


def check_picture_type(out_path: str | Path) -> None:
    """Refuse a file name whose suffix is no picture type, before anything is drawn."""
    suffix = Path(out_path).suffix.lstrip(".").lower()
    supported = picture_types()
    if suffix not in supported:
        raise MazebotError(
            f"{out_path}: unknown picture type '.{suffix}' "
            f"(expected one of: {', '.join('.' + s for s in supported)})"
        )


def plot_run(
    trace_path: str | Path,
    out_path: str | Path,
    maze: Maze | None = None,
    profile: RobotProfile | None = None,
) -> None:
    """Draw a run to an image file (.png, .svg, .pdf, ... by the suffix of `out_path`).

    The maze and robot profile are read from the paths in the trace's header unless given.
    A trace without poses (the mock or EV3 backend) raises MazebotError.
    """
    save_plot(load_run(trace_path, maze, profile), out_path)


def save_plot(run: Run, out_path: str | Path) -> None:
    """Draw a run that is read already to an image file."""
    check_picture_type(out_path)
    fig = figure(run)
    try:
        fig.savefig(out_path, dpi=fig.dpi)
    except OSError as exc:
        raise MazebotError(f"{out_path}: cannot write the plot: {exc.strerror or exc}") from None
