"""The causes of failures: one turn count, route turns, and the faults the simulator knows.

A failure is at the route turn of its cause, the first fault not recovered from (an
incomplete turn, a misread that changed a decision; tests/test_recovered_turns.py), else
what its outcome implies ("drift into a wall")."""

from __future__ import annotations

import math
import re
import signal
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
from mazebot.backends.mock import MockRobot
from mazebot.backends.sim import Referee, SimRobot
from mazebot.backends.sim.referee import Rules, fault_detail, route_corners, turn_phrase
from mazebot.backends.sim.turns import TurnWatch
from test_referee_verdicts import box

from mazebot.blackboard import RunBlackboard
from mazebot.context import RunContext
from mazebot.kinematics import Kinematics
from mazebot.maze import Maze, Pose, Wall, load_maze, parse_maze
from mazebot.outcome import EXIT_CODES, count_turns, success_reason
from mazebot.profile import RobotProfile
from mazebot.robot import Verdict

ROOT = Path(__file__).resolve().parent.parent
HILL_CLIMB = ROOT / "trees" / "hill_climb.yaml"
PAPER = load_maze(ROOT / "mazes" / "paper.yaml")
OPEN = "segments:\n  - sensors: {}\n"

STAIRS = """\
cell_cm: 30
goal: exit
start: {heading: north}
map: |
  o---o---o   o
  |   |       |
  o---o   o---o
  |       |   |
  o   o---o   o
  | S |       |
  o---o---o---o
"""
"""Route (0,0) N (0,1) E (1,1) N (1,2) E (2,2), out north: corners at indices 1, 2, 3."""

GOAL = """\
cell_cm: 30
goal: cells
start: {heading: east}
map: |
  o---o---o---o
  | S       G |
  o---o---o---o
"""


def tree(body: str) -> str:
    return "trees:\n  Main:\n" + "".join(f"    {line}\n" for line in body.strip().splitlines())


def slipping(profile: RobotProfile, fraction: float = 0.3) -> RobotProfile:
    """Every in-place turn slips (a share `fraction` of it lost: 30 % by default)."""
    model = replace(profile.motor_model, turn_slip_probability=1.0, turn_slip_fraction=fraction)
    return replace(profile, motor_model=model)


def centre(maze: Maze, cell: tuple[int, int]) -> tuple[float, float, float]:
    x, y = maze.cell_centre(*cell)
    return (x, y, 0.0)


# -- route turns


def test_the_paper_route_has_the_papers_six_corners() -> None:
    route = PAPER.route()
    assert route_corners(route) == (2, 4, 6, 7, 9, 10)
    assert Referee(PAPER, (15.0, 15.0, 90.0)).route_turns == 6


def test_corners_are_where_the_direction_of_travel_changes() -> None:
    assert route_corners([(0, 0), (0, 1), (0, 2)]) == ()  # straight on
    assert route_corners([(0, 0), (0, 1), (1, 1)]) == (1,)
    assert route_corners([(0, 0), (0, 1), (1, 1), (2, 1), (2, 0)]) == (1, 3)
    assert route_corners([(0, 0)]) == () and route_corners([]) == ()


def test_the_route_turn_is_the_corner_the_robot_is_in_or_working_on() -> None:
    maze = parse_maze(STAIRS, "stairs.yaml")
    referee = Referee(maze, centre(maze, (0, 0)))
    assert referee.corners == (1, 2, 3)
    turns = []
    t = 0.0
    for cell in [(0, 0), (0, 1), (1, 1), (1, 2), (2, 2), (1, 2)]:  # and back one cell
        t += 0.05
        referee.observe(t, centre(maze, cell), 0.0)
        turns.append((referee.progress, referee.route_turn()))
    # in a corner cell it is at that corner; on past it, working on the next
    assert turns == [(0, 1), (1, 1), (2, 2), (3, 3), (4, 4), (4, 4)]


def test_a_cell_off_the_route_is_no_progress() -> None:
    maze = parse_maze(STAIRS, "stairs.yaml")
    referee = Referee(maze, centre(maze, (0, 0)))
    referee.observe(0.05, centre(maze, (2, 0)), 0.0)  # walled off from the route
    assert (referee.progress, referee.route_turn()) == (0, 1)
    referee.observe(0.10, centre(maze, (0, 1)), 0.0)
    referee.observe(0.15, centre(maze, (2, 0)), 0.0)
    assert (referee.progress, referee.route_turn()) == (1, 1)


def test_past_the_last_corner_is_after_the_last_turn() -> None:
    maze = parse_maze(STAIRS, "stairs.yaml")
    referee = Referee(maze, centre(maze, (0, 0)))
    t = 0.0
    for cell in [(0, 1), (1, 1), (1, 2), (2, 2)]:
        t += 0.05
        referee.observe(t, centre(maze, cell), 0.0)
    verdict = None
    for _ in range(21):  # pressed against a wall for a second, going nowhere
        t += 0.05
        verdict = referee.observe(t, centre(maze, (2, 2)), 5.0)
    assert verdict is not None and verdict.outcome == "collision"
    assert verdict.turn == 4
    assert verdict.reason.startswith(
        "failed after the last (3rd) turn: drift into a wall, then collision"
    )


@pytest.mark.parametrize(
    ("turn", "corners", "phrase"),
    [
        (1, 6, "at 1st turn"),
        (6, 6, "at 6th turn"),
        (7, 6, "after the last (6th) turn"),
        (1, 0, "at 1st turn"),  # a maze without a route (or a straight one)
        (2, 1, "after the last (1st) turn"),
        (1, 1, "at 1st turn"),
    ],
)
def test_turn_phrases(turn: int, corners: int, phrase: str) -> None:
    assert turn_phrase(turn, corners) == phrase


# -- one turn count


@pytest.mark.parametrize(
    ("turns", "text"), [(0, "0 turns"), (1, "1 turn"), (2, "2 turns"), (11, "11 turns")]
)
def test_turn_counts_in_words(turns: int, text: str) -> None:
    assert count_turns(turns) == text


def test_success_reasons() -> None:
    assert success_reason("escaped", 6, 37.349) == "escaped after 6 turns at 37.35 s"
    assert success_reason("reached_goal", 1, 12.0) == "reached the goal after 1 turn at 12.00 s"


def test_the_paper_run_escapes_after_six_turns_without_a_fault(
    make_tree, run_tree, paper_robot
) -> None:
    robot = SimRobot(paper_robot, PAPER)
    outcome = run_tree(make_tree(HILL_CLIMB), robot)
    assert (outcome.outcome, outcome.reason) == ("escaped", "escaped after 6 turns at 37.35 s")
    assert outcome.turns == 6 and outcome.failed_at_turn is None
    details = outcome.details
    assert details["faults"] == [] and details["slipped_turns"] == 0
    assert details["route_turns"] == 6 and details["misreads"] == {
        "front": 0,
        "left": 0,
        "right": 0,
    }
    assert "cause" not in details and "turns_by_heading" not in details


# -- reached_goal and false exits in goal mazes


def test_a_goal_maze_ends_in_reached_goal(make_tree, run_tree, paper_robot) -> None:
    robot = SimRobot(paper_robot, parse_maze(GOAL, "goal.yaml"))
    body = "Sequence:\n  - Turn: {angle_deg: 360}\n  - DriveDistance: {distance_cm: 60}\n"
    outcome = run_tree(make_tree(tree(body)), robot)
    assert (outcome.outcome, outcome.judged_by) == ("reached_goal", "referee")
    assert re.fullmatch(r"reached the goal after 1 turn at \d+\.\d\d s", outcome.reason)
    assert outcome.exit_code == 0 == EXIT_CODES["reached_goal"]
    assert outcome.failed_at_turn is None and outcome.details["faults"] == []


def test_stopping_short_of_the_goal_is_a_false_exit(make_tree, run_tree, paper_robot) -> None:
    robot = SimRobot(paper_robot, parse_maze(GOAL, "goal.yaml"))
    outcome = run_tree(make_tree(tree("DriveDistance: {distance_cm: 30}")), robot)
    assert outcome.outcome == "false_exit" and outcome.details["cell"] == [1, 0]
    assert outcome.details["cause"] == "false exit" and outcome.exit_code == 1


# -- incomplete turns


def test_slipped_turns_are_incomplete_turns_at_their_route_turns(
    make_tree, run_tree, paper_robot
) -> None:
    robot = SimRobot(slipping(paper_robot, 0.2), PAPER)
    outcome = run_tree(make_tree(HILL_CLIMB), robot)
    assert outcome.outcome == "escaped"  # 20 % short, every time: the next wall corrects it
    assert "cause" not in outcome.details and outcome.details["slipped_turns"] == 6
    faults = outcome.details["faults"]
    assert [f["route_turn"] for f in faults] == [1, 2, 3, 4, 5, 6]
    assert all(f["kind"] == "incomplete turn" and f["slipped"] is True for f in faults)
    first = faults[0]
    assert PAPER.cell_of(first["x_cm"], first["y_cm"]) == PAPER.route()[2]  # the 1st corner
    assert first["target_deg"] == pytest.approx(-90.0, abs=1.0)  # the paper: right first
    assert first["turned_deg"] == pytest.approx(72.0, abs=1.0)  # 20 % of it lost
    assert first["what"] == f"turned {first['turned_deg']:.0f}° of 90° (slipped)"
    assert fault_detail(first) == f"turned {first['turned_deg']:.0f}° of 90°, slipped"
    assert [f["t"] for f in faults] == sorted(f["t"] for f in faults)


def corridor(profile: RobotProfile) -> SimRobot:
    """A robot 15 cm long in a corridor 20 cm wide: it cannot turn far."""
    walls = (Wall(0, 0, 120, 0), Wall(120, 0, 120, 20), Wall(120, 20, 0, 20), Wall(0, 20, 0, 0))
    return SimRobot(profile, Maze("corridor", "", 4, 1, 30.0, 1.5, 15.0, walls, Pose(60, 10, 0)))


def turn_wheels(robot: SimRobot, degrees: float, profile: RobotProfile) -> None:
    """Turn in place left until the wheels say `degrees`, then stop."""
    kinematics = Kinematics.of(profile)
    robot.set_wheel_speeds(-200, 200)
    while kinematics.heading_change_deg(*robot.wheel_positions()) < degrees:
        robot.advance(robot.now() + 0.05)
    robot.stop()


def test_a_turn_a_wall_blocks_is_an_incomplete_turn_blocked(paper_robot) -> None:
    robot = corridor(paper_robot)
    turn_wheels(robot, 90.0, paper_robot)
    [fault] = robot.referee.faults
    assert fault["kind"] == "incomplete turn" and fault["slipped"] is False
    assert fault["what"].endswith("(blocked)") and fault["turned_deg"] < 60.0
    assert fault["target_deg"] >= 90.0
    assert (fault["x_cm"], fault["y_cm"]) == pytest.approx((60.0, 10.0), abs=0.5)
    assert fault_detail(fault).endswith(", blocked")


def test_a_clean_turn_in_the_open_is_no_fault(paper_robot) -> None:
    robot = SimRobot(paper_robot, parse_maze(GOAL.replace("S       G", "S   G    "), "g.yaml"))
    turn_wheels(robot, 90.0, paper_robot)
    robot.set_wheel_speeds(100, 100)  # driving on ends the turn too
    assert robot.referee.faults == []


class HalfWheels:
    """Kinematics where the heading change is half the right wheel minus the left."""

    def heading_change_deg(self, left_deg: float, right_deg: float) -> float:
        return (right_deg - left_deg) / 2.0


def watch(wheels_deg: float, body_deg: float) -> Any:
    """One episode turning the wheels `wheels_deg` while the body turns `body_deg`."""
    w = TurnWatch(HalfWheels(), Rules())  # type: ignore[arg-type]
    assert w.command(True, False, 0.0, (0, 0)) is None
    assert w.command(True, False, 0.3, (-5, 5)) is None  # still the same turn
    tachos = (round(-wheels_deg), round(wheels_deg))
    return w.command(False, False, math.radians(body_deg), tachos)


@pytest.mark.parametrize(
    ("wheels", "body", "incomplete"),
    [
        (90, 80, False),  # exactly the tolerance short
        (90, 79.9, True),
        (45, 0, True),  # exactly the smallest turn checked
        (44, 0, False),
        (-90, -80, False),  # right turns alike
        (-90, -79.9, True),
        (-90, 10, True),  # the wrong way
    ],
)
def test_turn_check_boundaries(wheels: int, body: float, incomplete: bool) -> None:
    found = watch(wheels, body)
    assert (found is not None) == incomplete
    if found is not None:
        assert found.target_deg == wheels
        assert found.turned_deg == pytest.approx(body if wheels > 0 else -body, abs=0.1)


class ThirdWheels:
    """Kinematics where the heading change is a third of the right wheel minus the left."""

    def heading_change_deg(self, left_deg: float, right_deg: float) -> float:
        return (right_deg - left_deg) / 3.0


def test_an_incomplete_turns_angles_are_kept_to_a_tenth_of_a_degree() -> None:
    w = TurnWatch(ThirdWheels(), Rules())  # type: ignore[arg-type]
    w.command(True, False, 0.0, (0, 0))
    found = w.command(False, False, math.radians(20.0), (-137, 138))  # wheels 91.667°
    assert found is not None
    assert (found.target_deg, found.turned_deg) == (91.7, 20.0)


def test_an_episode_is_judged_once_and_a_stop_without_a_turn_is_nothing() -> None:
    w = TurnWatch(HalfWheels(), Rules())  # type: ignore[arg-type]
    assert w.command(False, False, 0.0, (0, 0)) is None
    w.command(True, True, 0.0, (0, 0))
    found = w.command(False, False, 0.0, (-90, 90))
    assert found is not None and found.slipped is True  # as it was when the turn began
    assert found.what == "turned 0° of 90° (slipped)"
    assert w.command(False, False, 0.0, (-180, 180)) is None  # that turn is over


# -- misreads that changed a decision


class Misreading(MockRobot):
    """A mock whose sensors' true distances differ from the script where `truth` says."""

    truth: dict[str, float] = {}
    told: list[tuple[str, float, float, str]]

    def true_distance_cm(self, sensor: str) -> float | None:
        return self.truth.get(sensor, self.distance_cm(sensor))

    def misled(self, sensor: str, read_cm: float, true_cm: float, node: str) -> None:
        self.told.append((sensor, read_cm, true_cm, node))


def misreading(make_mock, truth: dict[str, float]) -> Misreading:
    robot = make_mock("segments:\n  - sensors: {front: 100, left: 50, right: 20}\n")
    robot.__class__ = Misreading
    robot.truth, robot.told = truth, []
    return robot


GREATER = "SensorGreater: {sensor: left, other: right}"


def test_a_misread_that_flips_a_decision_is_told(make_tree, make_mock, run_tree) -> None:
    robot = misreading(make_mock, {"left": 10.0})
    outcome = run_tree(make_tree(tree(f"Sequence:\n  - Stop\n  - {GREATER}")), robot)
    assert outcome.outcome == "escaped"  # the tree decided on the reading, as it must
    assert robot.told == [("left", 50.0, 10.0, "SensorGreater")]


def test_a_misread_that_changes_nothing_is_not_told(make_tree, make_mock, run_tree) -> None:
    robot = misreading(make_mock, {"left": 21.0, "front": 3.0})  # front is never read
    run_tree(make_tree(tree(GREATER)), robot)
    assert robot.told == []


@pytest.mark.parametrize(
    ("body", "truth", "told"),
    [
        ("SensorBelow: {sensor: front, cm: 10}", {"front": 5.0}, ["front"]),
        ("SensorBelow: {sensor: front, cm: 10}", {"front": 99.0}, []),
        ("SensorAbove: {sensor: right, cm: 30}", {"right": 31.0}, ["right"]),
        ("SensorAbove: {sensor: right, cm: 30}", {"right": 30.0}, []),
        ("DriveUntil: {sensor: front, below_cm: 10, timeout_s: 0.1}", {"front": 9.9}, ["front"]),
        ("OutOfMaze", {"front": 255.0, "left": 255.0, "right": 255.0}, ["front", "left", "right"]),
    ],
)
def test_every_condition_decides_through_the_context(
    make_tree, make_mock, run_tree, body: str, truth: dict[str, float], told: list[str]
) -> None:
    robot = misreading(make_mock, truth)
    run_tree(make_tree(tree(body)), robot)
    assert sorted({sensor for sensor, *_ in robot.told}) == told  # the mock tells every tick
    assert {name for *_, name in robot.told} == ({"Main"} if told else set())  # by name


def test_both_sensors_misread_are_told_when_together_they_flip(make_mock) -> None:
    robot = misreading(make_mock, {"left": 20.0, "right": 50.0})
    ctx = RunContext(robot, Kinematics.of(robot.profile), RunBlackboard(frozenset(), {}))
    assert ctx.decide("N", ("left", "right"), lambda r: r["left"] > r["right"]) is True
    assert robot.told == [("left", 50.0, 20.0, "N"), ("right", 20.0, 50.0, "N")]


def test_the_simulator_names_a_misread_that_flipped_a_decision(paper_robot) -> None:
    robot = SimRobot(paper_robot, PAPER)
    left = robot.sensors["left"]
    left.reading, left.misreads = 255.0, 1  # as a misread leaves it: the truth is near
    ctx = RunContext(robot, Kinematics.of(paper_robot), RunBlackboard(frozenset(), {}))
    for _ in range(3):  # the same misread, decided on tick after tick: one fault
        ctx.new_tick()
        ctx.decide("SensorGreater", ("left", "right"), lambda r: r["left"] > r["right"])
    [fault] = robot.referee.faults
    true = left.true_reading
    assert true < 20.0  # the west wall, a few cm away
    assert fault["what"] == f"left read 255 cm, truly {true:g} cm (SensorGreater)"
    assert (fault["sensor"], fault["read_cm"], fault["true_cm"]) == ("left", 255.0, true)
    assert (fault["kind"], fault["node"], fault["route_turn"], fault["t"]) == (
        "sensor misread",
        "SensorGreater",
        1,
        0.0,
    )
    left.misreads = 2  # a new misread: a new fault
    ctx.new_tick()
    ctx.decide("SensorGreater", ("left", "right"), lambda r: r["left"] > r["right"])
    assert len(robot.referee.faults) == 2


def test_a_misreads_truth_is_the_quantised_noise_free_echo(paper_robot) -> None:
    model = replace(paper_robot.ultrasonic_model, misread_probability=1.0)
    robot = SimRobot(replace(paper_robot, ultrasonic_model=model), PAPER, seed=3)
    x, y = robot.body.body.position
    resolution = model.resolution_cm
    for name, sensor in robot.sensors.items():
        assert sensor.misreads == 1
        echo = sensor.echo_cm(x, y, robot.body.body.angle)
        expected = 255.0 if echo is None else round(echo / resolution) * resolution
        assert robot.true_distance_cm(name) == pytest.approx(expected, abs=1e-6)
        assert robot.true_distance_cm(name) != robot.distance_cm(name)


# -- the cause in the reason: timeouts and tree failures


HOLD = "RetryUntilSuccessful: {num_attempts: -1, child: {SensorBelow: {sensor: front, cm: 0}}}"


def test_a_timeout_without_a_fault_is_its_own_cause(make_tree, run_tree, paper_robot) -> None:
    robot = SimRobot(paper_robot, PAPER)
    outcome = run_tree(make_tree(tree(HOLD)), robot, time_limit_s=1.0)
    assert (outcome.outcome, outcome.judged_by) == ("timeout", "runner")
    assert outcome.reason == "failed at 1st turn: timeout (no result after 1 s) at 1.00 s"
    assert (outcome.details["cause"], outcome.details["cause_detail"]) == (
        "timeout",
        "no result after 1 s",
    )
    assert outcome.failed_at_turn == 1 and outcome.details["faults"] == []


def test_a_timeout_after_a_fault_names_the_fault(make_tree, run_tree, paper_robot) -> None:
    robot = SimRobot(slipping(paper_robot), PAPER)
    body = f"Sequence:\n  - Turn: {{angle_deg: 90}}\n  - {HOLD}\n"
    outcome = run_tree(make_tree(tree(body)), robot, time_limit_s=5.0)
    assert outcome.outcome == "timeout" and outcome.details["cause"] == "incomplete turn"
    assert re.fullmatch(
        r"failed at 1st turn: incomplete turn \(turned \d+° of \d+°, slipped\), "
        r"then timeout \(no result after 5 s\) at 5\.00 s",
        outcome.reason,
    )


def test_a_tree_failure_after_a_fault_names_the_fault(make_tree, run_tree, paper_robot) -> None:
    robot = SimRobot(slipping(paper_robot), PAPER)
    body = "Sequence:\n  - Turn: {angle_deg: 90}\n  - SensorBelow: {sensor: front, cm: 0}\n"
    outcome = run_tree(make_tree(tree(body)), robot)
    assert (outcome.outcome, outcome.judged_by) == ("failed", "tree")
    assert re.fullmatch(
        r"failed at 1st turn: incomplete turn \(.*slipped\), then the tree failed at [\d.]+ s",
        outcome.reason,
    )
    assert outcome.failed_at_turn == 1


def test_a_tree_failure_without_a_fault(make_tree, run_tree, paper_robot) -> None:
    robot = SimRobot(paper_robot, PAPER)
    outcome = run_tree(make_tree(tree("SensorBelow: {sensor: front, cm: 0}")), robot)
    assert outcome.reason == "failed at 1st turn: the tree failed at 0.00 s"
    assert (outcome.details["cause"], outcome.details["cause_detail"]) == (
        "tree failure",
        "the tree failed",
    )


class Judging(MockRobot):
    """A mock that notes the endings the runner asks it to judge."""

    asked: list[Verdict]

    def final_verdict(self, ending: Verdict) -> Verdict | None:
        self.asked.append(ending)
        return None


@pytest.mark.parametrize(
    ("body", "outcome"),
    [("Stop", "escaped"), ("SensorBelow: {sensor: front, cm: 0}", "failed"), (HOLD, "timeout")],
)
def test_the_runner_asks_the_backend_to_judge_its_ending(
    make_tree, make_mock, run_tree, body: str, outcome: str
) -> None:
    robot = make_mock(OPEN)
    robot.__class__ = Judging
    robot.asked = []
    result = run_tree(make_tree(tree(body)), robot, time_limit_s=1.0)
    assert [v.outcome for v in robot.asked] == [outcome]
    assert robot.asked[0].reason == result.reason  # the mock judges nothing: the runner's


class EscapesWithATurn(MockRobot):
    """A mock whose referee calls an escape and gives it a turn number."""

    def verdict(self) -> Verdict | None:
        return Verdict("escaped", "out", 0.25, turn=3)


def test_a_success_fails_at_no_turn_whatever_turn_its_verdict_gives(
    make_tree, make_mock, run_tree
) -> None:
    robot = make_mock(OPEN)
    robot.__class__ = EscapesWithATurn
    outcome = run_tree(make_tree(tree(HOLD)), robot)
    assert (outcome.outcome, outcome.failed_at_turn) == ("escaped", None)


# -- the paper preset: both of the paper's causes, the same for the same seed


@pytest.mark.parametrize(
    ("seed", "reason"),
    [
        (
            1,
            "failed at 1st turn: incomplete turn (turned 22° of 90°, slipped), "
            "then collision (blocked by a wall for 1.0 s) at 68.30 s",
        ),
        (
            5,
            "failed at 2nd turn: sensor misread (front read 7.7 cm, truly 44 cm, DriveUntil), "
            "then collision (blocked by a wall for 1.0 s) at 63.25 s",
        ),
    ],
)
def test_the_paper_preset_fails_for_the_papers_reasons(
    make_tree, run_tree, paper_robot, seed: int, reason: str
) -> None:
    runs = [
        run_tree(make_tree(HILL_CLIMB), SimRobot(paper_robot, PAPER, seed=seed, preset="paper"))
        for _ in range(2)
    ]
    assert runs[0].reason == reason
    assert runs[0].details["faults"] == runs[1].details["faults"]  # the seed decides all
    assert runs[0].details["faults"][0]["kind"] in reason


class SignalledJudging(Judging):
    """Judging, and Ctrl-C arrives after the first tick."""

    def advance(self, until_s: float) -> None:
        if self.now() == 0.0:
            signal.raise_signal(signal.SIGINT)
        super().advance(until_s)


def test_an_interrupted_run_is_not_judged(make_tree, make_mock, run_tree) -> None:
    robot = make_mock(OPEN)
    robot.__class__ = SignalledJudging
    robot.asked = []
    outcome = run_tree(make_tree(tree(HOLD)), robot, time_limit_s=1.0)
    assert (outcome.outcome, outcome.reason) == ("interrupted", "stopped by SIGINT")
    assert robot.asked == [] and outcome.failed_at_turn is None


# -- the referee's causes, fed directly


def test_a_stuck_robot_without_a_fault_drifted_into_a_wall() -> None:
    referee = Referee(box(4, 4), (60.0, 60.0, 0.0))
    verdict = None
    for i in range(201):
        verdict = referee.observe(i * 0.05, (60.0, 60.0, 0.0), 0.0)
    assert verdict is not None and verdict.outcome == "stuck"
    assert verdict.reason == (
        "failed at 1st turn: drift into a wall, then stuck (moved less than 2 cm and turned"
        " through less than 45° in 10 s) at 10.00 s"
    )
    assert (verdict.details["cause"], verdict.details["cause_detail"]) == ("drift into a wall", "")


def test_a_loop_without_a_fault_is_its_own_cause() -> None:
    maze = box(4, 4)
    referee = Referee(maze, centre(maze, (0, 0)))
    verdict = None
    for i in range(8):
        verdict = referee.observe(i * 0.05, centre(maze, (i % 2, 0)), 0.0)
    assert verdict is not None and verdict.outcome == "loop"
    assert verdict.reason == (
        "failed at 1st turn: loop (entered cell (0, 0) heading east 4 times) at 0.30 s"
    )
    assert verdict.details["cause"] == "loop"
    assert verdict.details["cause_detail"] == "entered cell (0, 0) heading east 4 times"


def test_the_first_fault_is_the_cause_and_its_route_turn_the_failures() -> None:
    maze = parse_maze(STAIRS, "stairs.yaml")
    referee = Referee(maze, centre(maze, (0, 0)))
    referee.observe(0.05, centre(maze, (1, 1)), 0.0)  # at the 2nd turn
    referee.fault("sensor misread", 0.05, 45.0, 45.0, "left read 255 cm, truly 9 cm (N)")
    referee.observe(0.10, centre(maze, (1, 2)), 0.0)  # at the 3rd
    referee.fault("incomplete turn", 0.10, 45.0, 75.0, "turned 20° of 90° (blocked)")
    assert [f["route_turn"] for f in referee.faults] == [2, 3]
    verdict = referee.judge_ending(Verdict("timeout", "no result after 1 s"), 1.0, (45, 75, 0))
    assert verdict.turn == 2
    assert verdict.reason == (
        "failed at 2nd turn: sensor misread (left read 255 cm, truly 9 cm, N), "
        "then timeout (no result after 1 s) at 1.00 s"
    )
    assert verdict.details["cause_detail"] == "left read 255 cm, truly 9 cm, N"
    referee.fault("incomplete turn", 1.5, 45.0, 75.0, "late")  # after the verdict: not kept
    assert len(referee.faults) == 2


def test_a_run_keeps_its_first_hundred_faults() -> None:
    referee = Referee(box(4, 4), (60.0, 60.0, 0.0))
    for i in range(101):
        referee.fault("sensor misread", i * 0.05, 60.0, 60.0, f"fault {i}")
    assert len(referee.faults) == 100 and referee.faults[-1]["what"] == "fault 99"


def test_a_success_ending_is_judged_as_the_tree_ending_the_run() -> None:
    referee = Referee(box(4, 4), (60.0, 60.0, 0.0))
    verdict = referee.judge_ending(Verdict("escaped", "the tree succeeded"), 2.0, (150, 60, 0))
    assert (verdict.outcome, verdict.reason, verdict.turn) == ("escaped", "escaped at 2.00 s", 0)
    inside = Referee(box(4, 4), (60.0, 60.0, 0.0))
    verdict = inside.judge_ending(Verdict("escaped", "the tree succeeded"), 2.0, (60, 60, 0))
    assert verdict.outcome == "false_exit"


@pytest.mark.parametrize(
    ("what", "detail"),
    [
        ("turned 22° of 90° (slipped)", "turned 22° of 90°, slipped"),
        (
            "left read 255 cm, truly 9.2 cm (SensorGreater)",
            "left read 255 cm, truly 9.2 cm, SensorGreater",
        ),
        ("read 3 cm (a) (Node)", "read 3 cm (a), Node"),  # the last parenthesis is the node
        ("no parenthesis", "no parenthesis"),
        ("open (parenthesis", "open (parenthesis"),
        ("(only a parenthesis)", "(only a parenthesis)"),
    ],
)
def test_a_faults_detail_is_its_what_with_the_last_parenthesis_after_a_comma(
    what: str, detail: str
) -> None:
    from mazebot.backends.sim.referee import fault_detail

    assert fault_detail({"what": what}) == detail


def test_a_fault_is_recorded_where_and_when_it_happened_to_the_hundredth() -> None:
    referee = Referee(box(4, 4), (60.0, 60.0, 0.0))
    referee.fault("incomplete turn", 1.23456789, 61.23456, 59.87654, "short", slipped=True)
    assert referee.faults == [
        {
            "kind": "incomplete turn",
            "t": 1.234568,
            "route_turn": 1,
            "x_cm": 61.23,
            "y_cm": 59.88,
            "what": "short",
            "slipped": True,
        }
    ]
