"""A robot profile with new wheel numbers, everything else as it was written.

`mazebot ev3 calibrate` measures the wheel diameter and the track width and writes a copy
of the profile with only those two numbers changed: the file's comments, order and layout
stay, and a comment line above each changed line says where the number came from. A
comment line that an earlier calibration left there is replaced, not stacked.

The numbers are found with the YAML parser's own marks (`yaml.compose`: no object is
built), so a block or a flow mapping, any spacing and a trailing comment all work.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from mazebot.errors import MazebotError
from mazebot.profile import RobotProfile, load_profile
from mazebot.source import read_source

WHEELS = "wheels"
NUMBERS = ("diameter_cm", "track_width_cm")
NOTE = "measured by `mazebot ev3 calibrate`"
"""What the comment line above a measured number starts with."""


@dataclass(frozen=True)
class _Number:
    """Where a number of `wheels:` is written in the text."""

    key: str
    start: int  # offsets of its text
    end: int
    line: int  # from 0
    text: str


def with_wheels(text: str, file: str, new: dict[str, float], when: str) -> str:
    """`text` of the profile `file` with the `wheels:` numbers of `new` (keys of NUMBERS)
    replaced, each written to 2 decimals under a comment line saying they were measured
    `when`, and what they were."""
    numbers = [n for n in _numbers(text, file) if n.key in new]
    for number in sorted(numbers, key=lambda n: n.start, reverse=True):
        text = _replaced(text, number, f"{new[number.key]:.2f}")
    lines = text.split("\n")
    for line in sorted({n.line for n in numbers}, reverse=True):
        on_line = [n for n in numbers if n.line == line]
        was = ", ".join(f"{n.key} was {n.text}" for n in on_line)
        indent = lines[line][: len(lines[line]) - len(lines[line].lstrip())]
        comment = f"{indent}# {NOTE} on {when} ({was})"
        if line > 0 and lines[line - 1].strip().startswith(f"# {NOTE}"):
            lines[line - 1] = comment
        else:
            lines.insert(line, comment)
    return "\n".join(lines)


def _replaced(text: str, number: _Number, value: str) -> str:
    """`text` with `value` in place of `number`; a comment after it on its line stays in
    its column where the spaces before it allow."""
    after = text[number.end :]
    spaces = len(after) - len(after.lstrip(" "))
    if after[spaces : spaces + 1] == "#":
        spaces = max(1, spaces - (len(value) - len(number.text)))
        after = " " * spaces + after.lstrip(" ")
    return text[: number.start] + value + after


def write_calibrated(
    profile: RobotProfile, output: Path, new: dict[str, float], when: str
) -> RobotProfile:
    """Write `profile`'s file with the new numbers to `output`, and load it back (the
    check that it is a profile, with these numbers)."""
    text = with_wheels(read_source(profile.file, "robot profile"), profile.file, new, when)
    try:
        output.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise MazebotError(
            f"{output}: cannot write the calibrated profile: {exc.strerror}"
        ) from None
    return load_profile(output)


def _numbers(text: str, file: str) -> list[_Number]:
    """The numbers of NUMBERS under `wheels:`, where they are written."""
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        raise MazebotError(f"{file}: cannot read the robot profile: {exc}") from None
    wheels = _value(root, WHEELS)
    found = []
    for key in NUMBERS:
        node = _value(wheels, key)
        if not (
            isinstance(node, yaml.ScalarNode)
            and node.style is None
            and text[node.start_mark.index : node.end_mark.index] == node.value
        ):
            raise MazebotError(
                f"{file}: cannot rewrite {WHEELS}.{key} in place (it is not a plain number "
                f"there); set it by hand"
            )
        start, end = node.start_mark.index, node.end_mark.index
        found.append(_Number(key, start, end, node.start_mark.line, node.value))
    return found


def _value(node: yaml.Node | None, key: str) -> yaml.Node | None:
    """The value of `key` in a mapping node; None when there is none."""
    if not isinstance(node, yaml.MappingNode):
        return None
    return next(
        (v for k, v in node.value if isinstance(k, yaml.ScalarNode) and k.value == key), None
    )
