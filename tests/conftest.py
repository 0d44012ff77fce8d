"""Shared fixtures: the paper's robot, trees written on the fly, scripted mock robots."""

from __future__ import annotations

import os
import signal
from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings
from mazebot.backends.mock import MockRobot, parse_scenario

from mazebot.compiler import CompiledTree, compile_tree
from mazebot.kinematics import Kinematics
from mazebot.node import Leaf
from mazebot.node_type import NodeType
from mazebot.outcome import Outcome
from mazebot.profile import RobotProfile, load_profile
from mazebot.registry import discover
from mazebot.runner import Runner
from mazebot.source import load_text
from mazebot.trace import TraceWriter

# The property tests have no wall-clock checks: hypothesis's deadline per example and its
# too_slow health check measure how busy the machine is, not the code. In CI they also
# replay the same examples every run, so a landing never hangs on a random draw; on a
# developer's machine they keep exploring.
settings.register_profile("mazebot", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("ci", settings.get_profile("mazebot"), derandomize=True, print_blob=True)
settings.load_profile("ci" if os.environ.get("CI") else "mazebot")

# The Ctrl-C tests need Ctrl-C to raise KeyboardInterrupt, here and in the children they
# start, as in a terminal; a shell without job control starts its background jobs (a CI
# script's `&`, a nohup) with SIGINT ignored, and children inherit that.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def paper_robot() -> RobotProfile:
    return load_profile(ROOT / "robots" / "ev3_paper.yaml")


@pytest.fixture
def make_tree(tmp_path: Path, paper_robot: RobotProfile) -> Callable[..., CompiledTree]:
    """Compile YAML text written to a file (or a path) for the paper's robot."""

    def make(text: str | Path, **overrides: object) -> CompiledTree:
        path = (
            text
            if isinstance(text, Path)
            else tmp_path / f"tree{len(list(tmp_path.glob('*.yaml')))}.yaml"
        )
        if not isinstance(text, Path):
            path.write_text(text, encoding="utf-8")
        return compile_tree(path, overrides, paper_robot.sensor_names)

    return make


@pytest.fixture
def one_node_tree(tmp_path: Path, paper_robot: RobotProfile) -> Callable[..., CompiledTree]:
    """A tree of one node of a test's own Leaf class (registered for it), with ports."""

    def make(node: type[Leaf], ports: str = "") -> CompiledTree:
        registry = discover()
        registry.add(NodeType.leaf(node, origin=f"tests:{node.__name__}"))
        path = tmp_path / f"{node.__name__}.yaml"
        body = f"{node.__name__}: {{{ports}}}" if ports else node.__name__
        path.write_text(f"trees:\n  Main:\n    {body}\n", encoding="utf-8")
        return compile_tree(path, sensors=paper_robot.sensor_names, registry=registry)

    return make


@pytest.fixture
def make_mock(paper_robot: RobotProfile) -> Callable[[str], MockRobot]:
    """A mock robot whose readings follow a scenario given as YAML text."""

    def make(scenario: str) -> MockRobot:
        data = load_text(scenario, "<scenario>")
        return MockRobot(paper_robot, parse_scenario(data, "<scenario>", paper_robot.sensor_names))

    return make


@pytest.fixture
def run_tree(paper_robot: RobotProfile, tmp_path: Path) -> Callable[..., Outcome]:
    """Run a compiled tree on a robot through the real Runner; `trace=True` writes one."""

    def run(
        tree: CompiledTree, robot: object, *, trace: bool = False, **options: object
    ) -> Outcome:
        writer = TraceWriter(tmp_path / "trace.jsonl") if trace else None
        runner = Runner(tree, robot, Kinematics.of(paper_robot), trace=writer, **options)  # type: ignore[arg-type]
        try:
            return runner.run()
        finally:
            if writer:
                writer.close()

    return run
