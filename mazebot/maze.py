"""Mazes: walls, start and goal, read from YAML maze files or micromouse text files.

World coordinates are centimetres with the origin at the south-west corner of the grid (the
centre of its corner post), x east, y north. Cells are (col, row) with row 0 at the south.
Headings are degrees counter-clockwise from east: east 0, north 90, west 180, south -90.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from itertools import pairwise
from pathlib import Path

from mazebot.errors import Mark, MazebotError, Problems, unknown
from mazebot.maze_grid import (
    Cell,
    Edge,
    Grid,
    boundary,
    inside,
    merge,
    neighbours,
    parse_grid,
    search,
    units,
)
from mazebot.schema import Fields, Range
from mazebot.source import load_text, read_source

NO_PATH = "no path from the start to the goal"
"""The warning of a maze that loads but has no solution."""

HEADINGS = {"east": 0.0, "north": 90.0, "west": 180.0, "south": -90.0}

MICROMOUSE_CELL_CM = 18.0
HALF_SIZE_CELL_CM = 9.0
"""The cell of the half-size contest, whose mazes are 32 x 32 cells on the classic board."""
MICROMOUSE_WALL_THICKNESS_CM = 1.2
MICROMOUSE_WALL_HEIGHT_CM = 5.0

# The ranges of a maze file's numbers (docs/mazes.md lists them); a file outside them is
# rejected before anything moves.
CELL_CM = Range(1, 1000, positive=True)
WALL_THICKNESS_CM = Range(0, 100, positive=True)  # and thinner than a cell
WALL_HEIGHT_CM = Range(0, 1000, positive=True)
START_CM = Range(-1e6, 1e6)  # and inside the maze
HEADING_DEG = Range(-360, 360)


@dataclass(frozen=True)
class Wall:
    """A straight wall along its centre line, from post centre to post centre, in cm."""

    x1: float
    y1: float
    x2: float
    y2: float

    @property
    def length_cm(self) -> float:
        return math.hypot(self.x2 - self.x1, self.y2 - self.y1)


@dataclass(frozen=True)
class Pose:
    """A position in cm and a heading in degrees counter-clockwise from east."""

    x_cm: float
    y_cm: float
    heading_deg: float


def route_corners(route: Sequence[Cell]) -> tuple[int, ...]:
    """The indices of the route cells where the direction of travel changes."""
    steps = [(b[0] - a[0], b[1] - a[1]) for a, b in pairwise(route)]
    return tuple(i for i in range(1, len(steps)) if steps[i] != steps[i - 1])


@dataclass(frozen=True)
class Maze:
    """A grid maze: wall segments on the grid lines, the start pose, the goal (cells or exits)."""

    name: str
    file: str
    cols: int
    rows: int
    cell_cm: float
    wall_thickness_cm: float
    wall_height_cm: float
    walls: tuple[Wall, ...]
    start: Pose
    goal_cells: frozenset[Cell] = frozenset()
    exits: tuple[Wall, ...] = ()
    description: str = ""
    warnings: tuple[str, ...] = ()  # "FILE: what": a maze that loads, but is odd (unsolvable)

    @property
    def width_cm(self) -> float:
        return self.cols * self.cell_cm

    @property
    def height_cm(self) -> float:
        return self.rows * self.cell_cm

    @cached_property
    def _edges(self) -> frozenset[Edge]:
        return frozenset(edge for wall in self.walls for edge in _split(wall, self.cell_cm))

    @property
    def unit_wall_count(self) -> int:
        """How many one-cell wall pieces the merged walls cover."""
        return len(self._edges)

    def unit_walls(self) -> tuple[Wall, ...]:
        """The walls split back into one-cell pieces."""
        return tuple(_wall(edge, self.cell_cm) for edge in sorted(self._edges))

    def cell_of(self, x_cm: float, y_cm: float) -> Cell | None:
        """The cell containing a point, or None outside the grid."""
        if not (0 <= x_cm < self.width_cm and 0 <= y_cm < self.height_cm):
            return None
        col = min(int(x_cm // self.cell_cm), self.cols - 1)
        return col, min(int(y_cm // self.cell_cm), self.rows - 1)

    def cell_centre(self, col: int, row: int) -> tuple[float, float]:
        return (col + 0.5) * self.cell_cm, (row + 0.5) * self.cell_cm

    def is_escaped(self, x_cm: float, y_cm: float) -> bool:
        """In a goal cell, or (exit mazes) outside the outer faces of the outer walls."""
        if self.goal_cells:
            return self.cell_of(x_cm, y_cm) in self.goal_cells
        half = self.wall_thickness_cm / 2
        inside_x = -half <= x_cm <= self.width_cm + half
        return not (inside_x and -half <= y_cm <= self.height_cm + half)

    def open_neighbours(self, col: int, row: int) -> list[Cell]:
        """Neighbouring cells with no wall between, in the order east, north, west, south."""
        return [cell for _, cell in neighbours(self._edges, self.cols, self.rows, (col, row))]

    @cached_property
    def exit_cells(self) -> frozenset[Cell]:
        """The cells inside the openings of the outer wall."""
        gaps = (edge for wall in self.exits for edge in _split(wall, self.cell_cm))
        return frozenset(inside(edge, self.cols, self.rows) for edge in gaps)

    def reachable_cells(self) -> frozenset[Cell]:
        """The cells a robot can drive to from the start cell (with it)."""
        start = self.cell_of(self.start.x_cm, self.start.y_cm)
        if start is None:
            return frozenset()
        return frozenset(search(self._edges, self.cols, self.rows, start))

    def route(self) -> list[Cell]:
        """A shortest path of cells from the start to a goal cell or exit cell; [] if none."""
        start = self.cell_of(self.start.x_cm, self.start.y_cm)
        goals = self.goal_cells or self.exit_cells
        if start is None:
            return []
        parents = search(self._edges, self.cols, self.rows, start)
        end = next((cell for cell in parents if cell in goals), None)
        if end is None:
            return []
        path = [end]
        while (parent := parents[path[-1]]) is not None:
            path.append(parent)
        return path[::-1]

    def route_corners(self) -> tuple[int, ...]:
        """The indices of `route()`'s cells where it turns (`route_corners`)."""
        return route_corners(self.route())

    @property
    def route_turns(self) -> int:
        """How many turns the shortest route makes: its corners; 0 without a route."""
        return len(self.route_corners())


def load_maze(path: str | Path, cell_cm: float | None = None) -> Maze:
    """Read and check a maze file (.yaml/.yml, or micromouse .txt); every mistake at once."""
    path = Path(path)
    _kind(str(path))
    return parse_maze(read_source(path, "maze file"), str(path), cell_cm)


def parse_maze(text: str, file: str, cell_cm: float | None = None) -> Maze:
    """Check maze text; `file` names it in errors, and its suffix says which format it is."""
    if cell_cm is not None:
        wrong = CELL_CM.problem("cell_cm", cell_cm)
        if wrong:
            raise MazebotError(f"{file}: the cell size {wrong}")
    if _kind(file) == "txt":
        if cell_cm is not None and cell_cm <= MICROMOUSE_WALL_THICKNESS_CM:
            raise MazebotError(
                f"{file}: the cell size 'cell_cm' must be more than the walls' thickness, "
                f"{MICROMOUSE_WALL_THICKNESS_CM:g} cm, got {cell_cm:g}"
            )
        return _from_text(text, file, cell_cm)
    return _from_yaml(text, file, cell_cm)


def _kind(file: str) -> str:
    suffix = Path(file).suffix.lower()
    if suffix in (".yaml", ".yml"):
        return "yaml"
    if suffix == ".txt":
        return "txt"
    raise MazebotError(
        f"{file}: unknown maze file type '{suffix}' "
        "(expected .yaml or .yml, or .txt for a micromouse maze)"
    )


def _split(wall: Wall, cell_cm: float) -> list[Edge]:
    """A wall along grid lines as unit edges between neighbouring posts."""
    a = round(wall.x1 / cell_cm), round(wall.y1 / cell_cm)
    b = round(wall.x2 / cell_cm), round(wall.y2 / cell_cm)
    return units((a, b))


def _wall(edge: Edge, cell_cm: float) -> Wall:
    (x1, y1), (x2, y2) = edge
    return Wall(x1 * cell_cm, y1 * cell_cm, x2 * cell_cm, y2 * cell_cm)


@dataclass(frozen=True)
class _Header:
    name: str
    file: str
    cell_cm: float
    wall_thickness_cm: float
    wall_height_cm: float
    description: str = ""


def contest_cell_cm(cols: int, rows: int) -> float:
    """The contest cell size of a text maze: 9 cm for a half-size grid (32 x 32 or more cells
    across), else the classic 18 cm, so that both fill the same 2.88 m board."""
    return HALF_SIZE_CELL_CM if max(cols, rows) >= 32 else MICROMOUSE_CELL_CM


def _from_text(text: str, file: str, cell_cm: float | None) -> Maze:
    problems = Problems()
    grid = parse_grid(text, lambda i, j: Mark(file, i + 1, j + 1), problems, Mark(file, 1, 1))
    if grid is None:
        raise MazebotError(problems.items)
    drawn_well = not problems
    heading = _contest_marks(grid)
    header = _Header(
        name=Path(file).stem,
        file=file,
        cell_cm=cell_cm or contest_cell_cm(grid.cols, grid.rows),
        wall_thickness_cm=MICROMOUSE_WALL_THICKNESS_CM,
        wall_height_cm=MICROMOUSE_WALL_HEIGHT_CM,
    )
    return _build(grid, drawn_well, header, problems, None, "cells", grid.mark_at(0, 0), heading)


def centre_cells(cols: int, rows: int) -> frozenset[Cell]:
    """The centre of a grid: 2 x 2 cells for an even one, fewer along an odd side."""
    across = sorted({(cols - 1) // 2, cols // 2})
    up = sorted({(rows - 1) // 2, rows // 2})
    return frozenset((col, row) for col in across for row in up)


def _contest_marks(grid: Grid) -> float | None:
    """A text maze without S or G (training grids) gets the contest's: the start in the
    south-west corner cell facing north, the goal the centre cells. The start's heading,
    when it is the contest's."""
    for cell in sorted(centre_cells(grid.cols, grid.rows)) if not grid.goals else ():
        grid.goals[cell] = grid.cell_mark(cell)
    if grid.starts:
        return None
    grid.starts.append(((0, 0), grid.cell_mark((0, 0))))
    return HEADINGS["north"]


def _from_yaml(text: str, file: str, cell_cm: float | None) -> Maze:
    problems = Problems()
    top = Fields(load_text(text, file), problems, "", Mark(file, 1, 1))
    size = top.number("cell_cm", cell_cm, within=CELL_CM)
    thickness = top.number(
        "wall_thickness_cm", MICROMOUSE_WALL_THICKNESS_CM, within=WALL_THICKNESS_CM
    )
    header = _Header(
        name=top.text("name", Path(file).stem),
        file=file,
        cell_cm=cell_cm or size,
        wall_thickness_cm=thickness,
        wall_height_cm=top.number(
            "wall_height_cm", MICROMOUSE_WALL_HEIGHT_CM, within=WALL_HEIGHT_CM
        ),
        description=top.text("description", ""),
    )
    if 0 < header.cell_cm <= thickness:
        problems.add(top.where("wall_thickness_cm"), "walls as thick as a cell leave no passage")
    goal = top.text("goal", "", choices=("exit", "cells"))
    start = top.child("start")
    before = len(problems.items)
    grid = _yaml_grid(top, text.splitlines(), problems)
    drawn_well = len(problems.items) == before
    top.done()
    if grid is None:
        raise MazebotError(problems.items)
    kind = goal if goal in ("exit", "cells") else ""
    return _build(grid, drawn_well, header, problems, start, kind, top.where("goal"))


def _yaml_grid(top: Fields, source: list[str], problems: Problems) -> Grid | None:
    """The map of a YAML maze file, with marks at the characters inside the YAML file."""
    where = top.where("map")
    if "map" not in top.data:
        problems.add(top.mark, "missing 'map' (the wall grid as a block: 'map: |')")
        return None
    if not isinstance(top.data["map"], str):
        top.text("map")
        return None
    indicator = source[where.line - 1][where.column - 1 :][:1]
    if indicator != "|":
        folded = " ('>' would fold the lines into one)" if indicator == ">" else ""
        problems.add(where, f"the map must be a literal block: 'map: |' and the grid below{folded}")
        return None
    text = top.text("map")
    lines = text.splitlines()
    first = next((k for k, line in enumerate(lines) if line.strip()), 0)
    indent = len(source[where.line + first]) - len(lines[first]) if lines else 0

    def mark_at(row: int, col: int) -> Mark:
        return Mark(where.file, where.line + 1 + row, indent + col + 1)

    return parse_grid(text, mark_at, problems, where)


def _build(
    grid: Grid,
    drawn_well: bool,
    header: _Header,
    problems: Problems,
    start: Fields | None,
    goal: str,
    goal_mark: Mark,
    heading: float | None = None,
) -> Maze:
    """Check the start and the goal against the grid, then make the Maze; `heading` is the
    start's when the file does not say.

    The outer wall and the paths are only judged when the map is `drawn_well`.
    """
    pose = _start_pose(grid, header.cell_cm, start, problems, heading)
    gaps = [edge for edge in boundary(grid.cols, grid.rows) if edge not in grid.edges]
    kind = goal or ("cells" if grid.goals else "exit")
    exits = merge(gaps) if kind == "exit" else []
    _check_goal(grid, kind, bool(goal), gaps if drawn_well else None, problems, goal_mark)
    solvable = True
    if drawn_well and pose is not None:
        solvable = _check_reachable(grid, pose[1], kind, exits, problems)
    if pose is None or problems:
        raise MazebotError(problems.items)
    return Maze(
        name=header.name,
        file=header.file,
        cols=grid.cols,
        rows=grid.rows,
        cell_cm=header.cell_cm,
        wall_thickness_cm=header.wall_thickness_cm,
        wall_height_cm=header.wall_height_cm,
        walls=tuple(_wall(edge, header.cell_cm) for edge in merge(grid.edges)),
        start=pose[0],
        goal_cells=frozenset(grid.goals) if kind == "cells" else frozenset(),
        exits=tuple(_wall(edge, header.cell_cm) for edge in exits),
        description=header.description,
        warnings=() if solvable else (f"{header.file}: {NO_PATH}",),
    )


def _start_pose(
    grid: Grid,
    cell_cm: float,
    spec: Fields | None,
    problems: Problems,
    heading: float | None = None,
) -> tuple[Pose, Cell] | None:
    """The start from the map's 'S' and the optional 'start' mapping of a YAML file."""
    drawn = grid.starts[0] if grid.starts else None
    for _, mark in grid.starts[1:]:
        problems.add(mark, f"a second start 'S' (the first is at {_place(grid.starts[0][1])})")
    cell = drawn[0] if drawn else None
    position: tuple[float, float] | None = None
    placed = spec is not None and bool({"cell", "x_cm", "y_cm"} & set(spec.data))
    if spec is not None:
        if placed:
            cell, position = _start_place(grid, cell_cm, spec, problems)
            if drawn is not None and cell is not None and cell != drawn[0]:
                problems.add(
                    spec.where("cell" if "cell" in spec.data else "x_cm"),
                    f"two starts: cell [{cell[0]}, {cell[1]}] here, and the map's 'S' "
                    f"(at {_place(drawn[1])}) in cell [{drawn[0][0]}, {drawn[0][1]}]",
                    "start",
                )
        heading = _heading(spec, problems)
        spec.done()
    if cell is None:
        if not placed:
            hint = ", or give 'start: {cell: [col, row]}'" if spec is not None else ""
            problems.add(grid.mark_at(0, 0), f"no start: put 'S' in the start cell{hint}")
        return None
    if heading is None:
        open_sides = [direction for direction, _ in grid.neighbours(cell)]
        heading = HEADINGS[open_sides[0]] if open_sides else HEADINGS["north"]
    x, y = position or ((cell[0] + 0.5) * cell_cm, (cell[1] + 0.5) * cell_cm)
    return Pose(x, y, heading), cell


def _start_place(
    grid: Grid, cell_cm: float, spec: Fields, problems: Problems
) -> tuple[Cell | None, tuple[float, float] | None]:
    """The start cell, and the position when given in cm."""
    if "cell" in spec.data:
        if "x_cm" in spec.data or "y_cm" in spec.data:
            spec.seen.update(("x_cm", "y_cm"))
            problems.add(spec.mark, "give either 'cell' or 'x_cm' and 'y_cm', not both", "start")
        return _start_cell(grid, spec, problems), None
    x, y = spec.number("x_cm", within=START_CM), spec.number("y_cm", within=START_CM)
    width, height = grid.cols * cell_cm, grid.rows * cell_cm
    if 0 <= x < width and 0 <= y < height:
        cell = min(int(x // cell_cm), grid.cols - 1), min(int(y // cell_cm), grid.rows - 1)
        return cell, (x, y)
    problems.add(
        spec.where("x_cm" if "x_cm" in spec.data else "y_cm"),
        f"start ({x:g}, {y:g}) cm is outside the maze (0 to {width:g} by 0 to {height:g} cm)",
        "start",
    )
    return None, None


def _start_cell(grid: Grid, spec: Fields, problems: Problems) -> Cell | None:
    value = spec.raw("cell")
    items = value if isinstance(value, list) else []
    whole = [v for v in items if isinstance(v, int) and not isinstance(v, bool)]
    if len(items) != 2 or len(whole) != 2:
        problems.add(spec.where("cell"), "'cell' must be [col, row], two whole numbers", "start")
        return None
    col, row = whole
    if 0 <= col < grid.cols and 0 <= row < grid.rows:
        return col, row
    problems.add(
        spec.where("cell"),
        f"start cell [{col}, {row}] is outside the {grid.cols} x {grid.rows} grid "
        f"(columns 0 to {grid.cols - 1}, rows 0 to {grid.rows - 1})",
        "start",
    )
    return None


def _heading(spec: Fields, problems: Problems) -> float | None:
    value = spec.raw("heading")
    if value is None:
        return None
    if isinstance(value, str) and value in HEADINGS:
        return HEADINGS[value]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        wrong = HEADING_DEG.problem("heading", value)
        if wrong:
            problems.add(
                spec.where("heading"), f"{wrong} (degrees counter-clockwise from east)", "start"
            )
            return None
        return -((180.0 - value) % 360.0 - 180.0)
    if isinstance(value, str):
        message = unknown("heading", value, HEADINGS)
    else:
        message = f"'heading' must be {', '.join(HEADINGS)} or degrees counter-clockwise from east"
    problems.add(spec.where("heading"), message, "start")
    return None


def _check_goal(
    grid: Grid,
    kind: str,
    explicit: bool,
    gaps: list[Edge] | None,
    problems: Problems,
    where: Mark,
) -> None:
    """The goal must be there; `gaps` is None when a broken map leaves the outer wall unknown."""
    if kind == "cells":
        if not grid.goals:
            problems.add(
                where if explicit else grid.mark_at(0, 0), "no goal: mark the goal cells with 'G'"
            )
        for gap in gaps or []:
            problems.add(
                grid.edge_mark(gap),
                "an opening in the outer wall, but the goal is the 'G' cells "
                "(close it; a YAML maze with 'goal: exit' may have openings)",
            )
        return
    for mark in grid.goals.values():
        problems.add(mark, "'G' marks a goal cell, but the goal is 'exit'")
    if gaps == []:
        problems.add(
            where if explicit else grid.mark_at(0, 0),
            "no goal: 'goal: exit' needs an opening in the outer wall"
            if explicit
            else "no goal: mark goal cells with 'G', or leave an opening in the outer wall",
        )


def _check_reachable(
    grid: Grid, start: Cell, kind: str, exits: list[Edge], problems: Problems
) -> bool:
    """Whether a path leads from the start to the goal. A maze without one is a puzzle with
    no solution (some contest files are), not a mistake; but a goal cell or an exit that no
    path reaches while others are reached is a slip of the drawing."""
    reached = search(frozenset(grid.edges), grid.cols, grid.rows, start)
    origin = _place(grid.cell_mark(start))
    if kind == "cells":
        missed = [mark for cell, mark in grid.goals.items() if cell not in reached]
        what = "goal cell"
        total = len(grid.goals)
    else:
        pieces = [units(opening) for opening in exits]
        missed = [
            grid.edge_mark(piece[0])
            for piece in pieces
            if not any(inside(unit, grid.cols, grid.rows) in reached for unit in piece)
        ]
        what, total = "exit", len(exits)
    if total and len(missed) == total:
        return False
    for mark in missed:
        problems.add(mark, f"no path from the start (at {origin}) reaches this {what}")
    return True


def _place(mark: Mark) -> str:
    return f"line {mark.line}, column {mark.column}"
