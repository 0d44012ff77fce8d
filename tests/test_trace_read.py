"""Reading a trace back: records by kind, and a bad line named by its line."""

from __future__ import annotations

from pathlib import Path

import pytest

from mazebot.errors import MazebotError
from mazebot.trace import load_trace


def test_blank_lines_are_skipped_and_still_counted(tmp_path: Path) -> None:
    trace = tmp_path / "run.jsonl"
    trace.write_text('{"header": {"tree": "t"}}\n\n{"t": 0}\n  \n{"t": 1}\n{"t": 2,\n')
    with pytest.raises(MazebotError, match=r"run\.jsonl:6:\d+: not a mazebot trace: not JSON"):
        load_trace(trace)
    trace.write_text('{"header": {"tree": "t"}}\n\n{"t": 0}\n{"stop": {"t": 0}}\n{"outcome": {}}\n')
    loaded = load_trace(trace)
    assert loaded.header == {"tree": "t"} and loaded.ticks == [{"t": 0}]
    assert loaded.stop == {"t": 0} and loaded.outcome == {}


def test_a_line_that_is_not_utf8_is_named(tmp_path: Path) -> None:
    trace = tmp_path / "run.jsonl"
    trace.write_bytes(b'{"header": {}}\n{"t": "\xff"}\n')
    with pytest.raises(MazebotError, match=r"run\.jsonl:2:1: not a mazebot trace: not UTF-8"):
        load_trace(trace)


def test_a_directory_is_no_trace(tmp_path: Path) -> None:
    with pytest.raises(MazebotError, match="cannot read the trace: it is a directory"):
        load_trace(tmp_path)
