"""The tree language's semantics (docs/tree-language.md), on the mock robot.

Trees are compiled from YAML and either run through the real Runner or ticked by hand on
a RunContext; sensor readings are scripted in the mock. Which sensors a tick read
(`RunContext.readings`) tells which conditions were ticked.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import py_trees
import pytest
from mazebot.backends.mock import Constant, MockRobot, Scenario, Segment, Steps
from py_trees.behaviour import Behaviour
from py_trees.common import Status

from mazebot.blackboard import RunBlackboard
from mazebot.cli import main as mazebot_main
from mazebot.compiler import CompiledTree, compile_tree, parse_overrides
from mazebot.context import RunContext
from mazebot.errors import MazebotError
from mazebot.kinematics import Kinematics
from mazebot.outcome import Outcome
from mazebot.profile import RobotProfile, load_profile
from mazebot.runner import Runner
from mazebot.treefile import Node, ParamRef

ROOT = Path(__file__).resolve().parent.parent
TREES = Path(__file__).resolve().parent / "trees"
HILL_CLIMB = ROOT / "trees" / "hill_climb.yaml"
SENSORS = ("front", "left", "right")


@pytest.fixture(scope="module")
def profile() -> RobotProfile:
    return load_profile(ROOT / "robots" / "ev3_paper.yaml")


@pytest.fixture
def write(tmp_path: Path) -> Callable[[str], Path]:
    """Write YAML text to a fresh tree file."""
    count = iter(range(1000))

    def make(text: str) -> Path:
        path = tmp_path / f"tree{next(count)}.yaml"
        path.write_text(text, encoding="utf-8")
        return path

    return make


@pytest.fixture
def compile_text(write: Callable[[str], Path]) -> Callable[..., CompiledTree]:
    def make(text: str, **overrides: Any) -> CompiledTree:
        return compile_tree(write(text), overrides, SENSORS)

    return make


def problems(compile_text: Callable[..., CompiledTree], text: str, **overrides: Any) -> str:
    with pytest.raises(MazebotError) as caught:
        compile_text(text, **overrides)
    return "\n".join(str(p) for p in caught.value.problems)


def mock(profile: RobotProfile, *segments: Segment, **readings: Any) -> MockRobot:
    """A mock robot; `front=30` is shorthand for one segment of constant readings."""
    if readings:
        segments = (Segment({k: Constant(v) for k, v in readings.items()}),)
    return MockRobot(profile, Scenario(segments or (Segment(),)))


def steps(*pairs: tuple[float, float]) -> Steps:
    return Steps(tuple(pairs))


def run(tree: CompiledTree, robot: MockRobot, profile: RobotProfile, **options: Any) -> Outcome:
    return Runner(tree, robot, Kinematics.of(profile), **options).run()


def named(tree: CompiledTree, name: str) -> Behaviour:
    found = [n for n in tree.root.iterate() if n.name == name]
    assert len(found) == 1, f"{len(found)} nodes named {name!r}"
    return found[0]


def of_type(tree: CompiledTree, cls: type) -> list[Any]:
    return [n for n in tree.root.iterate() if type(n) is cls]


class Ticker:
    """The compiled root ticked by hand, as the Runner does: `tick_s` of mock time a tick."""

    def __init__(
        self, tree: CompiledTree, robot: MockRobot, profile: RobotProfile, tick_s: float = 0.05
    ):
        self.tree, self.robot, self.tick_s = tree, robot, tick_s
        self.blackboard = RunBlackboard(tree.keys, tree.source.blackboard)
        self.ctx = RunContext(robot, Kinematics.of(profile), self.blackboard)
        self.closed = False
        for node in tree.root.iterate():
            node.setup(ctx=self.ctx)

    def tick(self, times: int = 1) -> Status:
        for _ in range(times):
            self.ctx.new_tick()
            self.tree.root.tick_once()
            self.robot.advance(self.robot.now() + self.tick_s)
        return self.tree.root.status

    def until_done(self, limit_s: float = 60.0) -> float:
        """Tick until the root finishes; the mock time of the tick that finished it."""
        while self.robot.now() < limit_s:
            started = self.robot.now()
            if self.tick() != Status.RUNNING:
                return started
        raise AssertionError(f"still running after {limit_s} s")

    @property
    def read(self) -> set[str]:
        """The sensors the last tick read."""
        return set(self.ctx.readings)

    def close(self) -> None:
        """Close the run's blackboard, as the Runner does when a run ends (once)."""
        if not self.closed:
            self.closed = True
            self.blackboard.close()

    def driving(self) -> bool:
        last = self.robot.commands[-1] if self.robot.commands else None
        return last is not None and (last.left_deg_s, last.right_deg_s) != (0.0, 0.0)


@pytest.fixture
def ticker(
    compile_text: Callable[..., CompiledTree], profile: RobotProfile
) -> Iterator[Callable[..., Ticker]]:
    made: list[Ticker] = []

    def make(
        text: str, robot: MockRobot | None = None, tick_s: float = 0.05, **overrides: Any
    ) -> Ticker:
        tree = compile_text(text, **overrides)
        made.append(Ticker(tree, robot or mock(profile), profile, tick_s))
        return made[-1]

    yield make
    for t in made:
        t.close()


# -- syntax: every way of writing a node compiles to the py_trees class of the table


def test_each_form_of_node_compiles_to_its_py_trees_class(compile_text) -> None:
    tree = compile_text(
        """
        trees:
          Main:
            ReactiveFallback:
              name: top
              children:
                - OutOfMaze
                - Inverter: {name: not_close, child: {SensorBelow: {cm: 5}}}
                - ForceSuccess:
                    SensorBelow: {sensor: left, cm: 5}
                - ForceFailure: Stop
                - Sequence:
                    - Repeat: {num_cycles: 2, child: Stop}
                    - RetryUntilSuccessful: {num_attempts: 3, child: Stop}
                    - RetryUntilSuccessful: {num_attempts: -1, child: Stop}
                - ReactiveSequence: [Stop]
                - Fallback: [Stop]
                - Parallel: {success_count: 1, children: [Stop, Stop]}
                - KeepRunningUntilFailure: {child: Stop}
                - Timeout: {after_s: 2, child: Stop}
        """
    )
    root = tree.root
    assert root.name == "top"
    assert isinstance(root, py_trees.composites.Selector) and root.memory is False
    kinds = [type(c) for c in root.children]
    assert kinds[:4] == [
        type(named(tree, "OutOfMaze")),
        py_trees.decorators.Inverter,
        py_trees.decorators.FailureIsSuccess,
        py_trees.decorators.SuccessIsFailure,
    ]
    assert named(tree, "not_close").decorated.cm == 5.0
    sequence, reactive, fallback = root.children[4:7]
    assert isinstance(sequence, py_trees.composites.Sequence) and sequence.memory is True
    assert isinstance(reactive, py_trees.composites.Sequence) and reactive.memory is False
    assert isinstance(fallback, py_trees.composites.Selector) and fallback.memory is True
    assert [type(c) for c in sequence.children] == [
        py_trees.decorators.Repeat,
        py_trees.decorators.Retry,
        py_trees.decorators.FailureIsRunning,
    ]
    assert sequence.children[0].num_success == 2
    assert sequence.children[1].num_failures == 3
    parallel, keep_running, timeout = root.children[7:]
    assert type(parallel).__module__ == "mazebot.controls"
    assert (parallel.success_count, parallel.failure_count) == (1, 1)
    assert type(keep_running) is py_trees.decorators.SuccessIsRunning
    assert type(timeout).__module__ == "mazebot.controls" and timeout.after_s == 2.0


# -- control nodes: memory and reactivity

GUARDED = """
trees:
  Main:
    {kind}:
      - SensorAbove: {{name: guard, sensor: left, cm: 20}}
      - DriveUntil: {{name: drive, sensor: front, below_cm: 10}}
"""


def test_sequence_resumes_its_running_child_without_rechecking_the_guard(ticker, profile) -> None:
    t = ticker(
        GUARDED.format(kind="Sequence"), mock(profile, Segment({"left": steps((0, 40), (1, 5))}))
    )
    assert t.tick() == Status.RUNNING
    assert t.read == {"left", "front"}
    assert t.tick() == Status.RUNNING
    assert t.read == {"front"}  # the guard that succeeded is not ticked again
    t.tick(40)  # 2 s: the left wall came close at 1 s, but nobody looks
    assert t.tree.root.status == Status.RUNNING
    assert named(t.tree, "drive").status == Status.RUNNING and t.driving()


def test_reactive_sequence_rechecks_the_guard_every_tick_and_halts_the_action(
    ticker, profile
) -> None:
    t = ticker(
        GUARDED.format(kind="ReactiveSequence"),
        mock(profile, Segment({"left": steps((0, 40), (1, 5))})),
    )
    t.tick(2)
    assert t.read == {"left", "front"}  # the guard is ticked again before the running child
    assert t.until_done() == pytest.approx(1.0, abs=0.051)
    assert t.tree.root.status == Status.FAILURE
    assert named(t.tree, "drive").status == Status.INVALID  # halted
    assert not t.driving()  # and halting an action stops the motors


@pytest.mark.parametrize(
    ("kind", "outcome", "time_s"),
    [("Sequence", "timeout", 3.0), ("ReactiveSequence", "failed", 1.0)],
)
def test_sequences_through_the_runner(
    compile_text, profile, kind: str, outcome: str, time_s: float
) -> None:
    robot = mock(profile, Segment({"left": steps((0, 40), (1, 5))}))
    result = run(compile_text(GUARDED.format(kind=kind)), robot, profile, time_limit_s=3.0)
    assert (result.outcome, result.time_s) == (outcome, pytest.approx(time_s, abs=0.051))


ARRIVAL = """
trees:
  Main:
    {kind}:
      - SensorBelow: {{name: arrived, sensor: left, cm: 20}}
      - DriveUntil: {{name: drive, sensor: front, below_cm: 10}}
"""


@pytest.mark.parametrize(
    ("kind", "read_again", "outcome", "time_s"),
    [
        ("Fallback", {"front"}, "timeout", 3.0),  # resumes the running child: never looks left
        ("ReactiveFallback", {"left", "front"}, "escaped", 1.0),  # left < 20 at 1 s wins
    ],
)
def test_fallback_resumes_reactive_fallback_rechecks_the_earlier_child(
    ticker, compile_text, profile, kind: str, read_again: set[str], outcome: str, time_s: float
) -> None:
    scenario = Segment({"left": steps((0, 100), (1, 5))})
    t = ticker(ARRIVAL.format(kind=kind), mock(profile, scenario))
    t.tick(2)
    assert t.read == read_again
    result = run(
        compile_text(ARRIVAL.format(kind=kind)), mock(profile, scenario), profile, time_limit_s=3.0
    )
    assert (result.outcome, result.time_s) == (outcome, pytest.approx(time_s, abs=0.051))
    if kind == "ReactiveFallback":
        t.until_done()
        assert named(t.tree, "drive").status == Status.INVALID and not t.driving()


# -- Parallel

TWO_CONDITIONS = """
trees:
  Main:
    Parallel:
      success_count: {success}
      failure_count: {failure}
      children:
        - SensorBelow: {{sensor: {first}, cm: 20}}
        - SensorBelow: {{sensor: {second}, cm: 20}}
"""


@pytest.mark.parametrize(
    ("success", "failure", "first", "second", "status", "read"),
    [
        (-1, 1, "left", "right", Status.FAILURE, {"left", "right"}),  # the defaults: all, 1
        (1, 1, "left", "right", Status.SUCCESS, {"left"}),  # the first to reach a count decides
        (1, 1, "right", "left", Status.FAILURE, {"right"}),  # ... whichever count it is
        (1, 2, "right", "left", Status.SUCCESS, {"right", "left"}),
        (2, 2, "left", "right", Status.FAILURE, {"left", "right"}),  # 2 successes out of reach
        (-1, -1, "left", "right", Status.FAILURE, {"left", "right"}),
        (1, -1, "right", "right", Status.FAILURE, {"right"}),  # all failed
        (-2, 1, "left", "right", Status.SUCCESS, {"left"}),  # -2: all but one, as in BT.CPP
        (1, -2, "right", "left", Status.FAILURE, {"right"}),
    ],
)
def test_parallel_counts_successes_and_failures_child_by_child(
    ticker, profile, success, failure, first, second, status, read
) -> None:
    text = TWO_CONDITIONS.format(success=success, failure=failure, first=first, second=second)
    t = ticker(text, mock(profile, left=10, right=50))  # left succeeds, right fails
    assert t.tick() == status
    assert t.read == read


TWO_DRIVES = """
trees:
  Main:
    Parallel:
      success_count: {success}
      failure_count: {failure}
      children:
        - DriveUntil: {{name: a, sensor: {sensor_a}, below_cm: 10, timeout_s: {timeout_a}}}
        - DriveUntil: {{name: b, sensor: left, below_cm: 10}}
"""


@pytest.mark.parametrize(
    ("success", "failure", "sensor_a", "timeout_a", "status", "time_s"),
    [
        (1, 1, "front", 60, Status.SUCCESS, 2.0),  # 1 of 2: a at 2 s is enough
        (-1, 1, "front", 60, Status.SUCCESS, 3.0),  # all: waits for b at 3 s
        (-1, 1, "right", 1, Status.FAILURE, 1.0),  # a times out at 1 s: one failure fails it
        (1, 2, "right", 1, Status.SUCCESS, 3.0),  # two failures needed; b succeeds at 3 s
    ],
)
def test_parallel_over_time(
    ticker, profile, success, failure, sensor_a, timeout_a, status, time_s
) -> None:
    robot = mock(
        profile, Segment({"front": steps((0, 100), (2, 5)), "left": steps((0, 100), (3, 5))})
    )
    text = TWO_DRIVES.format(
        success=success, failure=failure, sensor_a=sensor_a, timeout_a=timeout_a
    )
    t = ticker(text, robot)
    assert t.until_done() == pytest.approx(time_s, abs=0.051)
    assert t.tree.root.status == status
    if time_s == 2.0:
        assert named(t.tree, "b").status == Status.INVALID  # the one still running is halted
    if (success, sensor_a) == (-1, "front"):
        assert t.read == {"left"}  # a finished at 2 s and was not ticked again


# -- decorators


@pytest.mark.parametrize(
    ("decorator", "front", "status"),
    [
        ("Inverter", 10, Status.FAILURE),
        ("Inverter", 50, Status.SUCCESS),
        ("ForceSuccess", 10, Status.SUCCESS),
        ("ForceSuccess", 50, Status.SUCCESS),
        ("ForceFailure", 10, Status.FAILURE),
        ("ForceFailure", 50, Status.FAILURE),
    ],
)
def test_inverter_and_forced_results(ticker, profile, decorator, front, status) -> None:
    t = ticker(
        f"trees: {{Main: {{{decorator}: {{SensorBelow: {{cm: 20}}}}}}}}",
        mock(profile, front=front),
    )
    assert t.tick() == status


@pytest.mark.parametrize("decorator", ["Inverter", "ForceSuccess", "ForceFailure"])
def test_decorators_pass_running_through(ticker, decorator) -> None:
    t = ticker(f"trees: {{Main: {{{decorator}: {{DriveUntil: {{below_cm: 10}}}}}}}}")
    assert t.tick(3) == Status.RUNNING
    assert t.tree.root.children[0].status == Status.RUNNING and t.driving()


def test_keep_running_until_failure_restarts_its_child_until_it_fails(
    compile_text, profile
) -> None:
    tree = compile_text(
        """
        trees:
          Main:
            KeepRunningUntilFailure:
              Sequence:
                - SensorAbove: {sensor: front, cm: 20}
                - Turn: {angle_deg: 30}
        """
    )
    # the front is open (50 cm) until the robot has turned 80 degrees, then blocked
    robot = mock(profile, Segment({"front": Constant(50)}, 80.0), Segment({"front": Constant(5)}))
    result = run(tree, robot, profile)
    assert (result.outcome, result.turns) == ("failed", 3)  # 30, 60, 90; then the front is shut
    assert robot.odometry().heading_deg == pytest.approx(90.0, abs=0.5)


def test_repeat_counts_exactly_num_cycles_successes(compile_text, profile) -> None:
    tree = compile_text("trees: {Main: {Repeat: {num_cycles: 3, child: {Turn: {angle_deg: 10}}}}}")
    robot = mock(profile)
    result = run(tree, robot, profile)
    assert (result.outcome, result.turns) == ("escaped", 3)
    assert robot.odometry().heading_deg == pytest.approx(30.0, abs=0.5)


@pytest.mark.parametrize(
    ("cycles", "front", "statuses"),
    [
        (3, 10, "RRS"),  # py_trees' Repeat: one cycle a tick, RUNNING in between
        (3, 50, "F"),  # a failure ends it at once
        (-1, 10, "R" * 20),  # forever
    ],
)
def test_repeat_runs_one_cycle_a_tick(ticker, profile, cycles, front, statuses) -> None:
    t = ticker(
        f"trees: {{Main: {{Repeat: {{num_cycles: {cycles}, child: {{SensorBelow: {{cm: 20}}}}}}}}}}",
        mock(profile, front=front),
    )
    seen = "".join(t.tick().name[0] for _ in statuses)
    assert seen == statuses


@pytest.mark.parametrize(
    ("attempts", "outcome", "turns"),
    [(3, "escaped", 3), (2, "failed", 2), (-1, "escaped", 3), (1, "failed", 1)],
)
def test_retry_until_successful_tries_num_attempts_times(
    compile_text, profile, attempts: int, outcome: str, turns: int
) -> None:
    tree = compile_text(
        f"""
        trees:
          Main:
            RetryUntilSuccessful:
              num_attempts: {attempts}
              child:
                Sequence:
                  - Turn: {{angle_deg: 10}}
                  - SensorBelow: {{sensor: front, cm: 20}}
        """
    )
    # the front reads far until the robot has turned 25 degrees: the third try succeeds
    robot = mock(profile, Segment({"front": Constant(50)}, 25.0), Segment({"front": Constant(5)}))
    result = run(tree, robot, profile)
    assert (result.outcome, result.turns) == (outcome, turns)


# -- Timeout: the backend's clock, not the wall clock

DRIVE_WITH_TIMEOUT = """
trees:
  Main:
    Timeout:
      after_s: {after}
      child:
        DriveUntil: {{name: drive, sensor: front, below_cm: 10, timeout_s: 1000}}
"""


def test_timeout_fires_after_backend_time_not_wall_time(
    compile_text, profile, monkeypatch: pytest.MonkeyPatch
) -> None:
    tree = compile_text(DRIVE_WITH_TIMEOUT.format(after='"100 s"'))
    robot = mock(profile)  # the front never comes close
    # A wall clock that races an hour ahead at each look, and no sleeping: a Timeout on the
    # wall clock would fire at the first tick, one that waited in real time would fail here.
    hours = iter(range(10**9))
    monkeypatch.setattr(time, "monotonic", lambda: 3600.0 * next(hours))
    monkeypatch.setattr(time, "time", lambda: 3600.0 * next(hours))

    def no_sleep(seconds: float) -> None:
        raise AssertionError(f"slept {seconds} s of wall time")

    monkeypatch.setattr(time, "sleep", no_sleep)
    result = run(tree, robot, profile, time_limit_s=1000.0)
    assert result.outcome == "failed"
    assert result.time_s == pytest.approx(100.0, abs=0.051)  # of mock time, 2000 ticks
    assert "timed out after 100 s" in result.reason
    assert named(tree, "drive").status == Status.INVALID  # the child was halted


def test_timeout_passes_on_the_result_of_a_child_that_finishes_in_time(
    compile_text, profile
) -> None:
    tree = compile_text(DRIVE_WITH_TIMEOUT.format(after='"1.5 min"'))
    robot = mock(profile, Segment({"front": steps((0, 255), (30, 5))}))
    result = run(tree, robot, profile, time_limit_s=1000.0)
    assert (result.outcome, result.time_s) == ("escaped", pytest.approx(30.0, abs=0.051))


def test_timeout_counts_from_when_it_starts(ticker, profile) -> None:
    t = ticker(
        """
        trees:
          Main:
            Sequence:
              - Timeout: {after_s: 5, child: {DriveUntil: {sensor: front, below_cm: 10}}}
              - Timeout: {after_s: 5, child: {DriveUntil: {sensor: left, below_cm: 10}}}
        """,
        mock(profile, Segment({"front": steps((0, 255), (3, 5))})),
        tick_s=0.125,  # exact in binary: the times below are exact too
    )
    assert t.until_done() == 8.0  # the first ends at 3 s; the second times out 5 s later
    assert t.tree.root.status == Status.FAILURE


# -- parameters, --set, -$param and units


def bound_to_params(tree: CompiledTree) -> dict[str, set[Any]]:
    """What each `$param` or `-$param` written in the file became in the built nodes."""
    written: dict[str, Node] = {}

    def visit(node: Node) -> None:
        written[node.path] = node
        for child in node.children:
            visit(child)

    for root in tree.source.trees.values():
        visit(root)
    found: dict[str, set[Any]] = {}
    for behaviour in tree.root.iterate():
        node = written[tree.paths[id(behaviour)]]
        for port, raw in node.ports.items():
            if isinstance(raw, ParamRef) and hasattr(behaviour, port):
                ref = ("-$" if raw.negate else "$") + raw.name
                found.setdefault(ref, set()).add(getattr(behaviour, port))
    return found


def test_params_and_overrides_change_the_compiled_ports() -> None:
    paper = bound_to_params(compile_tree(HILL_CLIMB))
    assert paper["$stop_cm"] == {10.0}
    assert paper["-$backoff_cm"] == {-5.0}
    assert (paper["$turn_deg"], paper["-$turn_deg"]) == ({90.0}, {-90.0})
    overrides = parse_overrides(["stop_cm=12", "backoff_cm=7.5", "turn_deg=45"])
    tuned_tree = compile_tree(HILL_CLIMB, overrides)
    tuned = bound_to_params(tuned_tree)
    assert tuned == {
        **paper,
        "$stop_cm": {12.0},
        "-$backoff_cm": {-7.5},
        "$turn_deg": {45.0},
        "-$turn_deg": {-45.0},
    }
    assert tuned_tree.params["stop_cm"] == 12 and tuned_tree.params["backoff_cm"] == 7.5
    in_mm = bound_to_params(
        compile_tree(HILL_CLIMB, parse_overrides(["stop_cm=120 mm", "backoff_cm=50 mm"]))
    )
    assert (in_mm["$stop_cm"], in_mm["-$backoff_cm"]) == ({12.0}, {-5.0})  # units, under a minus


def test_set_on_the_command_line_changes_the_run(write, tmp_path, capsys) -> None:
    tree = write("params: {stop_cm: 10}\ntrees: {Main: {DriveUntil: {below_cm: $stop_cm}}}")
    scenario = tmp_path / "wall.yaml"
    scenario.write_text("segments:\n  - sensors: {front: {start_cm: 40}}\n", encoding="utf-8")
    driven = {}
    for stop in ("10", "12", "150mm"):
        argv = ["run", str(tree), "--backend", "mock", "--scenario", str(scenario), "--json"]
        assert mazebot_main([*argv, "--set", f"stop_cm={stop}"]) == 0
        driven[stop] = json.loads(capsys.readouterr().out)["distance_cm"]
    # the wall starts 40 cm ahead; at 10 cm/s a tick is 0.5 cm
    assert driven["10"] == pytest.approx(30.0, abs=0.6)
    assert driven["12"] == pytest.approx(28.0, abs=0.6)
    assert driven["150mm"] == pytest.approx(25.0, abs=0.6)


def test_bad_overrides_are_rejected_with_exit_status_2(write, capsys) -> None:
    tree = write("params: {stop_cm: 10}\ntrees: {Main: {DriveUntil: {below_cm: $stop_cm}}}")
    assert mazebot_main(["export", str(tree), "--set", "stop_m=12"]) == 2
    err = capsys.readouterr().err
    assert "mazebot: error: --set: unknown parameter 'stop_m'" in err
    assert "did you mean 'stop_cm'?" in err
    assert mazebot_main(["export", str(tree), "--set", "stop_cm=near"]) == 2
    err = capsys.readouterr().err
    assert "port 'below_cm': expected a number in cm, got 'near' (from --set)" in err


@pytest.mark.parametrize(
    ("value", "expected"),
    [(5, -5.0), (-5, 5.0), ("50 mm", -5.0), ("-0.05 m", 5.0)],
)
def test_minus_param_negates_numbers_and_quantities(compile_text, value, expected) -> None:
    tree = compile_text(
        f"params: {{back: {json.dumps(value)}}}\n"
        "trees: {Main: {DriveDistance: {distance_cm: -$back}}}"
    )
    assert tree.root.distance_cm == expected


def test_minus_param_needs_a_number(compile_text) -> None:
    text = "params: {back: true}\ntrees: {Main: {DriveDistance: {distance_cm: -$back}}}"
    assert "-$back needs a number, but back is True" in problems(compile_text, text)


@pytest.mark.parametrize(
    ("ports", "port", "expected"),
    [
        ('DriveDistance: {distance_cm: "-100 mm"}', "distance_cm", -10.0),
        ('DriveDistance: {distance_cm: "0.3 m"}', "distance_cm", 30.0),
        ('DriveDistance: {distance_cm: 1, timeout_s: "500 ms"}', "timeout_s", 0.5),
        ('DriveDistance: {distance_cm: 1, timeout_s: "2 min"}', "timeout_s", 120.0),
        ('DriveUntil: {below_cm: 1, speed_cm_s: "0.1 m/s"}', "speed_cm_s", 10.0),
        ('Turn: {angle_deg: "-90 deg"}', "angle_deg", -90.0),
        ('Turn: {angle_deg: "0.5 rad"}', "angle_deg", pytest.approx(28.6479, abs=1e-4)),
        (
            'Turn: {angle_deg: 1, speed_deg_s: "1 rad/s"}',
            "speed_deg_s",
            pytest.approx(57.2958, abs=1e-4),
        ),
        ('Timeout: {after_s: "250 ms", child: Stop}', "after_s", 0.25),
    ],
)
def test_unit_strings_are_converted_to_the_port_unit(compile_text, ports, port, expected) -> None:
    tree = compile_text(f"trees:\n  Main:\n    {ports}\n")
    assert getattr(tree.root, port) == expected


def test_a_converted_distance_is_driven(compile_text, profile) -> None:
    robot = mock(profile)
    tree = compile_text('trees: {Main: {DriveDistance: {distance_cm: "-100 mm"}}}')
    assert run(tree, robot, profile).outcome == "escaped"
    assert robot.odometry().distance_cm == pytest.approx(-10.0, abs=0.15)


def test_a_unit_the_port_does_not_take_is_an_error(compile_text) -> None:
    found = problems(compile_text, 'trees: {Main: {DriveDistance: {distance_cm: "10 deg"}}}')
    assert "port 'distance_cm': 'deg' is not a unit of this port, which takes cm, mm, m" in found


# -- the blackboard


@pytest.mark.parametrize("reference", ["{limit}", '"{limit}"'])
def test_initial_blackboard_entries_are_read_by_ports(ticker, profile, reference) -> None:
    text = f"blackboard: {{limit: 25}}\ntrees: {{Main: {{SensorBelow: {{cm: {reference}}}}}}}"
    assert ticker(text, mock(profile, front=20)).tick() == Status.SUCCESS
    assert ticker(text, mock(profile, front=30)).tick() == Status.FAILURE


def test_initial_blackboard_values_are_checked_and_converted(ticker, compile_text, profile):
    t = ticker(
        'blackboard: {limit: "250 mm"}\ntrees: {Main: {SensorBelow: {cm: "{limit}"}}}',
        mock(profile, front=20),
    )
    assert t.blackboard.get("limit") == 25.0
    assert t.tick() == Status.SUCCESS
    found = problems(
        compile_text, "blackboard: {limit: near}\ntrees: {Main: {SensorBelow: {cm: {limit}}}}"
    )
    assert (
        "port 'cm': expected a number in cm, got 'near' (the value of 'limit' under 'blackboard')"
        in found
    )


def test_an_output_port_writes_the_entry_a_later_node_reads(ticker, profile) -> None:
    text = """
    trees:
      Main:
        Sequence:
          - ReadSensor: {sensor: front, value: {front_cm}}
          - SensorBelow: {sensor: left, cm: {front_cm}}
    """
    t = ticker(text, mock(profile, front=30, left=20))
    assert t.tick() == Status.SUCCESS
    assert t.blackboard.get("front_cm") == 30.0
    assert ticker(text, mock(profile, front=30, left=40)).tick() == Status.FAILURE


@pytest.mark.parametrize(
    ("body", "message"),
    [
        (
            "Sequence: [{SensorBelow: {cm: {x}}}, {ReadSensor: {sensor: front, value: {x}}}]",
            "blackboard entry 'x' is read before any node writes it",
        ),
        (
            "ReadSensor: {sensor: front, value: 5}",
            "output port 'value' must name a blackboard entry",
        ),
        (
            "Sequence: [{ReadSensor: {sensor: front, value: {x}}}, {SensorBelow: {sensor: {x}, cm: 5}}]",
            "port 'sensor' takes a sensor, but 'x' holds a number",
        ),
        (
            "Timeout: {after_s: {x}, child: Stop}",
            "port 'after_s' of Timeout takes a value or a $parameter, not a blackboard entry",
        ),
        ("Repeat: {num_cycles: {x}, child: Stop}", "port 'num_cycles' of Repeat takes a value"),
        (
            "Parallel: {success_count: {x}, children: [Stop]}",
            "port 'success_count' of Parallel takes a value",
        ),
    ],
)
def test_blackboard_mistakes_are_found_before_the_run(compile_text, body, message) -> None:
    assert message in problems(compile_text, f"blackboard: {{y: 1}}\ntrees:\n  Main:\n    {body}\n")


def test_the_blackboard_of_one_run_does_not_leak_into_the_next(compile_text, profile) -> None:
    tree = compile_text(
        """
        blackboard: {limit: 25}
        trees:
          Main:
            Sequence:
              - SensorBelow: {cm: {limit}}                 # reads the file's 25 ...
              - ReadSensor: {sensor: front, value: {limit}}  # ... then overwrites it
        """
    )
    storage = py_trees.blackboard.Blackboard.storage
    before = dict(storage)
    assert run(tree, mock(profile, front=20), profile).outcome == "escaped"  # limit := 20
    assert storage == before  # nothing of the run is left
    assert not [k for k in storage if k.endswith("/limit")]
    # the same compiled tree again: 22 < 25 (the file's value), not 22 < 20 (the last run's)
    assert run(tree, mock(profile, front=22), profile).outcome == "escaped"
    assert storage == before
    assert tree.source.blackboard == {"limit": 25.0}


def test_each_run_has_its_own_namespace_while_it_runs(ticker, profile) -> None:
    text = "trees: {Main: {ReadSensor: {sensor: front, value: {front_cm}}}}"
    first, second = ticker(text, mock(profile, front=30)), ticker(text, mock(profile, front=40))
    first.tick(), second.tick()
    assert (first.blackboard.get("front_cm"), second.blackboard.get("front_cm")) == (30.0, 40.0)
    assert first.blackboard.namespace != second.blackboard.namespace
    first.close()
    assert not [
        k
        for k in py_trees.blackboard.Blackboard.storage
        if k.startswith(first.blackboard.namespace + "/")
    ]
    assert second.blackboard.get("front_cm") == 40.0


# -- SubTree: remapping, private entries, literals, _autoremap

MEASURE = """
main: Main
trees:
  Main:
    Sequence:
      - SubTree: {id: Measure, side: front, reading: {front_cm}}
      - SensorBelow: {sensor: left, cm: {front_cm}}
  Measure:
    ReadSensor: {sensor: "{side}", value: "{reading}"}
"""


def test_a_subtree_output_remapped_to_a_parent_entry_is_read_by_the_parent(ticker, profile):
    t = ticker(MEASURE, mock(profile, front=30, left=20))
    assert t.tree.keys == {"front_cm"}  # 'reading' is the subtree's name for it
    assert named(t.tree, "Measure").sensor == "front"  # the literal remap binds the port
    assert t.tick() == Status.SUCCESS
    assert t.blackboard.get("front_cm") == 30.0
    assert ticker(MEASURE, mock(profile, front=30, left=40)).tick() == Status.FAILURE


def test_private_entries_of_two_instances_do_not_collide(ticker, compile_text, profile) -> None:
    text = """
    trees:
      Main:
        Sequence:
          - SubTree: {id: FrontCloser, name: than_left, side: left}
          - Inverter:
              SubTree: {id: FrontCloser, name: than_right, side: right}
      FrontCloser:               # succeed when the front reads closer than `side`
        Sequence:
          name: front_closer
          children:
            - ReadSensor: {sensor: "{side}", value: "{side_cm}"}
            - SensorBelow: {sensor: front, cm: "{side_cm}"}
    """
    t = ticker(text, mock(profile, front=30, left=40, right=20))
    assert t.tick() == Status.SUCCESS  # 30 < 40, and not 30 < 20
    private = sorted(t.tree.keys)
    assert len(private) == 2 and "side_cm" not in private
    assert sorted(t.blackboard.get(k) for k in private) == [20.0, 40.0]
    names = {n.name for n in t.tree.root.iterate()}
    assert {"than_left", "than_right"} <= names and "front_closer" not in names  # the instances'
    # the parent cannot see them
    reading = text.replace("side: right}", "side: right}\n          - SensorBelow: {cm: {side_cm}}")
    assert "blackboard entry 'side_cm' is read before any node writes it" in problems(
        compile_text, reading
    )


@pytest.mark.parametrize(
    ("remap", "message"),
    [
        ("side: lefty, reading: {x}", "port 'sensor': unknown sensor 'lefty'"),
        ("side: front, reading: 5", "output port 'value' is bound to a constant"),
        ("reading: {x}", "blackboard entry 'side' is read before any node writes it"),
    ],
)
def test_subtree_remaps_are_checked_against_the_ports(compile_text, remap, message) -> None:
    text = f"""
    main: Main
    trees:
      Main: {{SubTree: {{id: Measure, {remap}}}}}
      Measure: {{ReadSensor: {{sensor: "{{side}}", value: "{{reading}}"}}}}
    """
    assert message in problems(compile_text, text)


AUTOREMAP = """
blackboard: {{limit: 25}}
main: Main
trees:
  Main:
    Sequence:
      - SubTree: {{id: Measure{autoremap}}}
      - SensorBelow: {{sensor: left, cm: {{reading}}}}
  Measure:
    Sequence:
      - SensorBelow: {{cm: {{limit}}}}                      # the parent's entry
      - ReadSensor: {{sensor: front, value: {{reading}}}}   # written for the parent
"""


def test_autoremap_shares_every_entry_with_the_parent(ticker, compile_text, profile) -> None:
    t = ticker(AUTOREMAP.format(autoremap=", _autoremap: true"), mock(profile, front=20, left=10))
    assert t.tree.keys == {"limit", "reading"}
    assert t.tick() == Status.SUCCESS
    assert t.blackboard.get("reading") == 20.0
    found = problems(compile_text, AUTOREMAP.format(autoremap=""))
    assert "blackboard entry 'limit' is read before any node writes it" in found
    assert "blackboard entry 'reading' is read before any node writes it" in found


def test_an_included_library_gives_subtrees_and_the_includer_overrides_its_params(
    profile,
) -> None:
    tree = compile_tree(TREES / "uses_sensing_lib.yaml", sensors=SENSORS)
    assert set(tree.source.trees) == {"Main", "SideIsOpen"}
    assert tree.root.name == "SideIsOpen" and tree.root.margin_cm == 2.0  # not the library's 5
    assert tree.root.sensor == "left"
    assert compile_tree(TREES / "uses_sensing_lib.yaml", {"margin_cm": 7}).root.margin_cm == 7.0
    # left 33 > front 30 + 2, but not + 5
    outcome = run(tree, mock(profile, front=30, left=33), profile)
    assert outcome.outcome == "escaped"


def test_include_mistakes(compile_text) -> None:
    assert "included file 'nowhere.yaml' not found" in problems(
        compile_text, "include: [nowhere.yaml]\ntrees: {Main: Stop}"
    )
    lib = str(TREES / "sensing_lib.yaml")
    assert "tree 'SideIsOpen' is already defined" in problems(
        compile_text, f"include: [{lib}]\ntrees: {{SideIsOpen: Stop}}"
    )


# -- safety and errors


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("trees: {Main: !!python/object/apply:os.system [ls]}", "YAML tag"),
        ("trees: {Main: behaviours.motion.Turn}", "unknown node type 'behaviours.motion.Turn'"),
        ("trees: {Main: {SubTree: {id: os.system}}}", "unknown tree 'os.system'"),
    ],
)
def test_a_tree_file_cannot_name_python(compile_text, text, message) -> None:
    assert message in problems(compile_text, text)


def test_every_mistake_of_a_file_is_reported_with_where_and_did_you_mean(write, capsys) -> None:
    bad = write(
        "trees:\n"
        "  Main:\n"
        "    Sequence:\n"
        "      - DriveUntill: {below_cm: 10}\n"
        "      - Turn: {angle: 90}\n"
    )
    assert mazebot_main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [
        f"mazebot: error: {bad}:4:9: Main/Sequence[0]: unknown node type 'DriveUntill' "
        "(expected one of: AtGoal, AtTarget, Downhill, DownhillCells, DriveCells, DriveDistance, "
        "DriveParallelUntil, DriveUntil, Fallback, Flood, ForceFailure, ForceSuccess, ...); "
        "did you mean 'DriveUntil'?",
        f"mazebot: error: {bad}:5:16: Main/Sequence[1]/Turn: unknown port of Turn 'angle' "
        "(expected one of: angle_deg, speed_deg_s, timeout_s); did you mean 'angle_deg'?",
        f"mazebot: error: {bad}:5:9: Main/Sequence[1]/Turn: Turn needs port 'angle_deg' "
        "(how far to turn; positive is counter-clockwise)",
    ]
