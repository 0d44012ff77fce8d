"""The simulator's referee: escaped, collision, stuck, loop, and the turn a failure is at."""

from __future__ import annotations

import pytest
from mazebot.backends.sim import Referee, SimRobot

from mazebot.maze import Maze, Pose, Wall, parse_maze
from mazebot.outcome import EXIT_CODES, Outcome, ordinal
from mazebot.profile import load_profile
from mazebot.robot import Verdict

PROFILE = load_profile("robots/ev3_paper.yaml")
SPEED = 360.0  # deg/s: about 17.6 cm/s


def box(width: float, height: float, start: Pose) -> Maze:
    walls = (
        Wall(0, 0, width, 0),
        Wall(width, 0, width, height),
        Wall(width, height, 0, height),
        Wall(0, height, 0, 0),
    )
    return Maze("box", "", round(width / 30), round(height / 30), 30.0, 1.5, 15.0, walls, start)


EXIT_MAZE = """\
cell_cm: 30
wall_thickness_cm: 1.5
goal: exit
map: |
  o---o---o
  |       |
  o   o---o
  | S
  o---o---o
"""


def run_until_verdict(robot: SimRobot, limit_s: float = 30.0) -> None:
    while robot.verdict() is None and robot.now() < limit_s:
        robot.advance(robot.now() + 0.05)


def test_driving_out_of_the_exit_is_escaped() -> None:
    maze = parse_maze(EXIT_MAZE, "exit.yaml")
    robot = SimRobot(PROFILE, maze)
    robot.set_wheel_speeds(SPEED, SPEED)
    run_until_verdict(robot)
    verdict = robot.verdict()
    assert verdict is not None and verdict.outcome == "escaped"
    assert verdict.turn == 0
    assert robot.pose()[0] > maze.width_cm + 0.75  # out through the east gap
    assert verdict.time_s == pytest.approx((maze.width_cm - 15) / 17.6, abs=0.5)


def test_driving_into_a_wall_is_a_collision_after_a_second() -> None:
    robot = SimRobot(PROFILE, box(120, 120, Pose(60, 60, 0)))
    robot.set_wheel_speeds(SPEED, SPEED)
    run_until_verdict(robot)
    verdict = robot.verdict()
    assert verdict is not None and verdict.outcome == "collision"
    assert verdict.reason.startswith("failed at 1st turn: drift into a wall, then collision")
    arrival = (120 - 0.75 - 9 - 60) / 17.6  # the bumper reaches the wall
    assert arrival + 0.9 < verdict.time_s < arrival + 1.5
    assert verdict.details["force_n"] > 1.0


def test_scraping_along_a_wall_is_not_a_collision() -> None:
    robot = SimRobot(PROFILE, box(600, 60, Pose(30, 40, 10)))  # 10 deg into the north wall
    robot.set_wheel_speeds(SPEED, SPEED)
    run_until_verdict(robot, limit_s=8.0)
    assert robot.verdict() is None
    assert robot.referee.contact_s > 3.0  # it did touch the wall, all along
    x, _, _ = robot.pose()
    assert x > 150


def test_a_robot_that_does_not_move_is_stuck_after_10_s() -> None:
    robot = SimRobot(PROFILE, box(120, 120, Pose(60, 60, 0)))
    run_until_verdict(robot)
    verdict = robot.verdict()
    assert verdict is not None and verdict.outcome == "stuck"
    assert verdict.time_s == pytest.approx(10.0, abs=0.06)


def test_a_robot_turning_in_place_is_not_stuck() -> None:
    """Turning in place is the robot at work (a checked turn and its completions can take
    longer than 10 s), not a robot stuck: it ends by the time limit here."""
    robot = SimRobot(PROFILE, box(120, 120, Pose(60, 60, 0)))
    robot.set_wheel_speeds(-100, 100)
    run_until_verdict(robot, limit_s=25.0)
    assert robot.verdict() is None
    _, _, heading = robot.pose()
    assert robot.now() >= 25.0 and heading != 0.0


def test_entering_the_same_cell_the_same_way_again_and_again_is_a_loop() -> None:
    robot = SimRobot(PROFILE, box(240, 60, Pose(15, 15, 0)))
    for trip in range(8):  # back and forth between cells (0, 0) and (1, 0), facing east
        speed = SPEED if trip % 2 == 0 else -SPEED
        robot.set_wheel_speeds(speed, speed)
        robot.advance(robot.now() + 2.0)
        if robot.verdict():
            break
    verdict = robot.verdict()
    assert verdict is not None and verdict.outcome == "loop"
    assert "heading east 4 times" in verdict.reason


def test_a_verdict_is_final() -> None:
    robot = SimRobot(PROFILE, box(120, 120, Pose(60, 60, 0)))
    robot.set_wheel_speeds(SPEED, SPEED)
    run_until_verdict(robot)
    first = robot.verdict()
    robot.set_wheel_speeds(-SPEED, -SPEED)
    robot.advance(robot.now() + 3.0)
    assert robot.verdict() is first


@pytest.mark.parametrize(
    ("n", "text"),
    [
        (1, "1st"),
        (2, "2nd"),
        (3, "3rd"),
        (4, "4th"),
        (11, "11th"),
        (12, "12th"),
        (13, "13th"),
        (21, "21st"),
        (22, "22nd"),
        (111, "111th"),
    ],
)
def test_ordinals(n: int, text: str) -> None:
    assert ordinal(n) == text


UNSOLVABLE = """\
cell_cm: 30
map: |
  o---o---o---o
  | S         |
  o   o---o---o
  |       | G |
  o---o---o---o
"""


def test_seeing_every_reachable_cell_of_a_maze_without_a_solution_is_no_solution() -> None:
    maze = parse_maze(UNSOLVABLE, "closed.yaml")
    assert maze.route() == [] and len(maze.reachable_cells()) == 5
    referee = Referee(maze, (15.0, 45.0, -90.0))
    tour = [(15, 45), (15, 15), (45, 15), (15, 15), (15, 45), (45, 45)]
    for i, (x, y) in enumerate(tour):
        assert referee.observe(i * 2.0, (x, y, 0.0), 0.0) is None  # 4 of 5 cells seen
    verdict = referee.observe(82.15, (75.0, 45.0, 0.0), 0.0)
    assert verdict is not None and verdict.outcome == "no_solution"
    assert (
        verdict.reason == "no_solution: saw all 5 reachable cells, no path to the goal, at 82.15 s"
    )
    assert verdict.details["reachable_cells"] == 5
    assert verdict.turn == 0  # no route, so no route turn to fail at
    assert EXIT_CODES["no_solution"] == 1
    assert Outcome("no_solution", verdict.reason, 82.15, 1, 0, 0.0, "referee").exit_code == 1


def test_a_maze_with_a_solution_never_ends_as_no_solution() -> None:
    maze = parse_maze(UNSOLVABLE.replace("|       | G |", "|         G |"), "open.yaml")
    referee = Referee(maze, (15.0, 45.0, -90.0))
    for i, (x, y) in enumerate([(15, 45), (45, 45), (75, 45), (15, 15), (45, 15)]):
        assert referee.observe(i * 2.0, (x, y, 0.0), 0.0) is None
    assert referee.observe(20.0, (75.0, 15.0, 0.0), 0.0).outcome == "reached_goal"


def test_an_unsolvable_maze_not_yet_seen_ends_at_the_time_limit() -> None:
    referee = Referee(parse_maze(UNSOLVABLE, "closed.yaml"), (15.0, 45.0, -90.0))
    assert referee.observe(0.0, (15.0, 45.0, 0.0), 0.0) is None
    ending = referee.judge_ending(Verdict("timeout", "time limit 300 s"), 300.0, (15, 45, 0))
    assert ending.outcome == "timeout"
