"""`mazebot trials` across several trees and maze sets: every tree x maze x seed runs, the
rows carry their tree, maze set and path in cells, the summaries are per tree and maze set,
and the outputs (table, JSON, CSV, chart) say so. Small generated mazes (4x4) on the sim."""

from __future__ import annotations

import csv
import json
import shlex
from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from test_trials_faults import trap, trap_tree  # noqa: F401 (the fixture)

from mazebot.cli import EXIT_BAD_INPUT, main
from mazebot.maze_sets import MazeSet, maze_sets
from mazebot.settings import RunSettings
from mazebot.stats import wilson_interval
from mazebot.trial_report import (
    CSV_COLUMNS,
    format_report,
    format_table,
    is_table_1,
    to_csv,
    to_json,
)
from mazebot.trial_stats import Quartiles, group_summaries, summarise
from mazebot.trials import TrialRow, run_trials

ROOT = Path(__file__).resolve().parents[1]
HILL = str(ROOT / "trees" / "hill_climb.yaml")
WALL = str(ROOT / "trees" / "wall_follower.yaml")
PAPER = str(ROOT / "mazes" / "paper.yaml")
SPEC = "generate:4x4,n=2,seed=3"


def row(outcome: str = "escaped", **fields: object) -> TrialRow:
    values: dict = dict(maze="m", trial=1, seed=0, outcome=outcome, reason="", time_s=30.0)
    values |= dict(turns=6, distance_cm=350.0, tree="t.yaml", maze_set="s") | fields
    return TrialRow(**values)


@pytest.fixture(scope="module")
def batch(tmp_path_factory: pytest.TempPathFactory) -> list[TrialRow]:
    """Two trees, a generated set of two mazes and the paper maze, two seeds each."""
    sets = maze_sets([SPEC, PAPER], tmp_path_factory.mktemp("mazes"))
    base = RunSettings(tree=HILL, backend="sim")
    return run_trials(base, sets, n=2, seed=4, jobs=2, progress=False, trees=[HILL, WALL])


def test_every_tree_runs_on_every_maze_of_every_set_with_every_seed(
    batch: list[TrialRow],
) -> None:
    mazes = [(SPEC, "generate:4x4,seed=3"), (SPEC, "generate:4x4,seed=4"), (PAPER, PAPER)]
    assert [(r.tree, r.maze_set, r.maze, r.trial, r.seed) for r in batch] == [
        (tree, maze_set, maze, trial, 4 + trial - 1)
        for tree in (HILL, WALL)
        for maze_set, maze in mazes
        for trial in (1, 2)
    ]
    assert all(r.provenance["tree"] == r.tree for r in batch)


def test_rows_carry_the_path_in_cells_and_its_ratio_to_the_shortest(
    batch: list[TrialRow],
) -> None:
    wins = [r for r in batch if r.succeeded]
    assert wins and all(r.route_cells and r.path_cells for r in batch)
    for r in wins:
        assert r.path_ratio == round(r.path_cells / r.route_cells, 4)  # type: ignore[operator]
        assert r.path_ratio >= 1.0  # no path is shorter than the shortest
    assert all(r.path_ratio is None for r in batch if not r.succeeded)
    assert {r.route_cells for r in batch if r.maze == PAPER} == {11}  # the paper's route


def test_a_generated_mazes_command_regenerates_it_and_replays_the_row(
    batch: list[TrialRow], capsys: pytest.CaptureFixture[str]
) -> None:
    last = batch[-3]  # the wall follower's 2nd trial on the 2nd generated maze
    assert last.maze == "generate:4x4,seed=4" and last.tree == WALL
    argv = shlex.split(last.provenance["command"])
    assert argv[:3] == ["mazebot", "run", WALL] and "generate:4x4,seed=4" in argv
    main([*argv[1:], "--json"])
    outcome = json.loads(capsys.readouterr().out)
    assert outcome["outcome"] == last.outcome and outcome["time_s"] == last.time_s
    assert outcome["details"]["path_cells"] == last.path_cells


def test_the_groups_summarise_each_tree_on_each_maze_set(batch: list[TrialRow]) -> None:
    groups = group_summaries(batch)
    assert [(Path(g.tree).name, g.maze_set, g.mazes, g.n) for g in groups] == [
        (tree, maze_set, mazes, 2 * mazes)
        for tree in ("hill_climb.yaml", "wall_follower.yaml")
        for maze_set, mazes in ((SPEC, 2), (PAPER, 1))
    ]
    for g in groups:
        rows = [r for r in batch if (r.tree, r.maze_set) == (g.tree, g.maze_set)]
        wins = [r for r in rows if r.succeeded]
        assert g.successes == len(wins) and g.interval == wilson_interval(len(wins), len(rows))
        assert g.path_ratio == Quartiles.of(r.path_ratio for r in wins)
        assert sum(g.causes.values()) == len(rows) - len(wins)
    assert len(summarise(batch)) == 6  # per tree and maze, Table 1's


def test_the_report_is_a_line_per_tree_and_maze_set(batch: list[TrialRow]) -> None:
    text = format_report(batch, summarise(batch), group_summaries(batch))
    lines = [line for line in text.splitlines() if line.startswith("| ")]
    assert [cell.strip() for cell in lines[0].split("|")[1:-1]] == [
        "tree",
        "maze set",
        "mazes",
        "success",
        "95 % interval",
        "path cells",
        "path ratio",
        "time",
        "failures",
    ]
    assert len(lines) == 2 + 4  # header, rule, 2 trees x 2 sets
    assert "| wall_follower.yaml | " + SPEC in text
    assert "Trial" not in text  # not 12 per-trial tables


def test_one_tree_on_single_mazes_keeps_table_1() -> None:
    rows = [row(maze="a", maze_set="a"), row(maze="b", maze_set="b", trial=1)]
    assert is_table_1(rows)
    assert format_report(rows, summarise(rows), group_summaries(rows)) == format_table(
        rows, summarise(rows)
    )
    assert not is_table_1([*rows, row(tree="other.yaml")])
    assert not is_table_1([row(maze="a", maze_set="folder")])


def test_json_has_the_groups_and_the_rows_their_new_fields(batch: list[TrialRow]) -> None:
    data = json.loads(to_json(batch, summarise(batch), group_summaries(batch)))
    assert [(g["tree"], g["maze_set"]) for g in data["groups"]] == [
        (t, s) for t in (HILL, WALL) for s in (SPEC, PAPER)
    ]
    first = data["trials"][0]
    assert {"tree", "maze_set", "path_cells", "route_cells", "path_ratio"} <= set(first)
    assert {s["tree"] for s in data["summary"]} == {HILL, WALL}


def test_csv_is_one_line_a_trial_in_the_documented_columns(batch: list[TrialRow]) -> None:
    lines = list(csv.reader(to_csv(batch).splitlines()))
    assert tuple(lines[0]) == CSV_COLUMNS
    assert len(lines) == 1 + len(batch)
    records = list(csv.DictReader(to_csv(batch).splitlines()))
    for record, r in zip(records, batch, strict=True):
        assert (record["tree"], record["maze_set"], record["maze"]) == (r.tree, r.maze_set, r.maze)
        assert record["path_ratio"] == ("" if r.path_ratio is None else str(r.path_ratio))
        assert record["command"] == r.provenance["command"]
    documented = (ROOT / "docs" / "formats.md").read_text(encoding="utf-8")
    assert ", ".join(f"`{c}`" for c in CSV_COLUMNS) in documented


def test_the_command_line_writes_the_csv_and_the_chart(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out_csv, png, svg = tmp_path / "t.csv", tmp_path / "t.png", tmp_path / "t.svg"
    kept = tmp_path / "kept"
    args = ["trials", "hill_climb", "wall_follower", "--maze", "generate:4x4,n=2", "-n", "1"]
    args += ["--no-progress", "--jsonl", "--csv", str(out_csv), "--keep-mazes", str(kept)]
    assert main([*args, "--plot", str(png)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 4 and len(out_csv.read_text().splitlines()) == 1 + 4
    assert png.read_bytes().startswith(b"\x89PNG")
    assert len(list(kept.glob("4x4-*.yaml"))) == 2  # the mazes kept, to load again
    assert main([*args, "--plot", str(svg)]) == 0
    assert b"<svg" in svg.read_bytes()[:500]


def test_a_bad_chart_type_or_too_many_trials_stop_before_any_trial(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("mazebot.trials.run_trials", lambda *a, **k: pytest.fail("ran"))
    args = ["trials", "hill_climb", "--maze", "generate:4x4", "-n", "1", "--no-progress"]
    assert main([*args, "--plot", str(tmp_path / "t.xyz")]) == EXIT_BAD_INPUT
    assert "unknown picture type '.xyz'" in capsys.readouterr().err
    many = ["trials", "hill_climb", "wall_follower", "--maze", "generate:4x4,n=5000", "-n", "11"]
    assert main(many) == EXIT_BAD_INPUT  # counted from the spec, before generating anything
    err = capsys.readouterr().err
    assert "-n 11 on 5000 mazes with 2 trees is 110000 trials; at most 100000 in all" in err


def test_a_trial_without_a_result_names_its_tree_and_maze_and_the_batch_goes_on(
    trap: Path,  # noqa: F811 (the fixture)
    tmp_path: Path,
) -> None:
    broken = trap_tree(trap, at=1, action="raise")
    sets: list[MazeSet | str | None] = list(maze_sets(["generate:4x4,seed=9"], tmp_path))
    rows = run_trials(
        RunSettings(tree=HILL, backend="mock"), sets, n=2, progress=False, trees=[HILL, broken]
    )
    assert len(rows) == 4 and [r.tree for r in rows] == [HILL, HILL, broken, broken]
    (error,) = [r for r in rows if r.faulted]
    assert error.reproduce is not None and shlex.split(error.reproduce)[2] == broken
    assert error.reproduce.endswith(" --seed 1 --backend mock --maze generate:4x4,seed=9")
    assert (error.maze, error.maze_set) == ("generate:4x4,seed=9", "generate:4x4,seed=9")
    text = format_report(rows, summarise(rows), group_summaries(rows))
    assert f"reproduce: {error.reproduce}" in text and "Trials without a result" in text


@given(st.lists(st.floats(0, 100) | st.none(), max_size=30))
def test_quartiles_are_in_order_within_the_values(values: list[float | None]) -> None:
    q = Quartiles.of(values)
    data = [v for v in values if v is not None]
    if not data:
        assert q is None
        return
    assert q is not None and q.n == len(data)
    assert min(data) <= q.q1 <= q.median <= q.q3 <= max(data)


def test_group_causes_count_the_failures_cause_or_outcome() -> None:
    rows = [
        row(),
        row("collision", cause="sensor misread"),
        row("collision", cause="sensor misread"),
        row("loop"),
        replace(row("hung"), reproduce="mazebot run t.yaml --seed 0"),
    ]
    (g,) = group_summaries(rows)
    assert g.causes == {"sensor misread": 2, "hung": 1, "loop": 1}
    assert (g.successes, g.n, g.faults) == (1, 5, 1)


def test_a_csv_that_cannot_be_written_is_exit_3_after_the_table(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["trials", "hill_climb", "--backend", "mock", "--maze", str(tmp_path), "-n", "1"]
    (tmp_path / "a.yaml").write_text((ROOT / "mazes" / "paper.yaml").read_text(), "utf-8")
    out_csv = tmp_path / "no such folder" / "t.csv"
    assert main([*args, "--no-progress", "--csv", str(out_csv)]) == 3
    out, err = capsys.readouterr()
    assert "| hill_climb.yaml | " + str(tmp_path) in out  # the folder is the maze set
    assert (
        err.startswith(f"mazebot: error: {out_csv}: cannot write the CSV") and err.count("\n") == 1
    )


def test_the_chart_has_a_rate_with_its_interval_and_a_box_per_tree_and_maze_set() -> None:
    from mazebot.trial_plot import figure

    rows = [
        row(tree="a.yaml", maze_set="s", path_cells=12, route_cells=10, path_ratio=1.2),
        row("collision", tree="a.yaml", maze_set="s"),
        row("loop", tree="b.yaml", maze_set="s"),  # no success: an empty box
    ]
    groups = group_summaries(rows)
    rates, ratios = figure(rows, groups).axes
    labels = [t.get_text() for t in rates.get_yticklabels()]
    assert labels == ["a.yaml\ns", "b.yaml\ns"]
    dots = [bar.lines[0] for bar in rates.containers]  # each error bar's data point
    assert [(float(d.get_xdata()[0]), float(d.get_ydata()[0])) for d in dots] == [(0.5, 0), (0, 1)]
    spans = [bar.lines[2][0].get_segments()[0] for bar in rates.containers]  # the intervals
    ends = [x for span in spans for x in (span[0][0], span[1][0])]
    assert ends == pytest.approx([x for g in groups for x in g.interval])
    medians = [line for line in ratios.get_lines() if line.get_color() == "C1"]
    assert [float(m.get_xdata()[0]) for m in medians[:1]] == [1.2]
