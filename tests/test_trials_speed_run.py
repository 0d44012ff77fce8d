"""`mazebot trials` and flood fill's speed run: a row whose run has `speed_run_cells` (the
sim's last leg from the start to a goal cell) carries it and, for a success, its ratio to the
shortest path; the groups take its quartiles; the terminal table has a `speed-run ratio`
column only when some group has one (else it is the table as before, byte for byte); JSON
and CSV carry both fields, the CSV's at the end. One flood-fill trial in the sim, end to end.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mazebot.maze_sets import maze_sets
from mazebot.outcome import Outcome
from mazebot.settings import RunSettings
from mazebot.trial_report import CSV_COLUMNS, format_groups, rows_from_json, to_csv, to_json
from mazebot.trial_stats import Quartiles, group_summaries, summarise
from mazebot.trials import TrialRow, _Trial, run_trials

ROOT = Path(__file__).resolve().parents[1]
FLOOD_FILL = str(ROOT / "trees" / "flood_fill.yaml")
ROBOT = str(ROOT / "robots" / "ev3_paper.yaml")

HEADER = ["tree", "maze set", "mazes", "success", "95 % interval", "path cells", "path ratio"]


def row(outcome: str = "reached_goal", **fields: object) -> TrialRow:
    values: dict = dict(maze="m", trial=1, seed=0, outcome=outcome, reason="", time_s=30.0)
    values |= dict(turns=6, distance_cm=350.0, tree="t.yaml", maze_set="s") | fields
    return TrialRow(**values)


def trial_row(outcome: str, **details: object) -> TrialRow:
    """The row a trial makes of an outcome with these details."""
    trial = _Trial(RunSettings(tree=FLOOD_FILL, backend="sim"), "m", 1)
    return trial.row(Outcome(outcome, "", 100.0, 2000, 30, 900.0, "referee", None, details))


def header(table: str) -> list[str]:
    return [cell.strip() for cell in table.splitlines()[0].split("|")[1:-1]]


def test_a_rows_speed_run_ratio_is_its_cells_over_the_shortest_paths() -> None:
    won = trial_row("reached_goal", path_cells=90, route_cells=30, speed_run_cells=33)
    assert (won.speed_run_cells, won.speed_run_ratio, won.path_ratio) == (33, 1.1, 3.0)
    plain = trial_row("escaped", path_cells=40, route_cells=30)  # no speed run: none
    assert (plain.speed_run_cells, plain.speed_run_ratio) == (None, None)
    lost = trial_row("false_exit", path_cells=50, route_cells=30, speed_run_cells=30)
    assert (lost.speed_run_cells, lost.speed_run_ratio) == (30, None)  # of a success only


@given(st.lists(st.one_of(st.none(), st.floats(1.0, 3.0)), min_size=1, max_size=8))
def test_a_groups_speed_run_ratio_is_over_its_successes_with_one(ratios) -> None:
    rows = [row(speed_run_ratio=r) for r in ratios] + [row("loop", speed_run_ratio=9.0)]
    (group,) = group_summaries(rows)
    assert group.speed_run_ratio == Quartiles.of(ratios)  # the failure's 9.0 left out


def test_the_table_has_the_speed_run_column_only_when_a_group_has_one() -> None:
    plain = [row(tree="wall.yaml", path_ratio=2.0)]
    before = format_groups(group_summaries(plain))
    assert header(before) == [*HEADER, "time", "failures"]
    runs = [row(tree="flood.yaml", path_ratio=3.0, speed_run_ratio=1.0), *plain]
    table = format_groups(group_summaries(runs))
    assert header(table) == [*HEADER, "speed-run ratio", "time", "failures"]
    flood, wall = table.splitlines()[2:]
    assert flood.split("|")[8].strip() == "1.00 (1.00 to 1.00)"
    assert wall.split("|")[8].strip() == "-"  # a group without a speed run
    assert format_groups(group_summaries(plain)) == before


def test_json_and_csv_carry_the_speed_run_the_csvs_at_the_end() -> None:
    rows = [row(speed_run_cells=26, speed_run_ratio=1.0), row(trial=2)]
    data = json.loads(to_json(rows, summarise(rows), group_summaries(rows)))
    assert [t["speed_run_ratio"] for t in data["trials"]] == [1.0, None]
    assert data["groups"][0]["speed_run_ratio"]["median"] == 1.0
    assert rows_from_json(to_json(rows, summarise(rows))) == rows
    assert CSV_COLUMNS[-2:] == ("speed_run_cells", "speed_run_ratio")
    records = list(csv.DictReader(to_csv(rows).splitlines()))
    assert [(r["speed_run_cells"], r["speed_run_ratio"]) for r in records] == [
        ("26", "1.0"),
        ("", ""),
    ]


@pytest.mark.parametrize("spec", ["generate:6x6,braid=20,goal=centre,seed=3"])
def test_a_flood_fill_trial_reports_its_speed_run_as_the_shortest_path(tmp_path, spec) -> None:
    base = RunSettings(tree=FLOOD_FILL, backend="sim", robot=ROBOT, time_limit_s=2000)
    (trial,) = run_trials(base, maze_sets([spec], tmp_path), n=1, progress=False)
    assert trial.outcome == "reached_goal", trial.reason
    assert trial.speed_run_cells == trial.route_cells and trial.speed_run_ratio == 1.0
    assert trial.path_ratio is not None and trial.path_ratio > 2  # there, back and the run
    assert "speed-run ratio" in format_groups(group_summaries([trial]))
