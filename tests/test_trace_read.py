"""Reading a trace back: records by kind, and a bad line named by its line."""

from __future__ import annotations

from pathlib import Path

import pytest

from mazebot.errors import MazebotError
from mazebot.trace import load_trace


def test_blank_lines_are_skipped_and_still_counted(tmp_path: Path) -> None:
    trace = tmp_path / "run.jsonl"
    tick = '{"t": %d, "readings": {}, "status": ""}\n'
    trace.write_text('{"header": {"tree": "t"}}\n\n' + tick % 0 + "  \n" + tick % 1 + '{"t": 2,\n')
    with pytest.raises(MazebotError, match=r"run\.jsonl:6:\d+: not a mazebot trace: not JSON"):
        load_trace(trace)
    trace.write_text(
        '{"header": {"tree": "t"}}\n\n' + tick % 0 + '{"stop": {"t": 0}}\n{"outcome": {}}\n'
    )
    loaded = load_trace(trace)
    assert loaded.header == {"tree": "t"} and loaded.ticks == [
        {"t": 0, "readings": {}, "status": ""}
    ]
    assert loaded.stop == {"t": 0} and loaded.outcome == {}


def test_a_line_that_is_not_utf8_is_named(tmp_path: Path) -> None:
    trace = tmp_path / "run.jsonl"
    trace.write_bytes(b'{"header": {}}\n{"t": "\xff"}\n')
    with pytest.raises(MazebotError, match=r"run\.jsonl:2:1: not a mazebot trace: not UTF-8"):
        load_trace(trace)


def test_a_directory_is_no_trace(tmp_path: Path) -> None:
    with pytest.raises(MazebotError, match="cannot read the trace: it is a directory"):
        load_trace(tmp_path)


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ('{"t": NaN, "readings": {}, "status": ""}', "NaN is not a number a trace holds"),
        ('{"t": 1e400, "readings": {}, "status": ""}', "the tick's 't' must be a finite number"),
        ('{"t": 0, "readings": {"front": -1}, "status": ""}', "the tick's 'readings' must be"),
        ('{"t": 0, "readings": {}, "status": "X"}', "the tick's 'status' must be letters"),
        ('{"t": 0, "readings": {}, "status": "", "pose": [1, 2]}', "'pose' must be 3 finite"),
        ('{"t": 0, "status": ""}', "a tick needs 'readings'"),
        ('{"t": 0, "readings": {}, "status": "SS"}', "one letter for each node of the header"),
        ('{"outcome": {"turns": -1}}', "the outcome's 'turns' must be a whole number"),
        ('{"outcome": {"details": {"faults": [{"t": "x"}]}}}', "a list of faults whose 'kind'"),
        ('{"header": {"tick_s": 0}}', "the header's 'tick_s' must be a finite number from 0.001"),
        ('{"stop": []}', "the stop must be an object"),
    ],
)
def test_a_record_of_the_wrong_shape_is_named_by_its_line(
    tmp_path: Path, line: str, message: str
) -> None:
    trace = tmp_path / "run.jsonl"
    trace.write_text('{"header": {"nodes": []}}\n' + line + "\n")
    with pytest.raises(MazebotError) as caught:
        load_trace(trace)
    assert str(caught.value).startswith(f"{trace}:2:1: not a mazebot trace: ")
    assert message in str(caught.value)
