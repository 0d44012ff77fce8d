"""The pages against the code: README.md and docs/*.md say what the code does now.

Conventions the pages follow, and this file checks:

- A fenced block whose info string is ```yaml tree is a complete tree file; it must
  validate with the real loader (compile_tree, the paper robot's sensors). Fragments stay
  plain ```yaml. GitHub highlights by the first word, so the marks do not show.
- A word file=NAME in a block's info string (```yaml tree file=first_tree.yaml,
  ```yaml file=bad_climb.yaml) makes the block the file NAME that the pages' commands read.
- A fenced block with lines that start with `$ mazebot` is a transcript: each command is run
  again and its output (stdout, then stderr) must be the lines below it; a line `...`
  stands for any lines, and `$ echo $?` is followed by the exit status.
- A number quoted in prose from a command's output has a row in QUOTES: the page, the
  command as the page shows it (it must be on the page), a regex whose groups are the
  quoted numbers, the commands the test runs, and how to read the same numbers from their
  output. Every command runs once a session, however many rows quote it.

Commands run in a scratch folder that holds the file= blocks, the derived robot profiles
below and links to the checkout's trees/, mazes/, robots/ and scenarios/, so relative paths
on the pages work as they do at the top of a checkout.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import shlex
import statistics
import subprocess
import sys
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from mazebot import cli
from mazebot.cli import EXIT_BAD_INPUT, EXIT_FAULT, EXIT_INTERRUPTED, main
from mazebot.compiler import compile_tree
from mazebot.errors import MazebotError
from mazebot.outcome import ordinal
from mazebot.profile import load_profile

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SENSORS = load_profile(ROOT / "robots" / "ev3_paper.yaml").sensor_names


# -- the pages' fenced blocks


@dataclass(frozen=True)
class Block:
    page: str  # relative to the checkout
    line: int  # of the block's first line of content
    info: tuple[str, ...]
    text: str

    def __str__(self) -> str:
        return f"{self.page}:{self.line}"

    @property
    def is_tree(self) -> bool:
        return self.info[:1] == ("yaml",) and "tree" in self.info[1:]

    @property
    def file(self) -> str | None:
        return next((w[5:] for w in self.info[1:] if w.startswith("file=")), None)


_FENCE = re.compile(r"^(\s*)(```+|~~~+)\s*(.*)$")


def blocks(path: Path) -> list[Block]:
    """The fenced blocks of a Markdown page, dedented by their fence's indent."""
    found = []
    lines = path.read_text(encoding="utf-8").splitlines()
    i = 0
    while i < len(lines):
        opening = _FENCE.match(lines[i])
        if not opening:
            i += 1
            continue
        indent, fence, info = opening.groups()
        body = []
        i += 1
        start = i + 1
        while i < len(lines) and not (
            lines[i].strip().startswith(fence) and not lines[i].strip().strip(fence[0])
        ):
            body.append(lines[i][len(indent) :] if lines[i].startswith(indent) else lines[i])
            i += 1
        i += 1
        page = str(path.relative_to(ROOT))
        found.append(Block(page, start, tuple(info.split()), "\n".join(body) + "\n"))
    return found


ALL_BLOCKS = [block for page in PAGES for block in blocks(page)]
TREE_BLOCKS = [block for block in ALL_BLOCKS if block.is_tree]
TRANSCRIPTS = [
    b for b in ALL_BLOCKS if any(ln.startswith("$ mazebot") for ln in b.text.split("\n"))
]


def test_the_pages_mark_their_complete_trees() -> None:
    """Without marked blocks the tree check would pass on nothing."""
    assert TREE_BLOCKS, "no ```yaml tree block in README.md or docs/*.md"
    assert any(b.page == "README.md" for b in TREE_BLOCKS), "README.md shows no complete tree"
    names = [b.file for b in ALL_BLOCKS if b.file]
    assert len(names) == len(set(names)), f"two blocks are the same file: {names}"


@pytest.mark.parametrize("block", TREE_BLOCKS, ids=str)
def test_a_tree_block_validates(block: Block, tmp_path: Path) -> None:
    path = tmp_path / (block.file or "tree.yaml")
    path.write_text(block.text, encoding="utf-8")
    try:
        compile_tree(path, sensors=SENSORS)
    except MazebotError as error:
        where = re.compile(rf"^{re.escape(str(path))}:(\d+):(\d+)")
        problems = [
            where.sub(lambda m: f"{block.page}:{block.line + int(m[1]) - 1}:{m[2]}", str(problem))
            for problem in error.problems
        ]
        pytest.fail(f"{block}: a ```yaml tree block does not validate:\n" + "\n".join(problems))


def test_the_running_example_is_the_shipped_paper_tree() -> None:
    (example,) = [b for b in TREE_BLOCKS if b.text.startswith("description: The paper's")]
    assert example.text in (ROOT / "trees" / "hill_climb.yaml").read_text(encoding="utf-8"), (
        f"{example}: the running example is no longer trees/hill_climb.yaml"
    )


# -- running the pages' commands


@dataclass
class Result:
    code: int
    out: str
    err: str
    trace: list[dict[str, Any]] = field(default_factory=list)  # the ticks, if --trace
    trace_file: Path | None = None  # a copy of the trace, kept for this command
    gif: tuple[int, int] | None = None  # (frames, bytes), if --gif

    @property
    def json(self) -> Any:
        return json.loads(self.out)

    @property
    def lines(self) -> list[str]:
        return [line.rstrip() for line in (self.out + self.err).splitlines()]


def _profile_copy(*edits: tuple[str, str]) -> str:
    """robots/ev3_paper.yaml with each (old, new) replaced; each old must be there once."""
    text = (ROOT / "robots" / "ev3_paper.yaml").read_text(encoding="utf-8")
    for old, new in edits:
        assert text.count(old) == 1, f"robots/ev3_paper.yaml no longer has {old!r} once"
        text = text.replace(old, new)
    return text


# Robot profiles the pages describe as copies of the paper's with a number changed.
DERIVED_FILES: dict[str, Callable[[], str]] = {
    "bumper.yaml": lambda: _profile_copy(
        ("front_cm: 7.5 ", "front_cm: 8.0 "),
        ("front: {port: in1, x_cm: 4.0,", "front: {port: in1, x_cm: 8.0,"),
    ),
    "slips_only.yaml": lambda: _profile_copy(
        ("misread_probability: 0.07", "misread_probability: 0")
    ),
    "misreads_only.yaml": lambda: _profile_copy(
        ("turn_slip_probability: 0.055", "turn_slip_probability: 0")
    ),
}


@pytest.fixture(scope="module")
def scratch(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("docs")
    for kind in ("trees", "mazes", "robots", "scenarios"):
        (folder / kind).symlink_to(ROOT / kind, target_is_directory=True)
    for block in ALL_BLOCKS:
        if block.file:
            (folder / block.file).write_text(block.text, encoding="utf-8")
    for name, make in DERIVED_FILES.items():
        (folder / name).write_text(make(), encoding="utf-8")
    return folder


@contextlib.contextmanager
def _cwd(folder: Path) -> Iterator[None]:
    before = Path.cwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(before)


_RESULTS: dict[str, Result] = {}


def run(command: str, folder: Path) -> Result:
    """Run a command of the pages once (in-process for mazebot, else a subprocess)."""
    if command in _RESULTS:
        return _RESULTS[command]
    argv = shlex.split(command)
    if argv[0] == "python":
        done = subprocess.run(
            [sys.executable, *argv[1:]], cwd=ROOT, capture_output=True, text=True, timeout=300
        )
        result = Result(done.returncode, done.stdout, done.stderr)
    else:
        assert argv[0] == "mazebot", command
        out, err = io.StringIO(), io.StringIO()
        with _cwd(folder), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv[1:])
        result = Result(code, out.getvalue(), err.getvalue())
        if "--trace" in argv:
            trace = folder / argv[argv.index("--trace") + 1]
            result.trace_file = folder / f"trace{len(_RESULTS)}.jsonl"
            result.trace_file.write_bytes(trace.read_bytes())
            lines = [json.loads(line) for line in trace.read_text().splitlines()]
            result.trace = [line for line in lines[1:] if "t" in line]
        if "--gif" in argv:
            from PIL import Image

            gif = folder / argv[argv.index("--gif") + 1]
            with Image.open(gif) as image:
                result.gif = (image.n_frames, gif.stat().st_size)
    _RESULTS[command] = result
    return result


# -- transcripts


def _match(expected: list[str], actual: list[str]) -> str | None:
    """None when `actual` is `expected`, where a line '...' stands for any lines."""
    i, skipping = 0, False
    for line in expected:
        if line.strip() == "...":
            skipping = True
            continue
        if skipping:
            while i < len(actual) and actual[i] != line:
                i += 1
        if i >= len(actual) or actual[i] != line:
            got = repr(actual[i]) if i < len(actual) else "the end of the output"
            return f"expected {line!r}, got {got}"
        i, skipping = i + 1, False
    if not skipping and i < len(actual):
        return f"unexpected {actual[i]!r} after the lines shown"
    return None


def _steps(block: Block) -> list[tuple[str, list[str]]]:
    steps: list[tuple[str, list[str]]] = []
    for line in block.text.rstrip("\n").split("\n"):
        if line.startswith("$ "):
            steps.append((line[2:], []))
        elif steps:
            steps[-1][1].append(line.rstrip())
    return steps


def test_there_are_transcripts() -> None:
    assert len(TRANSCRIPTS) >= 4, [str(b) for b in TRANSCRIPTS]


@pytest.mark.parametrize("block", TRANSCRIPTS, ids=str)
def test_a_transcript_is_what_the_command_prints(block: Block, scratch: Path) -> None:
    last: Result | None = None
    for command, expected in _steps(block):
        if command == "echo $?":
            assert last is not None, f"{block}: echo $? before any command"
            assert expected == [str(last.code)], f"{block}: exit status {last.code}"
            continue
        last = run(command, scratch)
        problem = _match(expected, last.lines)
        assert problem is None, f"{block}: `{command}`: {problem}"


# -- numbers quoted in prose


@dataclass(frozen=True)
class Quote:
    page: str
    shown: str  # the command as the page shows it; whitespace does not matter
    pattern: str  # over the page with its whitespace collapsed; the groups are the quote
    actual: Callable[..., tuple[Any, ...]]  # the same from the runs' results
    runs: tuple[str, ...] = ()  # what the test runs; default: `shown`
    raw: bool = False  # match the page as written, not with its whitespace collapsed

    def __str__(self) -> str:
        return f"{self.page}: {self.pattern[:50]}"


def f1(x: float) -> str:
    return f"{x:.1f}"


def f2(x: float) -> str:
    return f"{x:.2f}"


def g(x: float) -> str:
    return f"{x:g}"


def turn_starts(ticks: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The tick where each Turn node starts."""
    return [
        t for i, t in enumerate(ticks) if t["active"] == "Turn" and ticks[i - 1]["active"] != "Turn"
    ]


def turn_directions(ticks: list[dict[str, Any]]) -> str:
    """R or L for each turn: a right turn drives the left wheel forward."""
    return ", ".join("R" if t["command"][0] > t["command"][1] else "L" for t in turn_starts(ticks))


def port_default(nodes: list[dict[str, Any]], node: str, port: str) -> float:
    (entry,) = [n for n in nodes if n["name"] == node]
    return next(p["default"] for p in entry["ports"] if p["name"] == port)


def first_table(lines: list[str], start: str = "|") -> str:
    """The first Markdown table of the output whose first line starts with `start`."""
    first = next(i for i, line in enumerate(lines) if line.startswith(start))
    end = next((i for i in range(first, len(lines)) if not lines[i].startswith("|")), len(lines))
    return "\n".join(lines[first:end])


def remarks_of(outcome: dict[str, Any]) -> str:
    """The trials table's Remarks of a run's --json outcome: 'failed at 2nd turn (cause)'."""
    return f"failed at {ordinal(outcome['failed_at_turn'])} turn ({outcome['details']['cause']})"


def cause_trials(result: Result, cause: str, turn: int) -> list[int]:
    """The trials of a collision's cause table row in a trials --json."""
    (summary,) = result.json["summary"]
    (group,) = [
        g
        for g in summary["causes"]
        if (g["result"], g["cause"], g["turn"]) == ("collision", cause, turn)
    ]
    return list(group["trials"])


def listed(numbers: list[int], last: str = " and ") -> str:
    """'6, 15 and 22' as the pages write a list of trials ('6, 15, 22' with last=', ')."""
    words = [str(n) for n in numbers]
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + last + words[-1]


def counterparts(misread: list[int], slipped: list[int]) -> tuple[str, ...]:
    """The trials of the paper's two failures, and the seeds of the second's."""
    return listed(misread), listed(slipped), listed([t - 1 for t in slipped], ", ")


def times(result: Result) -> list[str]:
    """The distinct times of a trials --json, shortest first, to 0.01 s."""
    return sorted({f2(t["time_s"]) for t in trials(result)}, key=float)


def count_at(result: Result, time: str) -> str:
    """How many trials of a trials --json took `time` (to 0.01 s)."""
    return str(sum(f2(t["time_s"]) == time for t in trials(result)))


def slipped_trials(result: Result) -> int:
    return sum(t["slipped_turns"] > 0 for t in trials(result))


def failures(result: Result) -> str:
    return str(len(trials(result)) - len(escapes(result)))


def summary_lines(result: Result) -> tuple[str, ...]:
    return tuple(line for line in result.lines if line.startswith("- "))


def table_rows(text: str) -> tuple[tuple[str, ...], ...]:
    """The cells of a Markdown table's body rows, stripped (widths do not matter)."""
    rows = [line.strip().strip("|").split("|") for line in text.splitlines() if line.strip()]
    body = [tuple(cell.strip() for cell in row) for row in rows[2:]]
    return tuple(body)


def trials(result: Result) -> list[dict[str, Any]]:
    return result.json["trials"]


def escapes(result: Result) -> list[dict[str, Any]]:
    return [t for t in trials(result) if t["outcome"] == "escaped"]


def clean(result: Result) -> list[dict[str, Any]]:
    return [t for t in escapes(result) if t["turns"] == 6]


def wilson_percent(k: int, n: int) -> tuple[str, str]:
    from mazebot.stats import wilson_interval

    low, high = wilson_interval(k, n)
    return f"{100 * low:.0f}", f"{100 * high:.0f}"


def only(values: Any) -> Any:
    distinct = set(values)
    return distinct.pop() if len(distinct) == 1 else f"varies: {sorted(distinct)}"


def ordinal_histogram(rows: list[dict[str, Any]]) -> str:
    """'2nd 7, 3rd 4, ...': how many failures the referee put at each turn."""
    counts = Counter(t["failed_at_turn"] for t in rows if t["outcome"] != "escaped")

    def nth(n: int) -> str:
        suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
        return f"{n}{suffix}"

    return ", ".join(f"{nth(n)} {counts[n]}" for n in sorted(counts))


PAPER_100 = "mazebot trials trees/hill_climb.yaml -n 100 --preset paper --seed 0 --jobs 2"
DEFAULT_20 = "mazebot trials trees/hill_climb.yaml -n 20 --jobs 2"
DEAD_END_20 = "mazebot trials trees/hill_climb.yaml --maze mazes/dead_end.yaml -n 20"
BACKTRACK_20 = (
    "mazebot trials trees/hill_climb_backtrack.yaml --maze mazes/paper.yaml mazes/dead_end.yaml"
    " mazes/t_junction.yaml -n 20"
)
BUMPER_FAILURE = "failed at 2nd turn: drift into a wall, then collision"
DEAD_END_FAILURE = "failed at 1st turn: incomplete turn (turned 12° of 90°, blocked)"
ABLATIONS = ("ultrasonic.misread_probability=0", "motor.turn_slip_probability=0")
"""--model: slips only, misreads only."""
SLIPS_ONLY = f"{PAPER_100} --model {ABLATIONS[0]}"
MAIN_RUN = "mazebot run trees/hill_climb.yaml --json"
MAIN_TRACE = "mazebot run trees/hill_climb.yaml --trace run.jsonl --json"
BUMPER_TRACE = "mazebot run trees/hill_climb.yaml --robot bumper.yaml --trace run.jsonl --json"
DEAD_END_TRACE = (
    "mazebot run trees/hill_climb.yaml --maze mazes/dead_end.yaml --trace run.jsonl --json"
)
SWEEP_CM = 9.6  # the paper robot's corners from the axle midpoint, turning in place
WALL_FACE_CM = 0.75  # half the paper maze's wall thickness


def outcome_of(*fields: str) -> Callable[[Result], tuple[str, ...]]:
    """Fields of a run's --json outcome, as the pages write them (time to 0.01 s)."""

    def read(result: Result) -> tuple[str, ...]:
        data = result.json
        return tuple(
            f2(data[k]) if k == "time_s" else f1(data[k]) if k == "distance_cm" else str(data[k])
            for k in fields
        )

    return read


def summary_cells(result: Result, maze: str) -> tuple[str, ...]:
    """One maze of a trials --json as a row of results.md's dead-end table."""
    (s,) = [s for s in result.json["summary"] if s["maze"] == maze]
    cells = [str(s["successes"]), str(s["n"]), *wilson_percent(s["successes"], s["n"])]
    if s["successes"]:
        t, turns, d = s["time_s"], s["turns"], s["distance_cm"]
        cells += [f1(t["mean"]), f1(t["sd"]), g(round(turns["mean"], 1)), f1(d["mean"])]
    return tuple(cells)


QUOTES = [
    # README.md
    Quote(
        "README.md",
        "mazebot run trees/hill_climb.yaml --plot paper_run.png",
        r"The main job escapes after (\d+) turns in ([\d.]+) s of simulated time",
        outcome_of("turns", "time_s"),
        runs=(MAIN_RUN,),
    ),
    Quote(
        "README.md",
        "mazebot run first_tree.yaml",
        r"escapes the paper's maze after (\d+) turns in ([\d.]+) s, slower",
        outcome_of("turns", "time_s"),
        runs=("mazebot run first_tree.yaml --json",),
    ),
    Quote(
        "README.md",
        "mazebot nodes",
        r"the nodes' default speeds are ([\d.]+) cm/s and ([\d.]+) deg/s",
        lambda r: (
            g(port_default(r.json, "DriveUntil", "speed_cm_s")),
            g(port_default(r.json, "Turn", "speed_deg_s")),
        ),
        runs=("mazebot nodes --json",),
    ),
    Quote(
        "README.md",
        "mazebot trials trees/hill_climb_robust.yaml -n 200 --preset paper --seed 1 --jobs 2",
        r"it escapes (\d+) of (\d+) runs, where the paper's tree escapes (\d+) of the same (\d+)",
        lambda robust, paper: (
            str(robust.json["summary"][0]["successes"]),
            str(robust.json["summary"][0]["n"]),
            str(paper.json["summary"][0]["successes"]),
            str(paper.json["summary"][0]["n"]),
        ),
        runs=(
            "mazebot trials trees/hill_climb_robust.yaml -n 200 --preset paper --seed 1 --jobs 2 --json",
            "mazebot trials trees/hill_climb.yaml -n 200 --preset paper --seed 1 --jobs 2 --json",
        ),
    ),
    # docs/simulator.md
    Quote(
        "docs/simulator.md",
        "mazebot run trees/hill_climb.yaml --trace run.jsonl",
        r"its axle turns at y = ([\d.]+) cm .{0,160}?, ([\d.]+) cm short of the corner cell's "
        r"centre \(75 cm\), so it drives the next road about ([\d.]+) cm off its centre line and "
        r"reaches the 2nd turn ([\d.]+) cm off it \(the 1st turn leaves it ([\d.]+) degrees askew\)",
        lambda r: (
            f1(turn_starts(r.trace)[0]["pose"][1]),
            f1(75 - turn_starts(r.trace)[0]["pose"][1]),
            f1(75 - turn_starts(r.trace)[0]["pose"][1]),
            f1(75 - turn_starts(r.trace)[1]["pose"][1]),
            f1(abs(turn_starts(r.trace)[1]["pose"][2])),
        ),
        runs=(MAIN_TRACE,),
    ),
    Quote(
        "docs/simulator.md",
        "mazebot run trees/hill_climb.yaml --trace run.jsonl",
        r"reaches the 3rd turn ([\d.]+) degrees askew .{0,160}?at the 6th turn its corner passes "
        r"the wall with ([\d.]+) cm to spare \(the turn's start, y in the trace, minus ([\d.]+) "
        r"cm, minus the wall's face at ([\d.]+) cm\)",
        lambda r: (
            f1(abs(90 - turn_starts(r.trace)[2]["pose"][2])),
            f1(turn_starts(r.trace)[5]["pose"][1] - SWEEP_CM - 180 - WALL_FACE_CM),
            f1(SWEEP_CM),
            f"{180 + WALL_FACE_CM:.2f}",
        ),
        runs=(MAIN_TRACE,),
    ),
    Quote(
        "docs/simulator.md",
        "mazebot run trees/hill_climb.yaml --robot bumper.yaml --trace run.jsonl",
        r"the axle turns ([\d.]+) cm short \(nominally .{0,80}?at the 2nd turn, ([\d.]+) cm off "
        r"the road's centre line",
        lambda r: tuple(f1(75 - t["pose"][1]) for t in turn_starts(r.trace)[:2]),
        runs=(BUMPER_TRACE,),
    ),
    Quote(
        "docs/simulator.md",
        "mazebot trials trees/hill_climb.yaml --robot bumper.yaml -n 10",
        r'has (\d+) of (\d+) seeds "(failed at 2nd turn: drift into a wall, then collision)", '
        r"all but seed 1 at ([\d.]+) to ([\d.]+) s\. Seed 1 gets there later, at ([\d.]+) s "
        r"after (\d+) turns",
        lambda r: (
            str(sum(t["reason"].startswith(BUMPER_FAILURE) for t in trials(r))),
            str(len(trials(r))),
            BUMPER_FAILURE,
            f2(min(t["time_s"] for t in trials(r) if t["seed"] != 1)),
            f2(max(t["time_s"] for t in trials(r) if t["seed"] != 1)),
            f2(next(t["time_s"] for t in trials(r) if t["seed"] == 1)),
            str(next(t["turns"] for t in trials(r) if t["seed"] == 1)),
        ),
        runs=("mazebot trials trees/hill_climb.yaml --robot bumper.yaml -n 10 --json",),
    ),
    Quote(
        "docs/simulator.md",
        "mazebot run trees/hill_climb.yaml",
        r"\(wheels at (\d+) deg/s, (\d+) % of the EV3 large motor's 1050 deg/s: .{0,80}?"
        r"\(wheels at (\d+) deg/s,",
        lambda r: (
            str(round(next(t for t in r.trace if t["active"] == "DriveUntil")["command"][0])),
            str(
                round(
                    100
                    * next(t for t in r.trace if t["active"] == "DriveUntil")["command"][0]
                    / 1050
                )
            ),
            str(round(abs(turn_starts(r.trace)[0]["command"][0]))),
        ),
        runs=(MAIN_TRACE,),
    ),
    Quote(
        "docs/simulator.md",
        "mazebot run trees/hill_climb.yaml",
        r"escapes in ([\d.]+) s with (\d+) turns and ([\d.]+) cm of wheel travel",
        outcome_of("time_s", "turns", "distance_cm"),
        runs=(MAIN_RUN,),
    ),
    Quote(
        "docs/simulator.md",
        "--set speed_cm_s=10",
        r"`--set speed_cm_s=10` and 12, 20 and 30 cm/s give ([\d.]+), ([\d.]+), ([\d.]+) and "
        r"([\d.]+) s",
        lambda *rs: tuple(f2(r.json["time_s"]) for r in rs),
        runs=tuple(
            f"mazebot run trees/hill_climb.yaml --set speed_cm_s={v} --json"
            for v in (10, 12, 20, 30)
        ),
    ),
    Quote(
        "docs/simulator.md",
        DEFAULT_20,
        r"has (\d+) of (\d+) seeds escape with (\d+) turns, in ([\d.]+) or ([\d.]+) s\. .{0,160}?"
        r"in (\d+) of the (\d+) seeds the corner meets the wall there",
        lambda r: (
            str(len(escapes(r))),
            str(len(trials(r))),
            str(only(t["turns"] for t in trials(r))),
            *times(r),
            count_at(r, times(r)[-1]),
            str(len(trials(r))),
        ),
        runs=(DEFAULT_20 + " --json",),
    ),
    Quote(
        "docs/simulator.md",
        "mazebot run trees/hill_climb.yaml --seed 6",
        r'`mazebot run trees/hill_climb.yaml --seed 6` has the fault "([^"]+)" in its details\), '
        r"the robot drives on askew .{0,120}?, ([\d.]+) s later",
        lambda r, main_run: (
            *(f["what"] for f in r.json["details"]["faults"]),
            f"{r.json['time_s'] - main_run.json['time_s']:.1f}",
        ),
        runs=("mazebot run trees/hill_climb.yaml --seed 6 --json", MAIN_RUN),
    ),
    Quote(
        "docs/simulator.md",
        "--model motor.turn_slip_fraction=0.3",
        r"With the slips alone, (\d+) of the 100 seeds slip a turn; .{0,200}?fails (\d+) trials, with "
        r"`turn_slip_fraction=0.6` (\d+), and with the preset's 0.75, (\d+) \(below\)",
        lambda *rs: (str(slipped_trials(rs[-1])), *(failures(r) for r in rs)),
        runs=(
            *(f"{SLIPS_ONLY} --model motor.turn_slip_fraction={f} --json" for f in (0.3, 0.6)),
            f"{SLIPS_ONLY} --json",  # the preset's fraction, as results.md runs it
        ),
    ),
    Quote(
        "docs/simulator.md",
        PAPER_100,
        r"--jobs 2`: (\d+) of (\d+) escape, (\d+) collide and (\d+) loop",
        lambda r: (
            str(len(escapes(r))),
            str(len(trials(r))),
            str(sum(t["outcome"] == "collision" for t in trials(r))),
            str(sum(t["outcome"] == "loop" for t in trials(r))),
        ),
        runs=(PAPER_100 + " --json",),
    ),
    Quote(
        "docs/simulator.md",
        PAPER_100,
        r"slips alone fail (\d+) trials in 100 and misreads alone (\d+)",
        lambda *rs: tuple(str(len(trials(r)) - len(escapes(r))) for r in rs),
        runs=tuple(f"{PAPER_100} --robot {p}.yaml --json" for p in ("slips_only", "misreads_only")),
    ),
    Quote(
        "docs/simulator.md",
        "python benchmarks/sim_speed.py",
        r"the runner's 0.05 s tick, ([\d.]+) s simulated",
        lambda r: tuple(re.findall(r"paper run: \w+, ([\d.]+) s simulated", r.out)),
        runs=("python benchmarks/sim_speed.py --rounds 1",),
    ),
    # docs/mock.md
    Quote(
        "docs/mock.md",
        "mazebot run trees/hill_climb.yaml --backend mock",
        r"turns ([RL](?:, [RL])*) in it and leaves it after (\d+) turns in ([\d.]+) s of mock time",
        lambda r: (turn_directions(r.trace), *outcome_of("turns", "time_s")(r)),
        runs=("mazebot run trees/hill_climb.yaml --backend mock --trace run.jsonl --json",),
    ),
    # docs/mazes.md
    Quote(
        "docs/mazes.md",
        "mazebot run trees/hill_climb.yaml --maze mazes/dead_end.yaml",
        r'--maze mazes/dead_end.yaml` ends "([^"]+)"',
        lambda r: (r.json["reason"].split(" (")[0],),
        runs=("mazebot run trees/hill_climb.yaml --maze mazes/dead_end.yaml --json",),
    ),
    # docs/pictures.md
    Quote(
        "docs/pictures.md",
        "mazebot run trees/hill_climb.yaml --plot run.png",
        r'"(hill_climb.yaml on paper.yaml: escaped in [^"]+)" \(`mazebot run',
        lambda r: (plot_title(r),),
        runs=(MAIN_TRACE,),
    ),
    Quote(
        "docs/pictures.md",
        "--preset paper --seed 1",
        r'"(hill_climb.yaml on paper.yaml: collision [^"]+)" \(the same with',
        lambda r: (plot_title(r),),
        runs=(
            "mazebot run trees/hill_climb.yaml --preset paper --seed 1 --trace run.jsonl --json",
        ),
    ),
    Quote(
        "docs/pictures.md",
        "mazebot run trees/hill_climb.yaml --gif run.gif",
        r"gives (\d+) frames, ([\d.]+) MB",
        lambda r: (str(r.gif[0]), f1(r.gif[1] / 1e6)),
        runs=("mazebot run trees/hill_climb.yaml --gif run.gif --json",),
    ),
    # docs/results.md
    Quote(
        "docs/results.md",
        "mazebot run trees/hill_climb_robust.yaml",
        r'"escaped after (\d+) turns at ([\d.]+) s", ([\d.]+) cm\)',
        outcome_of("turns", "time_s", "distance_cm"),
        runs=("mazebot run trees/hill_climb_robust.yaml --json",),
    ),
    Quote(
        "docs/results.md",
        "mazebot trials trees/hill_climb.yaml -n 10 --preset paper --seed 0",
        r"prints the same first 10 trials:\)\n\n(\|.*?)\n\n",
        lambda r: table_rows(first_table(r.lines)),
        runs=("mazebot trials trees/hill_climb.yaml -n 10 --preset paper --seed 0",),
        raw=True,
    ),
    Quote(
        "docs/results.md",
        "mazebot run trees/hill_climb.yaml --preset paper --seed 1 --plot t2.png",
        r"\| 2 \| collision \| - \| (.*?) \|",
        lambda r: (remarks_of(r.json),),
        runs=("mazebot run trees/hill_climb.yaml --preset paper --seed 1 --json",),
    ),
    Quote(
        "docs/results.md",
        "mazebot run trees/hill_climb.yaml --preset paper --seed",
        r"it had pivoted against and driven along, at ([\d.]+) s\. Trial 3, .{0,160}?and after "
        r"(\d+) turns was blocked",
        lambda *rs: (f1(rs[0].json["time_s"]), str(rs[1].json["turns"])),
        runs=tuple(
            f"mazebot run trees/hill_climb.yaml --preset paper --seed {s} --json" for s in (1, 2)
        ),
    ),
    Quote(
        "docs/results.md",
        "mazebot run trees/hill_climb.yaml --preset paper --seed",
        r"Trial 9, .{0,200}?escaped after (\d+) turns in ([\d.]+) s\.",
        lambda r: (str(r.json["turns"]), f1(r.json["time_s"])),
        runs=("mazebot run trees/hill_climb.yaml --preset paper --seed 8 --json",),
    ),
    Quote(
        "docs/results.md",
        PAPER_100,
        r'its trial 1, "failed at 2nd turn \(sensor misread\)", are trials ([\d, and]+?) here; '
        r'its trial 2, "failed at 4th turn \(incomplete turn\)", are trials ([\d, and]+?) '
        r"\(seeds ([\d, ]+):",
        lambda r: counterparts(
            cause_trials(r, "sensor misread", 2), cause_trials(r, "incomplete turn", 4)
        ),
        runs=(PAPER_100 + " --json",),
    ),
    Quote(
        "docs/results.md",
        PAPER_100,
        r"and as this grid:\n\n```\n(.*?)\n```",
        lambda r: table_rows(first_table(r.lines, "| cause")),
        runs=(PAPER_100,),
        raw=True,
    ),
    Quote(
        "docs/results.md",
        PAPER_100,
        r"(\d+) of the (\d+) runs have one \(a row's `slipped_turns`\)",
        lambda r: (str(sum(t["slipped_turns"] > 0 for t in trials(r))), str(len(trials(r)))),
        runs=(PAPER_100 + " --json",),
    ),
    Quote(
        "docs/results.md",
        "mazebot run trees/hill_climb_backtrack.yaml --maze mazes/dead_end.yaml",
        r"in the table as in the reason: `mazebot run trees/hill_climb_backtrack.yaml --maze "
        r'mazes/dead_end.yaml` "escaped after (\d+) turns"',
        lambda r: tuple(
            n if n == str(r.json["turns"]) else f"{n}, not the {r.json['turns']} turns"
            for n in re.findall(r"after (\d+) turns", r.json["reason"])
        ),
        runs=("mazebot run trees/hill_climb_backtrack.yaml --maze mazes/dead_end.yaml --json",),
    ),
    Quote(
        "docs/results.md",
        "mazebot trials trees/hill_climb.yaml -n 20 --jobs 2",
        r"The default model reproduces the paper's successful trials: (\d+) turns, ([\d.]+) s",
        outcome_of("turns", "time_s"),
        runs=(MAIN_RUN,),
    ),
    Quote(
        "docs/results.md",
        PAPER_100,
        r"as the command sums them up:\n\n```\n(.*?)\n```",
        lambda r: ("\n".join(summary_lines(r)),),
        runs=(PAPER_100,),
        raw=True,
    ),
    Quote(
        "docs/results.md",
        PAPER_100,
        r"the median escape time is ([\d.]+) s; the route turn of a failure's cause "
        r"\(\"failed at Nth turn\"\) has N: "
        r"(.*?)\. (\d+) of the (\d+) escapes are clean: (\d+) turns in ([\d.]+) to ([\d.]+) s "
        r"\(([\d.]+) ± ([\d.]+) s, (\d+) cm\), the paper's \"about 37 s\"\. The other (\d+) met "
        r"a misread or a slip and survived it: (\d+) within 42 s, (\d+) in ([\d.]+) to ([\d.]+) s "
        r"\(up to (\d+) turns\)",
        lambda r: (
            f1(statistics.median(t["time_s"] for t in escapes(r))),
            ordinal_histogram(trials(r)),
            str(len(clean(r))),
            str(len(escapes(r))),
            "6",
            f2(min(t["time_s"] for t in clean(r))),
            f2(max(t["time_s"] for t in clean(r))),
            f2(statistics.mean(t["time_s"] for t in clean(r))),
            f2(statistics.stdev(t["time_s"] for t in clean(r))),
            f"{statistics.mean(t['distance_cm'] for t in clean(r)):.0f}",
            str(len(escapes(r)) - len(clean(r))),
            str(sum(t["time_s"] <= 42 for t in escapes(r) if t["turns"] != 6)),
            str(sum(t["time_s"] > 42 for t in escapes(r) if t["turns"] != 6)),
            g(min(t["time_s"] for t in escapes(r) if t["time_s"] > 42 and t["turns"] != 6)),
            g(max(t["time_s"] for t in escapes(r) if t["turns"] != 6)),
            str(max(t["turns"] for t in escapes(r) if t["turns"] != 6)),
        ),
        runs=(PAPER_100 + " --json",),
    ),
    Quote(
        "docs/results.md",
        "mazebot trials trees/hill_climb.yaml -n 100 --preset paper --seed 0 --model "
        "ultrasonic.misread_probability=0",
        r"\(slips only\) fail (\d+) times in 100, with the slips switched off \(misreads "
        r"only\) (\d+) times",
        lambda *rs: tuple(str(len(trials(r)) - len(escapes(r))) for r in rs),
        runs=tuple(f"{PAPER_100} --model {m} --json" for m in ABLATIONS),
    ),
    Quote(
        "docs/results.md",
        DEFAULT_20,
        r"## The simulator, default model \(no preset\)\n\n```\n.*?\n```\n\n```\n(.*?)\n```",
        lambda r: ("\n".join(summary_lines(r)),),
        runs=(DEFAULT_20,),
        raw=True,
    ),
    Quote(
        "docs/results.md",
        DEFAULT_20,
        r"\(([\d.]+) s in (\d+) seeds, ([\d.]+) s in (\d+), whose 6th turn is blocked",
        lambda r: tuple(x for time in times(r) for x in (time, count_at(r, time))),
        runs=(DEFAULT_20 + " --json",),
    ),
    Quote(
        "docs/results.md",
        DEAD_END_20,
        r"\| hill_climb.yaml \| dead_end.yaml \| (\d+) of (\d+) \((\d+)-(\d+)%\) \| - \|",
        lambda r: summary_cells(r, "mazes/dead_end.yaml"),
        runs=(DEAD_END_20 + " --json",),
    ),
    Quote(
        "docs/results.md",
        DEAD_END_20,
        r'all (\d+) "(failed at 1st turn: incomplete turn \(turned 12° of 90°, blocked\))" at '
        r"([\d.]+) or ([\d.]+) s",
        lambda r: (
            str(sum(t["reason"].startswith(DEAD_END_FAILURE) for t in trials(r))),
            DEAD_END_FAILURE,
            *times(r),
        ),
        runs=(DEAD_END_20 + " --json",),
    ),
    Quote(
        "docs/results.md",
        "mazebot run trees/hill_climb.yaml --maze mazes/dead_end.yaml --trace run.jsonl",
        r"turns there ([\d.]+) cm west of the centre line and ([\d.]+) degrees askew, its side "
        r"([\d.]+) cm from the west wall",
        lambda r: (
            f1(15 - turn_starts(r.trace)[2]["pose"][0]),
            f1(abs(abs(turn_starts(r.trace)[2]["pose"][2]) - 90)),
            f1(turn_starts(r.trace)[2]["pose"][0] - 6 - WALL_FACE_CM),
        ),
        runs=(DEAD_END_TRACE,),
    ),
    *(
        Quote(
            "docs/results.md",
            BACKTRACK_20,
            rf"\| hill_climb_backtrack.yaml \| {maze} \| (\d+) of (\d+) \((\d+)-(\d+)%\) \| "
            r"([\d.]+) ± ([\d.]+) s \| (\d+) \| ([\d.]+) cm \|",
            lambda r, maze=maze: summary_cells(r, f"mazes/{maze}"),
            runs=(BACKTRACK_20 + " --json",),
        )
        for maze in ("paper.yaml", "dead_end.yaml", "t_junction.yaml")
    ),
    Quote(
        "docs/results.md",
        PAPER_100,
        r"the success rate, (\d+)% \((\d+)% to (\d+)%\), is within .{0,200}?the clean escapes "
        r"still take ([\d.]+) s",
        lambda r: (
            str(len(escapes(r))),
            *wilson_percent(len(escapes(r)), len(trials(r))),
            f1(statistics.mean(t["time_s"] for t in clean(r))),
        ),
        runs=(PAPER_100 + " --json",),
    ),
    Quote(
        "docs/results.md",
        PAPER_100,
        r"and (\d+) of the escapes took ([\d.]+) to ([\d.]+) s\. .{0,200}?Counting only clean "
        r"escapes, the success rate is (\d+)% \((\d+)% to (\d+)%\)\. \(2\) The failures the "
        r"referee sees are collisions \(and (\d+) loops\)",
        lambda r: (
            str(sum(t["time_s"] > 42 for t in escapes(r) if t["turns"] != 6)),
            g(min(t["time_s"] for t in escapes(r) if t["time_s"] > 42 and t["turns"] != 6)),
            g(max(t["time_s"] for t in escapes(r))),
            str(len(clean(r))),
            *wilson_percent(len(clean(r)), len(trials(r))),
            str(sum(t["outcome"] == "loop" for t in trials(r))),
        ),
        runs=(PAPER_100 + " --json",),
    ),
]


def plot_title(result: Result) -> str:
    """The title `--plot` draws for the traced run."""
    from mazebot.plot import load_run, summary

    assert result.trace_file is not None
    return summary(load_run(result.trace_file))


def _collapse(text: str) -> str:
    return " ".join(text.split())


def test_every_quote_names_a_page_and_a_command_on_it() -> None:
    for quote in QUOTES:
        text = (ROOT / quote.page).read_text(encoding="utf-8")
        assert _collapse(quote.shown) in _collapse(text), (
            f"{quote}: the page does not show `{quote.shown}`"
        )


@pytest.mark.parametrize("quote", QUOTES, ids=str)
def test_a_quoted_number_is_what_the_command_prints(quote: Quote, scratch: Path) -> None:
    text = (ROOT / quote.page).read_text(encoding="utf-8")
    flags = re.S if quote.raw else 0
    matches = list(re.finditer(quote.pattern, text if quote.raw else _collapse(text), flags))
    assert len(matches) == 1, f"{quote}: the pattern matches {len(matches)} times on the page"
    results = [run(command, scratch) for command in quote.runs or (quote.shown,)]
    for command, result in zip(quote.runs or (quote.shown,), results, strict=True):
        assert result.code in (0, 1), f"`{command}` exited {result.code}: {result.err}"
    quoted = matches[0].groups()
    if quote.raw and len(quoted) == 1 and quoted[0].lstrip().startswith("|"):
        quoted = table_rows(quoted[0])
    assert tuple(quoted) == tuple(quote.actual(*results)), (
        f"{quote.page} is stale: `{quote.shown}` prints otherwise now"
    )


def test_the_merged_wall_count_of_the_contest_maze() -> None:
    """docs/mazes.md quotes Python, not a command: load_maze's counts for one contest maze."""
    from mazebot.maze import load_maze

    page = _collapse((ROOT / "docs" / "mazes.md").read_text(encoding="utf-8"))
    found = re.search(
        r"\(`(mazes/micromouse/[^`]+)`\) has (\d+) unit walls but only (\d+) segments", page
    )
    assert found, "docs/mazes.md no longer quotes the contest maze's wall counts"
    maze = load_maze(ROOT / found[1])
    assert (found[2], found[3]) == (str(maze.unit_wall_count), str(len(maze.walls)))


def test_the_default_runs_time_against_walls() -> None:
    """docs/simulator.md quotes the referee's contact_s, which no command prints."""
    from mazebot.backends.sim import SimRobot

    from mazebot.kinematics import Kinematics
    from mazebot.maze import load_maze
    from mazebot.runner import Runner

    page = _collapse((ROOT / "docs" / "simulator.md").read_text(encoding="utf-8"))
    found = re.search(r"the default run touches walls for ([\d.]+) s in 37 s", page)
    assert found, "docs/simulator.md no longer quotes the default run's contact_s"
    profile = load_profile(ROOT / "robots" / "ev3_paper.yaml")
    robot = SimRobot(profile, load_maze(ROOT / "mazes" / "paper.yaml"))
    tree = compile_tree(ROOT / "trees" / "hill_climb.yaml", sensors=SENSORS)
    outcome = Runner(tree, robot, Kinematics.of(profile)).run()
    assert outcome.reason == "escaped after 6 turns at 37.35 s"  # the run the page describes
    assert found[1] == f2(robot.referee.contact_s)


def test_a_bad_scenario_is_rejected_by_run_as_by_validate(scratch: Path) -> None:
    """docs/mock.md: `mazebot run TREE --backend mock --scenario s.yaml` says the same."""
    page = _collapse((ROOT / "docs" / "mock.md").read_text(encoding="utf-8"))
    assert "`mazebot run TREE --backend mock --scenario s.yaml` says the same" in page
    checked = run("mazebot validate s.yaml", scratch)
    ran = run("mazebot run trees/hill_climb.yaml --backend mock --scenario s.yaml", scratch)
    assert (ran.code, ran.err) == (checked.code, checked.err) and ran.code == EXIT_BAD_INPUT


# -- exit statuses


def test_the_pages_give_the_exit_statuses_the_cli_returns() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme.split("## Exit status", 1)[1].split("\n## ", 1)[0]
    section = _collapse(section)
    assert f"{EXIT_BAD_INPUT} for bad input" in section
    assert f"{EXIT_FAULT} when a fault cut the run short" in section
    for name in dir(cli):  # every status the command returns is on the page
        if name.startswith("EXIT_"):
            assert re.search(rf"\b{getattr(cli, name)}\b", section), f"README.md lacks {name}"
    ev3 = (ROOT / "docs" / "ev3.md").read_text(encoding="utf-8")
    ev3 = _collapse(ev3.split("## Exit status", 1)[1].split("\n## ", 1)[0])
    assert f"{EXIT_BAD_INPUT} bad input, here also a robot whose devices are not" in ev3
    assert f"{EXIT_FAULT} a fault cut the run short: the link lost, or a device gone" in ev3
    assert f"{EXIT_INTERRUPTED} interrupted" in ev3
    language = _collapse((ROOT / "docs" / "tree-language.md").read_text(encoding="utf-8"))
    assert f"{EXIT_FAULT} when a fault cut the run short" in language
    assert f"always exits with status {EXIT_BAD_INPUT}" in language
