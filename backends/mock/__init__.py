"""The mock backend: scripted sensor readings, ideal motors, every command recorded.

For unit tests and a demo without hardware; the scenario format is in docs/mock.md.
"""

from mazebot.backends.mock.robot import (
    DEFAULT_SCENARIO,
    SCENARIOS_DIR,
    Command,
    MockBackend,
    MockRobot,
    Odometry,
)
from mazebot.backends.mock.script import (
    Constant,
    Ramp,
    Reading,
    Scenario,
    Segment,
    Steps,
    load_scenario,
    parse_scenario,
)

__all__ = [
    "DEFAULT_SCENARIO",
    "SCENARIOS_DIR",
    "Command",
    "Constant",
    "MockBackend",
    "MockRobot",
    "Odometry",
    "Ramp",
    "Reading",
    "Scenario",
    "Segment",
    "Steps",
    "load_scenario",
    "parse_scenario",
]
