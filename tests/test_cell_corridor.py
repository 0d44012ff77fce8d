"""Issue 8's must-show: "The drive-one-cell node holds the robot within 2 cm of the road's
centre line and 3 degrees of the heading over a 10-cell corridor, under the `paper`
preset's noise."

A straight corridor of 30 cm cells, one cell wide, closed behind the start and open at the
far end; the paper's robot (robots/ev3_paper.yaml) with `--preset paper` (its misreads and
slips). The tree starts the map and drives one cell at a time, ten times. The simulator's
trace gives the true pose every tick: the robot's offset from the centre line (x = 15 cm)
and its heading error from north, on every tick of the run.

The tree stops in cell (0, 10), short of the exit: the referee calls that a false exit.
What is judged here is the path.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from mazebot.session import run
from mazebot.settings import RunSettings
from mazebot.trace import read_trace

ROOT = Path(__file__).resolve().parent.parent
ROBOT = str(ROOT / "robots" / "ev3_paper.yaml")
CELLS = 10
ROWS = CELLS + 2  # the start cell, ten more, and one before the exit
CENTRE_X_CM = 15.0
NORTH_DEG = 90.0
MAX_OFFSET_CM = 2.0
MAX_HEADING_DEG = 3.0

TREE = f"""\
params:                  # the run's maze fills these
  maze_size: 16x16
  cell_cm: 18
  wall_cm: 1.2
  start_cell: "0,0"
  start_heading: north
  goal: exit
trees:
  Corridor:
    Sequence:
      - StartMap:
          size: $maze_size
          cell_cm: $cell_cm
          wall_cm: $wall_cm
          start: $start_cell
          heading: $start_heading
          goal: $goal
      - Repeat:
          num_cycles: {CELLS}
          child:
            DriveCells: {{cells: 1}}
"""


def corridor(folder: Path, start: str = "{heading: north}", name: str = "centred") -> Path:
    """The corridor as a YAML maze file: 1 x 12 cells of 30 cm, the exit at the north end."""
    rows = ["  |   |"] * ROWS
    posts = ["  o   o"] * (ROWS - 1)
    grid = ["  o   o"]
    for row, post in zip(rows, [*posts, "  o---o"], strict=True):
        grid += [row, post]
    if "cell" not in start and "x_cm" not in start:
        grid[-2] = "  | S |"
    path = folder / f"corridor_{name}.yaml"
    path.write_text(
        "name: corridor\ncell_cm: 30\nwall_thickness_cm: 1.2\nwall_height_cm: 15\n"
        f"start: {start}\ngoal: exit\nmap: |\n" + "\n".join(grid) + "\n",
        encoding="utf-8",
    )
    return path


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("corridor")
    (folder / "corridor.yaml").write_text(TREE, encoding="utf-8")
    return folder


def drive(folder: Path, maze: Path, seed: int, **options: Any) -> list[dict[str, Any]]:
    """Run the tree in the corridor; the ticks of its trace, after checking it drove ten
    cells, stopping in cell (0, 10) without touching a wall."""
    trace = folder / f"trace_{maze.stem}_{seed}.jsonl"
    settings = RunSettings(
        tree=str(folder / "corridor.yaml"),
        maze=str(maze),
        robot=ROBOT,
        preset="paper",
        seed=seed,
        trace=str(trace),
        **options,
    )
    outcome = run(settings)
    assert outcome.outcome == "false_exit", outcome.reason  # the tree stopped, inside
    assert outcome.details["cell"] == [0, CELLS]
    assert outcome.details["faults"] == []
    header, ticks, _ = read_trace(trace)
    assert header["params"]["maze_size"] == f"1x{ROWS}"  # the maze's, not the tree's own
    assert ticks[-1]["pose"][1] == pytest.approx(15.0 + 30.0 * CELLS, abs=2.0)
    return ticks


def errors(tick: dict[str, Any]) -> tuple[float, float]:
    """The true pose's offset from the centre line (cm, + east) and heading error (deg)."""
    x_cm, _, heading_deg = tick["pose"]
    return x_cm - CENTRE_X_CM, (heading_deg - NORTH_DEG + 180.0) % 360.0 - 180.0


def worst(ticks: list[dict[str, Any]]) -> str:
    """The largest errors, and where they were, for the failure message."""
    offset = max(ticks, key=lambda t: abs(errors(t)[0]))
    heading = max(ticks, key=lambda t: abs(errors(t)[1]))
    return (
        f"max offset {abs(errors(offset)[0]):.2f} cm (t {offset['t']:.2f} s, "
        f"y {offset['pose'][1]:.1f} cm), max heading error {abs(errors(heading)[1]):.2f} deg "
        f"(t {heading['t']:.2f} s, y {heading['pose'][1]:.1f} cm)"
    )


def within(ticks: list[dict[str, Any]], offset_cm: float, heading_deg: float) -> bool:
    return all(
        abs(offset) <= offset_cm and abs(heading) <= heading_deg
        for offset, heading in map(errors, ticks)
    )


@pytest.mark.parametrize(
    "seed",
    [
        *range(12),
        59,  # a misread on a drive's first ticks once turned the robot 4.7 degrees
        121,  # three misreads in five ticks once turned it 3.5 degrees
    ],
)
def test_drive_cells_holds_the_centre_line_and_heading_over_ten_cells(folder, seed: int) -> None:
    ticks = drive(folder, corridor(folder), seed)
    assert len(ticks) > 100
    assert within(ticks, MAX_OFFSET_CM, MAX_HEADING_DEG), f"seed {seed}: {worst(ticks)}"


@pytest.mark.parametrize("seed", [59, 121])
def test_without_misreads_the_failing_seeds_hold_the_line(folder, seed: int) -> None:
    """The contrast for the known failures above: the paper preset with its misreads off."""
    ticks = drive(folder, corridor(folder), seed, model={"ultrasonic.misread_probability": 0.0})
    assert within(ticks, MAX_OFFSET_CM, MAX_HEADING_DEG), f"seed {seed}: {worst(ticks)}"


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize(
    ("x_cm", "heading_deg"),
    [
        (17.0, 93.0),  # 2 cm right of the line, 3 degrees toward it
        (13.0, 87.0),  # 2 cm left, 3 degrees toward it
        (17.0, 87.0),  # 2 cm right, 3 degrees away from it
        (13.0, 93.0),  # 2 cm left, 3 degrees away
    ],
)
def test_a_start_2_cm_and_3_degrees_off_converges(
    folder, seed: int, x_cm: float, heading_deg: float
) -> None:
    """From the third cell on the robot is within the must-show's bounds, and it ends the
    ten cells within 1 cm of the line and 2 degrees of north."""
    start = f"{{x_cm: {x_cm:g}, y_cm: 15, heading: {heading_deg:g}}}"
    ticks = drive(folder, corridor(folder, start, f"{x_cm:g}_{heading_deg:g}"), seed)
    assert errors(ticks[0]) == pytest.approx((x_cm - 15.0, heading_deg - 90.0), abs=0.01)
    later = [t for t in ticks if t["pose"][1] >= 15.0 + 2 * 30.0]
    assert within(later, MAX_OFFSET_CM, MAX_HEADING_DEG), worst(later)
    assert within(ticks[-1:], 1.0, 2.0), worst(ticks[-1:])
    assert within(ticks, 3.0, 8.0), worst(ticks)  # it never swings far while converging


TURN_AWAY = TREE.replace(
    f"""      - Repeat:
          num_cycles: {CELLS}
          child:
            DriveCells: {{cells: 1}}
""",
    """      - DriveCells: {cells: 1}
      - TurnTo: {to: left}
""",
)


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("heading_deg", [100.0, 80.0])
def test_the_heading_error_the_walls_reveal_is_turned_away_by_the_next_turn(
    folder, seed: int, heading_deg: float
) -> None:
    """Started 10 degrees off, one cell does not square the robot up (it ends 3 to 4 degrees
    off the other way); the error DriveCells learnt from the walls stays in the pose, and
    TurnTo's quarter turn takes it away."""
    tree = folder / "turn_away.yaml"
    tree.write_text(TURN_AWAY, encoding="utf-8")
    maze = corridor(folder, f"{{x_cm: 15, y_cm: 15, heading: {heading_deg:g}}}", "skewed")
    trace = folder / f"turn_away_{heading_deg:g}_{seed}.jsonl"
    run(RunSettings(tree=str(tree), maze=str(maze), robot=ROBOT, seed=seed, trace=str(trace)))
    header, ticks, _ = read_trace(trace)
    drive_index = [node[2] for node in header["nodes"]].index("DriveCells")
    driven = next(t for t in ticks if t["status"][drive_index] == "S")
    after_drive = errors(driven)[1]
    after_turn = (ticks[-1]["pose"][2] - 180.0 + 180.0) % 360.0 - 180.0
    assert abs(after_drive) > 2.0, after_drive  # still off when the drive ends
    assert abs(after_turn) < 0.5 * abs(after_drive), (after_drive, after_turn)
