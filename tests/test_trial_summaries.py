"""The summaries and reports of `mazebot trials` (mazebot/trial_stats.py, trial_report.py)
from rows made by hand, in-process: the exact text, numbers and documents a batch's rows
give, without running a trial (tests/test_trials.py runs them, in worker processes)."""

# ruff: noqa: RUF001 (the cause grid's header has a multiplication sign)
from __future__ import annotations

import csv
import io
import json
from dataclasses import asdict, replace
from pathlib import Path

import pytest

from mazebot.errors import MazebotError
from mazebot.stats import wilson_interval
from mazebot.trial_report import (
    CSV_COLUMNS,
    flat_row,
    format_report,
    format_table,
    is_table_1,
    rows_from_json,
    to_csv,
    to_json,
    to_jsonl,
    write_csv,
)
from mazebot.trial_stats import Quartiles, cause_grid, group_summaries, summarise
from mazebot.trials import TrialRow


def row(outcome: str = "escaped", **fields: object) -> TrialRow:
    values: dict = dict(maze="m", trial=1, seed=0, outcome=outcome, reason="", time_s=30.0)
    values |= dict(turns=6, distance_cm=350.0, tree="t.yaml", maze_set="s") | fields
    return TrialRow(**values)


A, B = "trees/a.yaml", "trees/b.yaml"
MISREAD, SLIP = "sensor misread", "incomplete turn"
HUNG = "mazebot run t.yaml --seed 16"
TWO_TREES = [
    row(tree=A, maze_set="set", maze="m1", path_cells=12, route_cells=10, path_ratio=1.2),
    row(
        tree=A,
        maze_set="set",
        maze="m1",
        trial=2,
        seed=1,
        time_s=40.0,
        path_cells=10,
        route_cells=10,
        path_ratio=1.0,
    ),
    row("collision", tree=A, maze_set="set", maze="m2", cause="sensor misread"),
    row("error", tree=B, maze_set="set", maze="m1", reason="boom", reproduce="mazebot run b"),
    row("hung", tree=B, maze_set="set", maze="m2", reason="no tick", reproduce="mazebot run c"),
]
"""Two trees on one maze set of two mazes: a's two escapes and a collision, b's two trials
without a result."""

GROUPS = """\
| tree   | maze set | mazes |      success |  95 % interval |    path cells |          path ratio |   time | failures         |
| ------ | -------- | ----: | -----------: | -------------: | ------------: | ------------------: | -----: | ---------------- |
| a.yaml | set      |     2 | 2 of 3 (67%) | 20.8% to 93.9% | 11 (10 to 12) | 1.10 (1.05 to 1.15) | 35.0 s | sensor misread 1 |
| b.yaml | set      |     2 |  0 of 2 (0%) |  0.0% to 65.8% |             - |                   - |      - | error 1, hung 1  |
"""


def report(rows: list[TrialRow], max_rows: int | None = None) -> str:
    return format_report(rows, summarise(rows), group_summaries(rows), max_rows)


def test_the_report_of_two_trees_is_their_groups_and_the_trials_without_a_result() -> None:
    assert report(TWO_TREES) == (
        GROUPS + "\nTrials without a result:\n\n"
        "- error: boom; reproduce: mazebot run b\n"
        "- hung: no tick; reproduce: mazebot run c\n"
    )
    # max_rows cuts the list of trials without a result short
    assert report(TWO_TREES, max_rows=1) == (
        GROUPS + "\nTrials without a result:\n\n- error: boom; reproduce: mazebot run b\n"
    )
    assert report(TWO_TREES[:3]) == "\n".join(GROUPS.splitlines()[:3]) + "\n"
    escapes = report(TWO_TREES[:2]).splitlines()[-1]
    assert [cell.strip() for cell in escapes.split("|")[1:-1]][-2:] == ["35.0 s", "-"]


def test_one_tree_on_single_mazes_is_table_1_cut_at_max_rows() -> None:
    """A maze set of "" (rows from before maze sets) or the maze itself is a single maze."""
    rows = [row(maze="m", maze_set="", trial=k, seed=k) for k in (1, 2, 3)]
    assert is_table_1(rows) and is_table_1([*rows, row(maze="n", maze_set="n")])
    text = report(rows, max_rows=2)
    assert text == format_table(rows, summarise(rows), 2)
    assert (
        "|     2 | success | 30.0 s | -             |\n|   ... |         |        | 1 more trials |\n"
        in text
    )


MIXED = [
    row(maze="m", trial=1, seed=10, time_s=36.0, turns=6, distance_cm=340.0),
    row("collision", maze="m", trial=2, seed=11, cause=MISREAD, failed_at_turn=2, route_turns=3),
    row("reached_goal", maze="m", trial=3, seed=12, time_s=38.5, turns=7, distance_cm=360.0),
    row("loop", maze="m", trial=4, seed=13, reason="a loop: cells 3|4 again"),
    row("stuck", maze="m", trial=5, seed=14, failed_at_turn=3, reason="stuck at a wall"),
    row("stuck", maze="m", trial=6, seed=15, failed_at_turn=1, reason="stuck at the 1st turn"),
    row(
        "hung",
        maze="m",
        trial=7,
        seed=16,
        reason="no tick for 5 s",
        reproduce=HUNG,
        failed_at_turn=2,
    ),
    *(row(maze="n", trial=k, seed=2 + k, turns=4, distance_cm=200.0) for k in (1, 2, 3, 4)),
    *(
        row("collision", maze="o", trial=k, seed=k, cause=SLIP, failed_at_turn=1)
        for k in range(1, 6)
    ),
]
"""Maze m: an escape, a goal reached, and a failure of each kind (a cause at a route turn, a
loop, stuck between turns and at one, a trial without a result); n: four escapes alike; o:
five failures of one cause at one turn."""

MIXED_TABLE = r"""### m (seeds 10 to 16)

| Trial | Result    |   Time | Remarks                                                  |
| ----: | --------- | -----: | -------------------------------------------------------- |
|     1 | success   | 36.0 s | -                                                        |
|     2 | collision |      - | failed at 2nd turn (sensor misread)                      |
|     3 | success   | 38.5 s | -                                                        |
|     4 | loop      |      - | a loop: cells 3\|4 again                                 |
|     5 | stuck     |      - | failed at 3rd turn: stuck at a wall                      |
|     6 | stuck     |      - | stuck at the 1st turn                                    |
|     7 | hung      |      - | no tick for 5 s; reproduce: mazebot run t.yaml --seed 16 |

Why:

| Trials | Result    | Remarks                             |   n |
| ------ | --------- | ----------------------------------- | --: |
| 1, 3   | success   | -                                   |   2 |
| 2      | collision | failed at 2nd turn (sensor misread) |   1 |
| 4      | loop      | failed                              |   1 |
| 5      | stuck     | failed at 3rd turn                  |   1 |
| 6      | stuck     | failed at 1st turn                  |   1 |
| 7      | hung      | no result                           |   1 |

| cause × route turn |   1 |   2 |   3 |   - | all |
| ------------------ | --: | --: | --: | --: | --: |
| stuck              |   1 |   0 |   1 |   0 |   2 |
| hung               |   0 |   0 |   0 |   1 |   1 |
| loop               |   0 |   0 |   0 |   1 |   1 |
| sensor misread     |   0 |   1 |   0 |   0 |   1 |

- succeeded: 2 of 7 (escaped 1, reached_goal 1) (29%; 95% Wilson interval 8.2% to 64.1%)
- time to success: 37.2 ± 1.8 s (min 36.0 s, max 38.5 s)
- turns: 6.5 ± 0.7 (min 6, max 7)
- path length: 350.0 ± 14.1 cm (min 340.0 cm, max 360.0 cm)
- failures: stuck 2, collision 1, hung 1, loop 1

### n (seeds 3 to 6)

| Trial | Result  |   Time | Remarks |
| ----: | ------- | -----: | ------- |
|     1 | success | 30.0 s | -       |
|     2 | success | 30.0 s | -       |
|     3 | success | 30.0 s | -       |
|     4 | success | 30.0 s | -       |

Why:

| Trials     | Result  | Remarks |   n |
| ---------- | ------- | ------- | --: |
| 1, 2, 3, 4 | success | -       |   4 |

- escaped: 4 of 4 (100%; 95% Wilson interval 51.0% to 100.0%)
- escape time: 30.0 ± 0.0 s (min 30.0 s, max 30.0 s)
- turns: 4.0 ± 0.0 (min 4, max 4)
- path length: 200.0 ± 0.0 cm (min 200.0 cm, max 200.0 cm)
- failures: none

### o (seeds 1 to 5)

| Trial | Result    | Time | Remarks                              |
| ----: | --------- | ---: | ------------------------------------ |
|     1 | collision |    - | failed at 1st turn (incomplete turn) |
|     2 | collision |    - | failed at 1st turn (incomplete turn) |
|     3 | collision |    - | failed at 1st turn (incomplete turn) |
|     4 | collision |    - | failed at 1st turn (incomplete turn) |
|     5 | collision |    - | failed at 1st turn (incomplete turn) |

Why:

| Trials        | Result    | Remarks                              |   n |
| ------------- | --------- | ------------------------------------ | --: |
| 1, 2, 3 … (5) | collision | failed at 1st turn (incomplete turn) |   5 |

| cause × route turn |   1 | all |
| ------------------ | --: | --: |
| incomplete turn    |   5 |   5 |

- escaped: 0 of 5 (0%; 95% Wilson interval 0.0% to 43.4%)
- escape time: - (no successes)
- turns: - (no successes)
- path length: - (no successes)
- failures: collision 5
"""


def test_table_1_of_a_mixed_batch_word_for_word() -> None:
    """Per maze: the trials and their remarks, the cause table (trial lists cut after three
    when there are more than four) and grid, and the summary in the successes' words."""
    assert format_table(MIXED, summarise(MIXED)) == MIXED_TABLE


def test_the_summary_of_a_maze_counts_its_outcomes_most_frequent_first() -> None:
    m, n, o = summarise(MIXED)
    assert (m.maze, m.n, m.successes, m.success_rate) == ("m", 7, 2, 2 / 7)
    assert m.interval == wilson_interval(2, 7)
    assert list(m.failures.items()) == [("stuck", 2), ("collision", 1), ("hung", 1), ("loop", 1)]
    assert list(m.outcomes.items()) == [("escaped", 1), ("reached_goal", 1)]
    assert m.time_s is not None and (m.time_s.n, m.time_s.min, m.time_s.max) == (2, 36.0, 38.5)
    assert (m.tree, m.maze_set) == ("t.yaml", "s")
    assert (n.maze, n.n, n.successes, n.failures, n.cause_grid) == ("n", 4, 4, {}, {})
    assert (o.maze, o.successes, o.time_s, o.turns, o.distance_cm) == ("o", 0, None, None, None)


def test_the_cause_grid_has_a_column_per_route_turn_and_one_for_the_unturned() -> None:
    """Turns 1 to the last failure's or the route's (successes count), '-' only when a
    failure has no turn or no result."""
    rows = [row(route_turns=4), row("collision", trial=2, cause=SLIP, failed_at_turn=1)]
    assert cause_grid(rows) == {SLIP: {"1": 1, "2": 0, "3": 0, "4": 0, "all": 1}}
    rows.append(row("loop", trial=3))
    assert list(cause_grid(rows)["loop"]) == ["1", "2", "3", "4", "-", "all"]
    assert cause_grid(rows)["loop"]["-"] == 1
    assert cause_grid([row(), row(trial=2)]) == {}


def test_the_groups_are_per_tree_and_maze_set_with_quartiles_over_the_successes() -> None:
    rows = [
        row(maze="x", maze_set="", path_cells=10, path_ratio=1.0, speed_run_ratio=1.25),
        row(maze="x", maze_set="", trial=2, path_cells=14, path_ratio=1.4, time_s=50.0),
        row("collision", maze="y", maze_set="", path_cells=99, path_ratio=9.9, cause=SLIP),
        row("error", maze="y", maze_set="", trial=2, reproduce="mazebot run e"),
        row("loop", maze="z", maze_set="set"),
    ]
    x, y, z = group_summaries(rows)
    assert (x.tree, x.maze_set, x.mazes, x.n, x.successes, x.faults) == ("t.yaml", "x", 1, 2, 2, 0)
    assert x.path_cells == Quartiles(2, 11.0, 12.0, 13.0)
    assert x.path_ratio is not None and x.path_ratio.n == 2
    assert [x.path_ratio.q1, x.path_ratio.median, x.path_ratio.q3] == pytest.approx([1.1, 1.2, 1.3])
    assert x.time_s == Quartiles(2, 35.0, 40.0, 45.0)
    assert x.speed_run_ratio == Quartiles(1, 1.25, 1.25, 1.25)  # the one with a speed run
    assert (y.maze_set, y.successes, y.success_rate, y.path_cells, y.faults) == ("y", 0, 0, None, 1)
    assert y.causes == {SLIP: 1, "error": 1} and y.interval == wilson_interval(0, 2)
    assert (z.maze_set, z.mazes, z.causes) == ("set", 1, {"loop": 1})


def test_quartiles_of_one_value_or_none() -> None:
    assert Quartiles.of([None, 3.0, None]) == Quartiles(1, 3.0, 3.0, 3.0)
    assert Quartiles.of([4, 1, 3, 2]) == Quartiles(4, 1.75, 2.5, 3.25)
    assert Quartiles.of([None]) is None and Quartiles.of([]) is None


def test_the_json_document_has_every_row_summary_and_group_and_reads_back() -> None:
    summaries, groups = summarise(MIXED), group_summaries(MIXED)
    text = to_json(MIXED, summaries, groups)
    assert text.startswith('{\n  "trials": [\n    {\n      "maze": "m",')  # indented by 2
    data = json.loads(text)
    assert data["trials"] == [asdict(r) for r in MIXED]
    assert data["groups"] == [json.loads(json.dumps(asdict(g))) for g in groups]
    assert [(g["maze_set"], g["mazes"], g["n"]) for g in data["groups"]] == [("s", 3, 16)]
    assert [s["maze"] for s in data["summary"]] == ["m", "n", "o"]
    assert data["summary"][0]["causes"][1] == {
        "result": "collision",
        "cause": MISREAD,
        "turn": 2,
        "trials": [2],
        "count": 1,
    }
    assert data["summary"][2]["cause_grid"] == {SLIP: {"1": 5, "all": 5}}
    assert rows_from_json(text) == MIXED
    assert summarise(rows_from_json(text)) == summaries
    assert json.loads(to_json(MIXED, summaries))["groups"] == []


def test_a_jsonl_line_is_a_row_with_its_objects_spread_into_dotted_keys() -> None:
    spread = replace(
        row(),
        misreads={"left": 2},
        provenance={"seed": 5, "params": {"stop_cm": 10}, "none": {}},
    )
    flat = flat_row(spread)
    assert flat["misreads.left"] == 2 and flat["provenance.seed"] == 5
    assert flat["provenance.params.stop_cm"] == 10
    assert not {"misreads", "provenance", "provenance.none", "provenance.params"} & set(flat)
    assert flat["maze"] == "m" and flat["failed_at_turn"] is None
    text = to_jsonl([spread, row(trial=2)])
    first, second = text.splitlines()
    assert text.endswith("\n") and json.loads(first) == flat
    assert json.loads(second)["trial"] == 2


def test_the_csv_is_a_line_a_trial_in_its_columns_null_as_an_empty_cell() -> None:
    rows = [replace(row(), provenance={"command": "mazebot run t.yaml"}), MIXED[1]]
    header, escape, collision = list(csv.reader(io.StringIO(to_csv(rows))))
    assert tuple(header) == CSV_COLUMNS
    cells = [dict(zip(CSV_COLUMNS, line, strict=True)) for line in (escape, collision)]
    assert cells[0]["succeeded"] == "True" and cells[1]["succeeded"] == "False"
    assert cells[0]["command"] == "mazebot run t.yaml" and cells[1]["command"] == ""
    assert cells[0]["failed_at_turn"] == "" and cells[1]["failed_at_turn"] == "2"
    assert cells[1]["cause"] == MISREAD and cells[0]["time_s"] == "30.0"
    assert to_csv([]).count("\n") == 1  # the header alone


def test_a_csv_that_cannot_be_written_is_an_error_naming_it(tmp_path: Path) -> None:
    path = tmp_path / "no" / "such" / "folder.csv"
    with pytest.raises(MazebotError) as raised:
        write_csv(str(path), [row()])
    assert str(raised.value) == f"{path}: cannot write the CSV: No such file or directory"
    write_csv(str(tmp_path / "ok.csv"), [row()])
    assert (tmp_path / "ok.csv").read_text(encoding="utf-8") == to_csv([row()])


def test_the_csv_is_utf_8_whatever_the_locale(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A cause's detail has degree signs; an ASCII locale (a text file's encoding when none
    is named) must not change the file or fail to write it."""
    monkeypatch.setattr(io, "text_encoding", lambda encoding, stacklevel=2: encoding or "ascii")
    rows = [replace(row("collision"), cause=SLIP, cause_detail="turned 23° of 90°")]
    path = tmp_path / "trials.csv"
    write_csv(str(path), rows)
    assert path.read_bytes().decode("utf-8") == to_csv(rows)


def test_a_summary_given_without_its_rows_has_a_heading_without_seeds() -> None:
    (summary,) = summarise([row(maze="m")])
    text = format_table([], [summary])
    assert text.startswith("### m\n\n| Trial | Result | Time | Remarks |\n")


def test_a_maze_whose_successes_all_reached_its_goal_says_so() -> None:
    rows = [row("reached_goal"), row("reached_goal", trial=2, time_s=32.0), row("loop", trial=3)]
    summary = format_table(rows, summarise(rows)).split("\n\n")[-1]
    assert summary.splitlines()[:2] == [
        "- reached the goal: 2 of 3 (67%; 95% Wilson interval 20.8% to 93.9%)",
        "- time to the goal: 31.0 ± 1.4 s (min 30.0 s, max 32.0 s)",
    ]


def test_one_success_has_no_spread() -> None:
    rows = [row(), row("loop", trial=2)]
    summary = format_table(rows, summarise(rows)).split("\n\n")[-1]
    assert summary.splitlines()[1:4] == [
        "- escape time: 30.0 s (min 30.0 s, max 30.0 s)",
        "- turns: 6.0 (min 6, max 6)",
        "- path length: 350.0 cm (min 350.0 cm, max 350.0 cm)",
    ]
