"""Whatever a trace file holds, `mazebot plot` draws it or says what is wrong with it.

A short real trace (the paper's tree on the mock, so it is quick, and in the simulator's
maze so it has poses) is mutated the way tests/test_input_fuzz.py mutates the other
inputs: its numbers replaced by NaN, infinities, huge and negative values; characters and
lines deleted, inserted, swapped. Each example must end in a drawn figure or a
MazebotError that names the trace (with the line and column where it has them); nothing
else may come out, and no example may hang.
"""

from __future__ import annotations

import os
import re
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import matplotlib.pyplot as plt
import pytest
from fuzz_text import mutants
from hypothesis import given, settings
from hypothesis import strategies as st
from test_input_fuzz import CHARS, FUZZ, HANG_S, bounded

from mazebot.errors import MazebotError
from mazebot.plot import figure, load_run
from mazebot.session import run
from mazebot.settings import RunSettings

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def trace_text(tmp_path_factory: pytest.TempPathFactory) -> str:
    path = tmp_path_factory.mktemp("trace") / "run.jsonl"
    tree = str(ROOT / "trees" / "hill_climb.yaml")
    run(RunSettings(tree=tree, time_limit_s=0.5, trace=str(path)))
    return path.read_text(encoding="utf-8")


NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
VALUES = st.sampled_from(
    [
        "NaN",
        "Infinity",
        "-Infinity",
        "1e400",
        "-1",
        "0",
        "1e-320",
        "9" * 400,
        '"x"',
        "null",
        "[]",
        "{}",
        "true",
    ]
)  # Python's json reads NaN and Infinity: a trace may hold them


@st.composite
def with_json_numbers(draw: st.DrawFn, text: str) -> str:
    """`text` with one to four of its numbers replaced by odd values of any JSON kind."""
    spans = [m.span() for m in NUMBER.finditer(text)]
    chosen = draw(st.lists(st.sampled_from(spans), min_size=1, max_size=4, unique=True))
    for start, end in sorted(chosen, reverse=True):
        text = text[:start] + draw(VALUES) + text[end:]
    return text


TALLY: Counter[str] = Counter()
"""Outcomes of the fuzzed traces: drawn, refused (seen with -s)."""


@pytest.fixture(scope="module", autouse=True)
def report_tally() -> Iterator[None]:
    TALLY.clear()
    yield
    print(
        f"\ntrace fuzz: {sum(TALLY.values())} inputs, "
        + ", ".join(f"{n} {k}" for k, n in TALLY.items())
    )


# drawing is slow: 120 examples in CI; MAZEBOT_FUZZ_EXAMPLES for a longer campaign
@settings(FUZZ, max_examples=int(os.environ.get("MAZEBOT_FUZZ_EXAMPLES", "120")))
@given(data=st.data())
def test_a_mutated_trace_is_drawn_or_refused_with_its_name(
    data: st.DataObject, trace_text: str, tmp_path_factory: pytest.TempPathFactory
) -> None:
    text = data.draw(
        st.one_of(with_json_numbers(trace_text), mutants(trace_text, CHARS)), label="trace"
    )
    path = tmp_path_factory.getbasetemp() / "fuzzed.jsonl"
    path.write_text(text, encoding="utf-8")
    try:
        with bounded(HANG_S):
            plt.close(figure(load_run(path)))
    except MazebotError as error:
        TALLY["refused"] += 1
        first = error.problems[0]  # then, maybe, the error of a file the header names
        named = first.mark.file if first.mark else first.message.split(":")[0]
        assert named == str(path), first
        assert all(p.message.strip() for p in error.problems)
        return
    TALLY["drawn"] += 1
