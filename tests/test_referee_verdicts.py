"""The simulator's referee: the verdicts that end a run, judged from the true pose.

The referee is fed poses directly (it is a plain object of the sim backend), or judges a
real run of the Runner on the pymunk simulator.
"""

from __future__ import annotations

from collections import Counter

import pytest
from hypothesis import example, given
from hypothesis import strategies as st
from mazebot.backends.sim import Referee, SimBackend

from mazebot.maze import Maze, Pose, Wall
from mazebot.robot import BackendOptions

HEADINGS = ("east", "north", "west", "south")


def box(cols: int, rows: int, cell_cm: float = 30.0) -> Maze:
    width, height = cols * cell_cm, rows * cell_cm
    walls = (
        Wall(0, 0, width, 0),
        Wall(width, 0, width, height),
        Wall(width, height, 0, height),
        Wall(0, height, 0, 0),
    )
    return Maze("box", "", cols, rows, cell_cm, 1.5, 15.0, walls, Pose(15, 15, 0))


def centre(maze: Maze, col: int, quarter: int, jitter_deg: float = 0.0) -> tuple[float, ...]:
    """A pose at the centre of cell (col, 0), heading `quarter` * 90 degrees (+ jitter),
    wrapped to [-180, 180) as the body reports it."""
    x, y = maze.cell_centre(col, 0)
    heading = (quarter * 90.0 + jitter_deg + 180.0) % 360.0 - 180.0
    return (x, y, heading)


# -- loops: the same cell, entered the same way, again and again

visits = st.lists(
    st.tuples(st.integers(1, 3), st.integers(0, 3), st.floats(-44.9, 44.9)),
    min_size=1,
    max_size=40,
)


@given(steps=visits)
@example(steps=[(1, q, 0.0) for q in (0, 1, 1, 2, 3, 3, 0, 0)])  # four ways into cell 0
@example(steps=[(2, 0, 0.0)] * 8)  # back and forth between 0 and 2, facing east: a loop
@example(steps=[(2, 2, j) for j in (10.0, 10.0, -10.0, -10.0) * 2])  # west: 170 and -170
@example(steps=[(2, 3, 0.0)] * 8)  # south
@example(steps=[(2, 1, -44.7)] * 8)  # north, just: 45.3 degrees
def test_a_loop_is_the_same_cell_entered_with_the_same_heading_four_times(steps) -> None:
    """Each step moves to another cell (col + delta, mod 4) and faces one of the four ways
    (+ less than 45 degrees); the referee calls a loop exactly when one (cell, heading)
    pair has been entered `loop_entries` times, and not before."""
    maze = box(4, 1)
    referee = Referee(maze, centre(maze, 0, 0))
    counts: Counter[tuple[int, int]] = Counter()
    col, t = 0, 0.0
    referee.observe(t, centre(maze, col, 0), 0.0)  # the start cell counts as entered
    counts[(col, 0)] += 1
    for delta, quarter, jitter in steps:
        col, t = (col + delta) % 4, t + referee.rules.sample_period_s
        verdict = referee.observe(t, centre(maze, col, quarter, jitter), 0.0)
        counts[(col, quarter)] += 1
        if counts[(col, quarter)] == referee.rules.loop_entries:
            assert verdict is not None and verdict.outcome == "loop"
            assert f"entered cell ({col}, 0) heading {HEADINGS[quarter]} 4 times" in verdict.reason
            assert verdict.details["cell"] == [col, 0]
            return
        assert verdict is None, (col, quarter, counts)


def test_staying_in_a_cell_is_one_entry() -> None:
    maze = box(4, 1)
    referee = Referee(maze, centre(maze, 0, 0))
    for i in range(40):  # creeping along inside cell 1, facing east
        x, y, heading = centre(maze, 1, 0)
        assert referee.observe(i * 0.05, (x - 10 + i * 0.5, y, heading), 0.0) is None
    assert referee.entries == {((1, 0), 0): 1}


def test_a_cell_counts_as_entered_only_well_inside_it() -> None:
    maze = box(4, 1)
    referee = Referee(maze, (15.0, 15.0, 0.0))
    margin = referee.rules.cell_margin_cm
    referee.observe(0.05, (30.0 + margin - 0.5, 15.0, 0.0), 0.0)  # just over the line
    assert ((1, 0), 0) not in referee.entries
    referee.observe(0.10, (30.0 + margin + 0.5, 15.0, 0.0), 0.0)  # well inside
    assert referee.entries[((1, 0), 0)] == 1


# -- the end of a run that the tree declared


def test_the_tree_succeeding_inside_the_maze_is_a_false_exit(
    make_tree, run_tree, paper_robot
) -> None:
    robot = SimBackend(BackendOptions(paper_robot))  # mazes/paper.yaml, start cell (0, 0)
    tree = make_tree("trees:\n  Main:\n    DriveDistance: {distance_cm: 5}\n")
    outcome = run_tree(tree, robot)
    assert (outcome.outcome, outcome.judged_by) == ("false_exit", "referee")
    assert outcome.reason.startswith(
        "failed at 1st turn: false exit (the tree stopped, taking the robot to be out, "
        "in cell (0, 0))"
    )
    assert outcome.failed_at_turn == 1 and outcome.exit_code == 1
    assert outcome.details["cell"] == [0, 0]
    assert outcome.details["cause"] == "false exit"
    assert outcome.details["cause_detail"].startswith("the tree stopped, taking the robot")
    assert outcome.details["y_cm"] == pytest.approx(20.0, abs=0.5)  # 5 cm north of the start


def test_judge_end_says_escaped_when_the_robot_is_out() -> None:
    maze = box(2, 2)
    referee = Referee(maze, (15.0, 15.0, 0.0))
    verdict = referee.judge_end(3.0, (70.0, 15.0, 0.0))  # east of the east wall
    assert verdict.outcome == "escaped" and verdict.turn == 0
    assert verdict.reason == "escaped at 3.00 s"  # the runner tells the turns
    assert verdict.details == {"x_cm": 70.0, "y_cm": 15.0, "heading_deg": 0.0}
    assert referee.judge_end(4.0, (15.0, 15.0, 0.0)) is verdict  # a verdict is final


def test_judge_end_inside_is_a_false_exit_naming_the_cell() -> None:
    maze = box(2, 2)
    referee = Referee(maze, (15.0, 15.0, 0.0))
    verdict = referee.judge_end(2.5, (44.0, 50.0, 91.0))
    assert verdict.outcome == "false_exit" and verdict.turn == 1
    assert verdict.details == {
        "x_cm": 44.0,
        "y_cm": 50.0,
        "heading_deg": 91.0,
        "cell": [1, 1],
        "cause": "false exit",
        "cause_detail": "the tree stopped, taking the robot to be out, in cell (1, 1)",
    }
    assert verdict.time_s == 2.5
    assert referee.observe(2.55, (70.0, 15.0, 0.0), 0.0) is verdict


# -- stuck and collisions at their thresholds


@pytest.mark.parametrize(("moved_cm", "stuck"), [(1.9, True), (2.1, False)])
def test_stuck_is_less_than_2_cm_in_10_s(moved_cm, stuck) -> None:
    referee = Referee(box(4, 4), (60.0, 60.0, 0.0))
    verdict = None
    for i in range(201):  # 10 s of samples, creeping moved_cm in all
        t = i * 0.05
        verdict = referee.observe(t, (60.0 + moved_cm * t / 10.0, 60.0, 0.0), 0.0)
    if stuck:
        assert verdict is not None and verdict.outcome == "stuck"
        assert verdict.time_s == 10.0
        assert "moved less than 2 cm and turned through less than 45° in 10 s" in verdict.reason
    else:
        assert verdict is None


@pytest.mark.parametrize(("turned_deg", "stuck"), [(44.0, True), (-44.0, True), (46.0, False)])
def test_stuck_is_also_less_than_45_degrees_turned_in_10_s(turned_deg, stuck) -> None:
    """Turning in place is no more stuck than creeping forward: a robot whose headings have
    spanned 45 degrees has done something, either way, across +-180."""
    referee = Referee(box(4, 4), (60.0, 60.0, 170.0))
    verdict = None
    for i in range(201):  # 10 s of samples, turning turned_deg in all
        t = i * 0.05
        heading = (170.0 + turned_deg * t / 10.0 + 180.0) % 360.0 - 180.0
        verdict = referee.observe(t, (60.0, 60.0, heading), 0.0)
    if stuck:
        assert verdict is not None and verdict.outcome == "stuck"
    else:
        assert verdict is None


@pytest.mark.parametrize(("low", "high", "stuck"), [(-10.0, 30.0, True), (-20.0, 30.0, False)])
def test_turning_back_and_forth_is_stuck_within_45_degrees(low, high, stuck) -> None:
    """A robot that turns back and forth across 40 degrees is wobbling in place: after 10 s
    it is stuck; across 50 (a turn tried, undone, tried again) it is at work."""
    referee = Referee(box(4, 4), (60.0, 60.0, 0.0))
    verdict = None
    for i in range(201):
        heading = high if (i // 20) % 2 else low
        verdict = referee.observe(i * 0.05, (60.0, 60.0, heading), 0.0)
    if stuck:
        assert verdict is not None and verdict.outcome == "stuck" and verdict.time_s == 10.0
    else:
        assert verdict is None


@pytest.mark.parametrize(("force_n", "collides"), [(1.0, False), (1.01, True)])
def test_a_collision_is_a_push_above_1_n_for_a_second_without_progress(force_n, collides) -> None:
    referee = Referee(box(4, 4), (60.0, 60.0, 0.0))
    verdict = None
    for i in range(21):  # 1 s pressed, creeping 1 cm in all
        verdict = referee.observe(i * 0.05, (60.0 + i * 0.05, 60.0, 0.0), force_n)
    if collides:
        assert verdict is not None and verdict.outcome == "collision"
        assert verdict.time_s == 1.0 and verdict.details["force_n"] == 1.01
        assert verdict.reason == (
            "failed at 1st turn: drift into a wall, then collision (blocked by a wall for 1.0 s) "
            "at 1.00 s"
        )
    else:
        assert verdict is None
    assert referee.contact_s == pytest.approx(21 * 0.05 if collides else 0.0)


def test_scraping_along_a_wall_moving_on_is_no_collision() -> None:
    referee = Referee(box(8, 4), (30.0, 60.0, 0.0))
    for i in range(60):  # pressed for 3 s, but 2.5 cm a sample: it is getting somewhere
        assert referee.observe(i * 0.05, (30.0 + i * 2.5, 60.0, 0.0), 5.0) is None
    assert referee.contact_s == pytest.approx(3.0)


# -- boundaries, exactly


def pressed(referee: Referee, samples: list[tuple[float, float]], force: float = 5.0):
    """Feed (time, x) samples pushed against a wall; the last verdict."""
    verdict = None
    for t, x in samples:
        verdict = referee.observe(t, (x, 60.0, 0.0), force)
    return verdict


def test_moving_exactly_the_collision_travel_is_progress() -> None:
    referee = Referee(box(4, 4), (60.0, 60.0, 0.0))
    # pressed from 0 s; 2 cm on at 0.5 s (exactly collision_travel_cm): the clock restarts
    samples = [(i * 0.05, 60.0 if i < 10 else 62.0) for i in range(21)]
    assert pressed(referee, samples) is None  # 0.5 s pressed since the progress, not 1 s
    later = pressed(referee, [(i * 0.05, 62.0) for i in range(21, 31)])
    assert later is not None and later.outcome == "collision" and later.time_s == 1.5
    assert later.reason.startswith(
        "failed at 1st turn: drift into a wall, then collision (blocked by a wall for 1.0 s)"
    )


def test_a_collision_gives_the_push_to_a_hundredth_of_a_newton() -> None:
    referee = Referee(box(4, 4), (60.0, 60.0, 0.0))
    verdict = pressed(referee, [(2.0 + i * 0.05, 60.0) for i in range(21)], force=1.23456)
    assert verdict is not None and verdict.details["force_n"] == 1.23
    assert "(blocked by a wall for 1.0 s) at 3.00 s" in verdict.reason  # pressed since 2 s


def test_moving_exactly_the_stuck_distance_is_progress() -> None:
    referee = Referee(box(4, 4), (60.0, 60.0, 0.0))
    verdict = None
    for i in range(201):  # exactly 2 cm in exactly 10 s
        t = i * 0.05
        verdict = referee.observe(t, (60.0 if i < 200 else 62.0, 60.0, 0.0), 0.0)
    assert verdict is None


@pytest.mark.parametrize(("dx", "dy"), [(-13.0, 0.0), (0.0, 13.0), (13.0, -13.0)])
def test_a_cell_is_entered_at_exactly_its_margin(dx, dy) -> None:
    maze = box(4, 4)
    referee = Referee(maze, (15.0, 15.0, 0.0))
    cx, cy = maze.cell_centre(1, 1)
    referee.observe(0.05, (cx + dx, cy + dy, 0.0), 0.0)  # 15 - 2 cm from the centre
    assert referee.entries == {((1, 1), 0): 1}


def test_verdict_details_are_rounded_as_documented() -> None:
    referee = Referee(box(2, 2), (15.0, 15.0, 0.0))
    verdict = referee.judge_end(1.23456789, (44.12345, 50.98765, 91.2345))
    assert verdict.details == {
        "x_cm": 44.12,
        "y_cm": 50.99,
        "heading_deg": 91.2,
        "cell": [1, 1],
        "cause": "false exit",
        "cause_detail": "the tree stopped, taking the robot to be out, in cell (1, 1)",
    }
    assert verdict.time_s == 1.234568
    assert verdict.reason.endswith(" at 1.23 s")


def test_a_false_exit_outside_the_grid_has_no_cell() -> None:
    goal_maze = box(2, 2)
    goal_maze = Maze(
        goal_maze.name,
        goal_maze.file,
        goal_maze.cols,
        goal_maze.rows,
        goal_maze.cell_cm,
        goal_maze.wall_thickness_cm,
        goal_maze.wall_height_cm,
        goal_maze.walls,
        goal_maze.start,
        frozenset({(1, 1)}),  # the goal is a cell: outside the grid is no escape
    )
    referee = Referee(goal_maze, (15.0, 15.0, 0.0))
    verdict = referee.judge_end(2.0, (-10.0, 15.0, 180.0))
    assert verdict.outcome == "false_exit" and verdict.details["cell"] is None
    assert "in cell None" in verdict.reason


@pytest.mark.parametrize(
    ("n", "text"),
    [(1021, "1021st"), (1012, "1012th"), (2113, "2113th"), (101, "101st"), (1002, "1002nd")],
)
def test_ordinals_of_large_numbers(n: int, text: str) -> None:
    from mazebot.outcome import ordinal

    assert ordinal(n) == text


@given(n=st.integers(1, 100_000))
def test_an_ordinal_ends_as_english_says(n: int) -> None:
    from mazebot.outcome import ordinal

    teens = n % 100 in (11, 12, 13)
    suffix = "th" if teens else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    assert ordinal(n) == f"{n}{suffix}"
