"""`mazebot trials`: seeded trials in parallel, their statistics, the table and the JSON."""

from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import sys
import textwrap
import threading
from dataclasses import replace
from pathlib import Path
from typing import IO

import pytest

import mazebot.trials as trials
from mazebot.errors import MazebotError
from mazebot.outcome import Outcome, ordinal
from mazebot.registry import default_registry
from mazebot.settings import RunSettings
from mazebot.stats import Spread, wilson_interval
from mazebot.trial_report import flat_row, format_table, rows_from_json, to_json, to_jsonl
from mazebot.trial_stats import cause_grid, cause_groups, summarise
from mazebot.trials import TrialRow, run_trials

ROOT = Path(__file__).resolve().parents[1]
TREE = str(ROOT / "trees" / "hill_climb.yaml")
PAPER_MAZE = str(ROOT / "mazes" / "paper.yaml")
MOCK = RunSettings(tree=TREE, backend="mock")

# One right turn, then a corridor with no wall ahead: DriveUntil times out (60 s), the tree
# fails while the robot works on its 2nd turn.
NO_WALL = """\
description: One right turn, then a corridor with no wall ahead.
segments:
  - sensors: {front: {start_cm: 60}, left: 12, right: 60}
  - sensors: {front: 255, left: 12, right: 12}
"""


@pytest.fixture
def no_wall(tmp_path: Path) -> RunSettings:
    path = tmp_path / "no_wall.yaml"
    path.write_text(NO_WALL, encoding="utf-8")
    return replace(MOCK, scenario=str(path))


def row(outcome: str = "escaped", **fields: object) -> TrialRow:
    values: dict = dict(maze="m", trial=1, seed=0, outcome=outcome, reason="", time_s=30.0)
    values |= dict(turns=6, distance_cm=350.0, failed_at_turn=None) | fields
    return TrialRow(**values)


# -- running


def test_rows_are_ordered_by_maze_then_trial_and_seeded() -> None:
    mazes = [PAPER_MAZE, str(ROOT / "mazes" / "dead_end.yaml")]  # the mock ignores the maze
    rows = run_trials(MOCK, mazes, n=3, seed=7, progress=False)
    assert [(r.maze, r.trial, r.seed) for r in rows] == [
        (maze, i, 7 + i - 1) for maze in mazes for i in (1, 2, 3)
    ]
    assert {r.outcome for r in rows} == {"escaped"}
    assert all(r.turns == 6 and r.failed_at_turn is None for r in rows)


def test_rows_are_the_same_with_one_worker_or_two(no_wall: RunSettings) -> None:
    seen: list[TrialRow] = []  # each row as it finishes
    one = run_trials(no_wall, [None], n=3, seed=3, jobs=1, progress=False, on_row=seen.append)
    assert seen == one
    seen.clear()
    two = run_trials(no_wall, [None], n=3, seed=3, jobs=2, progress=False, on_row=seen.append)
    assert one == two
    assert sorted(seen, key=lambda r: r.trial) == two
    assert [r.trial for r in two] == [1, 2, 3]
    assert all(r.maze == no_wall.scenario for r in two)  # no maze: the scenario names the rows


def test_sim_trials_depend_on_the_seed_only() -> None:
    assert "sim" in default_registry().backends  # a missing backend fails, never skips
    base = RunSettings(tree=TREE, backend="sim", preset="paper")
    one = run_trials(base, [PAPER_MAZE], n=4, seed=0, jobs=1, progress=False)
    two = run_trials(base, [PAPER_MAZE], n=4, seed=0, jobs=2, progress=False)
    assert one == two
    assert len({(r.time_s, r.distance_cm) for r in one}) > 1  # the seeds make a difference
    later = run_trials(base, [PAPER_MAZE], n=2, seed=2, progress=False)
    assert [replace(r, trial=r.trial + 2) for r in later] == one[2:]  # same seed, same row


def test_bad_tree_is_rejected_once_before_any_trial(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    tree = tmp_path / "bad.yaml"
    tree.write_text("main: T\ntrees:\n  T:\n    DriveUntill: {below_cm: 10}\n", encoding="utf-8")
    started: list[object] = []
    monkeypatch.setattr(trials, "run_pool", lambda *a: started.append(a))
    for jobs in (1, 2):
        with pytest.raises(MazebotError, match="DriveUntil"):
            run_trials(replace(MOCK, tree=str(tree)), [None], n=5, jobs=jobs, progress=False)
    assert started == []


@pytest.mark.parametrize(
    ("mazes", "settings", "message"),
    [
        (["nowhere.yaml"], {}, "no such maze file"),
        ([None], {"scenario": "nowhere.yaml"}, "nowhere.yaml"),
        ([None], {"backend": "mocck"}, "did you mean 'mock'"),
        ([None], {"preset": "papr"}, "did you mean 'paper'"),
    ],
)
def test_bad_inputs_raise_before_any_trial(
    mazes: list[str | None], settings: dict, message: str
) -> None:
    with pytest.raises(MazebotError, match=message):
        run_trials(replace(MOCK, **settings), mazes, n=2, jobs=2, progress=False)


@pytest.mark.parametrize(("n", "jobs"), [(0, 1), (2, -1)])
def test_bad_counts_are_rejected(n: int, jobs: int) -> None:
    with pytest.raises(MazebotError, match=r"at least 1|0 \(one per CPU\)"):
        run_trials(MOCK, [None], n=n, jobs=jobs, progress=False)


# a trial that raises, hangs or loses its worker: test_trials_faults.py


def _read_lines(stream: IO[str], into: queue.Queue[str | None]) -> None:
    """Every line of a child's output as it comes, then None at its end."""
    for line in stream:
        into.put(line.rstrip("\n"))
    into.put(None)


def test_ctrl_c_stops_the_workers_and_keeps_the_finished_rows(tmp_path: Path) -> None:
    script = tmp_path / "many.py"
    script.write_text(
        textwrap.dedent(
            f"""
            from mazebot.settings import RunSettings
            from mazebot.trial_workers import TrialsInterrupted
            from mazebot.trials import run_trials

            def finished(row):
                print("finished", row.trial, flush=True)

            if __name__ == "__main__":
                settings = RunSettings(tree={TREE!r}, backend="mock")
                try:
                    run_trials(settings, [None], n=10000, jobs=2, on_row=finished)
                except TrialsInterrupted as stop:
                    print("kept", len(stop.rows), *sorted({{r.outcome for r in stop.rows}}))
                    raise SystemExit(130)
            """
        ),
        encoding="utf-8",
    )
    err = tmp_path / "stderr.txt"
    with err.open("w", encoding="utf-8") as err_file:
        child = subprocess.Popen(
            [sys.executable, str(script)],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            stderr=err_file,
            text=True,
            start_new_session=True,  # its own process group, as a terminal's Ctrl-C reaches it
        )
    assert child.stdout is not None
    lines: queue.Queue[str | None] = queue.Queue()
    threading.Thread(target=_read_lines, args=(child.stdout, lines), daemon=True).start()
    try:
        # Ctrl-C once the first row has finished, however long the workers took to start;
        # the bounds only keep a broken child from hanging the tests.
        first = lines.get(timeout=300)
        assert first is not None and first.startswith("finished "), err.read_text()
        os.killpg(child.pid, signal.SIGINT)
        assert child.wait(timeout=300) == 130, err.read_text()
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
            child.wait()
    out = [first]
    while (line := lines.get(timeout=60)) is not None:
        out.append(line)
    *finished, last = out
    assert finished and all(line.startswith("finished ") for line in finished), out
    kept, count, outcomes = last.split(" ", 2)
    assert kept == "kept" and int(count) >= len(finished), out  # every row reported is kept
    assert outcomes == "escaped"
    assert "Traceback" not in err.read_text()


def test_no_progress_bar_when_stderr_is_not_a_terminal(capfd: pytest.CaptureFixture[str]) -> None:
    run_trials(MOCK, [None], n=1, progress=True)
    assert capfd.readouterr().err == ""


@pytest.mark.parametrize("jobs", [1, 2])
def test_the_progress_bar_counts_the_rows_from_the_workers(
    jobs: int, capfd: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("TTY_COMPATIBLE", "1")  # rich: stderr is a terminal,
    monkeypatch.setenv("TTY_INTERACTIVE", "0")  # which gets the bar once, as it ends
    run_trials(MOCK, [None], n=3, jobs=jobs, progress=True)
    err = capfd.readouterr().err
    assert "trials" in err and "3/3" in err and "3 succeeded" in err


# -- statistics


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [
        (8, 10, 0.4902, 0.9433),
        (5, 10, 0.2366, 0.7634),
        (81, 263, 0.2553, 0.3662),  # Newcombe (1998), Stat. Med. 17, 857, method 3
        (0, 10, 0.0, 0.2775),
        (10, 10, 0.7225, 1.0),
        (1, 1, 0.2065, 1.0),
    ],
)
def test_wilson_interval_known_values(k: int, n: int, low: float, high: float) -> None:
    assert wilson_interval(k, n) == pytest.approx((low, high), abs=5e-5)


def test_wilson_interval_edges() -> None:
    assert wilson_interval(0, 0) == (0.0, 1.0)
    assert wilson_interval(0, 20)[0] == 0.0 and wilson_interval(20, 20)[1] == 1.0
    low, high = wilson_interval(3, 17)
    mirror = wilson_interval(14, 17)
    assert (low, high) == pytest.approx((1 - mirror[1], 1 - mirror[0]))
    with pytest.raises(ValueError):
        wilson_interval(11, 10)


def test_spread() -> None:
    assert Spread.of([]) is None
    assert Spread.of([2.0]) == Spread(1, 2.0, None, 2.0, 2.0)
    spread = Spread.of([35, 37, 39])
    assert spread == Spread(3, 37.0, 2.0, 35.0, 39.0)


def test_summary_counts_failure_reasons_and_spreads_over_escapes() -> None:
    rows = [
        row(time_s=36.0, turns=6, distance_cm=340.0),
        row("collision", trial=2, failed_at_turn=2, time_s=5.0),
        row(time_s=38.0, turns=6, distance_cm=360.0, trial=3),
        row("stuck", trial=4),
        row("collision", trial=5),
        row(maze="other", outcome="error"),
    ]
    first, other = summarise(rows)
    assert (first.maze, first.n, first.successes, first.success_rate) == ("m", 5, 2, 0.4)
    assert first.interval == wilson_interval(2, 5)
    assert first.failures == {"collision": 2, "stuck": 1}
    assert list(first.failures) == ["collision", "stuck"]  # most frequent first
    assert first.time_s is not None and first.time_s.sd == pytest.approx(2**0.5)
    assert (first.time_s.n, first.time_s.mean, first.time_s.min, first.time_s.max) == (
        2,
        37,
        36,
        38,
    )
    assert first.distance_cm is not None and first.distance_cm.mean == 350.0
    assert (other.n, other.successes, other.time_s, other.failures) == (1, 0, None, {"error": 1})


def test_failing_scenario_summary(no_wall: RunSettings) -> None:
    rows = run_trials(no_wall, [None], n=2, progress=False)
    assert {(r.outcome, r.turns, r.failed_at_turn) for r in rows} == {("failed", 1, 2)}
    (summary,) = summarise(rows)
    assert (summary.successes, summary.failures, summary.time_s) == (0, {"failed": 2}, None)


# -- output


def test_ordinal() -> None:
    assert [ordinal(n) for n in (1, 2, 3, 4, 11, 12, 13, 21, 22, 23, 101, 111, 112)] == [
        "1st", "2nd", "3rd", "4th", "11th", "12th", "13th",
        "21st", "22nd", "23rd", "101st", "111th", "112th",
    ]  # fmt: skip


def test_table_in_the_shape_of_the_papers(no_wall: RunSettings) -> None:
    rows = run_trials(no_wall, [None], n=1, progress=False)
    rows += run_trials(MOCK, [PAPER_MAZE], n=2, progress=False)
    text = format_table(rows, summarise(rows))
    lines = text.splitlines()
    assert [c.strip() for c in lines[2].split("|")[1:5]] == ["Trial", "Result", "Time", "Remarks"]
    failed = next(line for line in lines if "| failed " in line)
    assert [c.strip() for c in failed.split("|")[1:4]] == ["1", "failed", "-"]
    assert "failed at 2nd turn: the tree failed at DriveUntil" in failed
    assert "escaped: 0 of 1 (0%; 95% Wilson interval 0.0% to 79.3%)" in text
    assert "failures: failed 1" in text
    success = next(line for line in lines if "| success " in line)
    t = f"{rows[1].time_s:.1f} s"  # the mock's escapes all take the same time
    assert [c.strip() for c in success.split("|")[1:5]] == ["1", "success", t, "-"]
    assert f"escape time: {t[:-2]} ± 0.0 s (min {t}, max {t})" in text
    assert "turns: 6.0 ± 0.0 (min 6, max 6)" in text


def test_table_keeps_the_referees_turn_and_cuts_at_max_rows() -> None:
    rows = [
        row("collision", trial=1, failed_at_turn=4, reason="failed at 4th turn: collision"),
        *(row(trial=i) for i in range(2, 6)),
    ]
    text = format_table(rows, summarise(rows), max_rows=3)
    assert "| failed at 4th turn: collision |" in text.replace("  ", "")
    assert "failed at 4th turn: failed at" not in text
    assert "2 more trials" in text and "|     4 |" not in text


def test_json_round_trip(no_wall: RunSettings) -> None:
    rows = run_trials(no_wall, [None], n=2, progress=False)
    rows += run_trials(MOCK, [PAPER_MAZE], n=2, progress=False)
    summaries = summarise(rows)
    text = to_json(rows, summaries)
    data = json.loads(text)
    assert len(data["trials"]) == 4 and len(data["summary"]) == 2
    assert data["summary"][1]["interval"] == list(wilson_interval(2, 2))
    assert data["summary"][0]["time_s"] is None
    assert rows_from_json(text) == rows
    assert summarise(rows_from_json(text)) == summaries


# -- why they failed


def failure(
    trial: int, cause: str | None, turn: int | None, outcome: str = "collision"
) -> TrialRow:
    return row(outcome, trial=trial, cause=cause, failed_at_turn=turn, route_turns=6, turns=turn)


SLIP, MISREAD = "incomplete turn", "sensor misread"
CAUSED = [
    row(trial=1),
    failure(2, MISREAD, 2),
    failure(3, SLIP, 4),
    row(trial=4),
    *(failure(t, MISREAD, 2) for t in (6, 17, 20, 21, 30)),
    failure(7, None, None, outcome="loop"),
    row("hung", trial=8, reproduce="mazebot run t.yaml --seed 7"),
]


def test_a_row_takes_the_cause_from_the_outcome() -> None:
    details = {"cause": SLIP, "cause_detail": "turned 23° of 90°, slipped", "slipped_turns": 2}
    details |= {"misreads": {"front": 3}, "route_turns": 6, "faults": [{"kind": "slip"}]}
    outcome = Outcome("collision", "failed at 2nd turn: ...", 12.3, 246, 3, 150.0, "referee", 2)
    outcome.details = details
    trial = trials._Trial(RunSettings(tree=TREE, seed=4, preset="paper"), "m", 5, {"stop_cm": 10})
    got = trial.row(outcome)
    assert (got.cause, got.cause_detail, got.failed_at_turn) == (SLIP, details["cause_detail"], 2)
    assert (got.turns, got.slipped_turns, got.misreads, got.route_turns) == (3, 2, {"front": 3}, 6)
    assert got.provenance["seed"] == 4 and got.provenance["params"] == {"stop_cm": 10}
    assert got.provenance["command"] == f"mazebot run {TREE} --seed 4 --preset paper"


def test_a_goal_reached_is_a_success() -> None:
    rows = [row("reached_goal", trial=1), row("reached_goal", trial=2), failure(3, SLIP, 1)]
    (summary,) = summarise(rows)
    assert (summary.successes, summary.failures) == (2, {"collision": 1})
    text = format_table(rows, [summary])
    assert "- reached the goal: 2 of 3" in text and "- time to the goal: 30.0" in text
    assert "|     1 | success " in text and "|     2 | success " in text
    (mixed,) = summarise([*rows, row(trial=4)])
    assert "- succeeded: 3 of 4 (reached_goal 2, escaped 1) (75%" in format_table(rows, [mixed])


def test_remarks_name_the_route_turn_and_the_cause_as_table_1_does() -> None:
    lines = format_table(CAUSED, summarise(CAUSED)).splitlines()
    (second,) = [ln for ln in lines if ln.startswith("|     2 |")]
    assert second.split("|")[4].strip() == "failed at 2nd turn (sensor misread)"
    (third,) = [ln for ln in lines if ln.startswith("|     3 |")]
    assert third.split("|")[4].strip() == "failed at 4th turn (incomplete turn)"


def test_the_cause_table_groups_trials_by_result_cause_and_route_turn() -> None:
    groups = cause_groups(CAUSED)
    assert [(g.result, g.cause, g.turn, g.trials) for g in groups] == [
        ("success", None, None, [1, 4]),
        ("collision", MISREAD, 2, [2, 6, 17, 20, 21, 30]),
        ("collision", SLIP, 4, [3]),
        ("loop", None, None, [7]),
        ("hung", None, None, [8]),
    ]
    text = format_table(CAUSED, summarise(CAUSED))
    cells = [[c.strip() for c in ln.split("|")[1:-1]] for ln in text.splitlines()]
    assert ["Trials", "Result", "Remarks", "n"] in cells
    assert ["1, 4", "success", "-", "2"] in cells
    assert ["2, 6, 17 … (6)", "collision", "failed at 2nd turn (sensor misread)", "6"] in cells
    assert ["3", "collision", "failed at 4th turn (incomplete turn)", "1"] in cells
    assert ["7", "loop", "failed", "1"] in cells and ["8", "hung", "no result", "1"] in cells


def test_the_cause_grid_counts_each_cause_at_each_route_turn() -> None:
    grid = cause_grid(CAUSED)
    columns = ["1", "2", "3", "4", "5", "6", "-", "all"]
    assert list(grid) == [MISREAD, "hung", SLIP, "loop"]  # most failures first
    assert all(list(line) == columns for line in grid.values())
    assert grid[MISREAD] == dict.fromkeys(columns, 0) | {"2": 6, "all": 6}
    assert grid[SLIP]["4"] == 1 and grid["loop"]["-"] == 1 and grid["hung"]["-"] == 1
    text = format_table(CAUSED, summarise(CAUSED))
    cells = [[c.strip() for c in ln.split("|")[1:-1]] for ln in text.splitlines()]
    assert ["cause × route turn", *columns] in cells  # noqa: RUF001
    assert [MISREAD, "0", "6", "0", "0", "0", "0", "0", "6"] in cells
    assert cause_grid([row(), row(trial=2)]) == {}  # nothing failed: no grid


def test_the_summary_carries_the_cause_table_in_json() -> None:
    data = json.loads(to_json(CAUSED, summarise(CAUSED)))
    (summary,) = data["summary"]
    assert summary["causes"][1] == {
        "result": "collision",
        "cause": MISREAD,
        "turn": 2,
        "trials": [2, 6, 17, 20, 21, 30],
        "count": 6,
    }
    assert summary["cause_grid"][SLIP]["4"] == 1


def test_jsonl_is_one_flat_row_a_trial_that_pandas_loads(tmp_path: Path) -> None:
    pandas = pytest.importorskip("pandas")  # in the dev extra
    rows = run_trials(MOCK, [None], n=3, seed=2, progress=False)
    rows.append(replace(failure(4, MISREAD, 2), misreads={"left": 2}, provenance={"seed": 5}))
    path = tmp_path / "trials.jsonl"
    path.write_text(to_jsonl(rows), encoding="utf-8")
    assert [json.loads(line)["trial"] for line in path.read_text().splitlines()] == [1, 2, 3, 4]
    frame = pandas.read_json(path, lines=True)
    assert list(frame["trial"]) == [1, 2, 3, 4] and len(frame) == 4
    assert list(frame["outcome"]) == ["escaped"] * 3 + ["collision"]
    assert list(frame["provenance.seed"]) == [2, 3, 4, 5]
    assert frame["provenance.versions.pymunk"][0] == rows[0].provenance["versions"]["pymunk"]
    assert frame["misreads.left"][3] == 2 and frame["cause"][3] == MISREAD
    assert flat_row(rows[0])["provenance.params.stop_cm"] == 10


def test_json_trials_load_as_a_data_frame() -> None:
    pandas = pytest.importorskip("pandas")
    frame = pandas.DataFrame(json.loads(to_json(CAUSED, summarise(CAUSED)))["trials"])
    assert list(frame["trial"]) == [r.trial for r in CAUSED]
    assert frame["cause"].tolist()[1:3] == [MISREAD, SLIP]


def test_each_mazes_rows_carry_the_parameters_its_maze_filled_in(tmp_path: Path) -> None:
    """A cell tree's maze parameters come from each trial's maze, so its rows (and their
    replay commands' provenance) say that maze's size and goal, not the tree's defaults."""
    small = tmp_path / "small.yaml"
    small.write_text(
        "cell_cm: 30\nstart: {heading: north}\ngoal: exit\nmap: |\n"
        "  o---o   o\n  |       |\n  o   o---o\n  | S     |\n  o---o---o\n",
        encoding="utf-8",
    )
    base = RunSettings(tree=str(ROOT / "trees" / "wall_follower.yaml"), backend="sim")
    rows = run_trials(base, [str(small), PAPER_MAZE], n=1, seed=0, progress=False)
    params = {Path(r.maze).name: r.provenance["params"] for r in rows}
    assert params["small.yaml"]["maze_size"] == "2x2" and params["small.yaml"]["cell_cm"] == 30
    assert params["paper.yaml"]["maze_size"] == "4x8" and params["paper.yaml"]["goal"] == "exit"
    assert all(r.outcome == "escaped" for r in rows)
