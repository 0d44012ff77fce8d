"""One run from file names to outcome: what `mazebot run` and `mazebot trials` share."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from mazebot.compiler import compile_tree
from mazebot.errors import MazebotError, Problem, RunFault
from mazebot.fit import check_fit
from mazebot.kinematics import Kinematics
from mazebot.maze import Maze, load_maze
from mazebot.maze_params import maze_params
from mazebot.outcome import Outcome
from mazebot.profile import RobotProfile, load_profile
from mazebot.provenance import provenance
from mazebot.registry import Registry, default_registry
from mazebot.robot import BackendOptions
from mazebot.runner import Runner
from mazebot.settings import RunSettings
from mazebot.shipped import DEFAULT_MAZE
from mazebot.trace import TraceWriter


class TraceFailed(RunFault):
    """The run ended, but its trace could not be written in full (a full disk): `outcome`
    says how the run ended, the problem names the file and the error."""

    def __init__(self, problem: str, outcome: Outcome) -> None:
        super().__init__(problem)
        self.outcome = outcome


def resolved_profile(settings: RunSettings) -> RobotProfile:
    """The robot of a run: its profile, then the preset's models, then the --model numbers.

    An unknown preset or a bad --model key is bad input on every backend."""
    return load_profile(settings.robot).with_preset(settings.preset).with_model(settings.model)


def run_maze(settings: RunSettings) -> Maze | None:
    """The maze of a run, loaded at its --cell-cm: the --maze file, else the sim's default;
    None for a run in no maze (the mock, an EV3 without --maze)."""
    name = settings.maze or (str(DEFAULT_MAZE) if settings.backend == "sim" else None)
    return None if name is None else load_maze(name, settings.cell_cm)


def check_maze(
    settings: RunSettings, profile: RobotProfile, warn: Callable[[str], None] | None = None
) -> Maze | None:
    """The run's maze (`run_maze`), its warnings told to `warn`, and the robot checked to
    fit its roads (mazebot.fit); None for a run in none."""
    maze = run_maze(settings)
    if maze is not None:
        for warning in maze.warnings:
            if warn is not None:
                warn(warning)
        check_fit(profile, maze)
    return maze


def backend_options(settings: RunSettings, profile: RobotProfile) -> BackendOptions:
    """What the backend gets: the resolved `profile`, so no preset (it is applied already,
    before the --model numbers)."""
    return BackendOptions(
        profile,
        settings.maze,
        settings.scenario,
        settings.seed,
        None,
        settings.address,
        settings.cell_cm,
        link=settings.link,
    )


def run(
    settings: RunSettings,
    registry: Registry | None = None,
    warn: Callable[[str], None] | None = None,
) -> Outcome:
    """Check every input, then run the tree on the backend and return the outcome.

    Bad input raises MazebotError before anything moves; a maze's warnings (no path to the
    goal) go to `warn`. A trace that could not be written in full does not end the run;
    TraceFailed then carries the outcome.
    """
    registry = registry or default_registry()
    profile = resolved_profile(settings)
    maze = check_maze(settings, profile, warn)
    tree = compile_tree(
        settings.tree,
        settings.overrides,
        profile.sensor_names,
        registry,
        maze_params(maze) if maze else None,
    )
    factory = registry.backend(settings.backend)
    options = replace(backend_options(settings, profile), ends_own_run=tree.source.ends_own_run)
    header = provenance(settings, tree.params)
    trace = TraceWriter(settings.trace) if settings.trace else None
    try:
        robot = factory(options)
        try:
            runner = Runner(
                tree,
                robot,
                Kinematics.of(profile),
                tick_s=settings.tick_s,
                time_limit_s=settings.time_limit_s,
                trace=trace,
                header=header,
                mounts=profile.sensors,
                warn=warn,
            )
            outcome = runner.run()
        finally:
            robot.close()
    except MazebotError as error:
        if trace:  # the run's own error first, then the trace's
            trace.close()
            if trace.error:
                error.problems.append(Problem(None, trace.error))
        raise
    finally:
        if trace:
            trace.close()
    if trace and trace.error:
        raise TraceFailed(trace.error, outcome)
    return outcome
