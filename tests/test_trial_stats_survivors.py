"""The statistics of `mazebot trials` (mazebot/trial_stats.py) where mutation run mut20
found its tests silent, from rows made by hand. docs/testing.md lists the mutants each
test kills."""

from __future__ import annotations

from mazebot.trial_stats import CauseGroup, cause_grid, cause_groups
from mazebot.trials import TrialRow


def row(outcome: str = "escaped", **fields: object) -> TrialRow:
    values: dict = dict(maze="m", trial=1, seed=0, outcome=outcome, reason="", time_s=30.0)
    values |= dict(turns=6, distance_cm=350.0, tree="t.yaml", maze_set="s") | fields
    return TrialRow(**values)


def test_a_trial_without_a_result_has_no_route_turn_whatever_its_row_says() -> None:
    """An error is no failure at a route turn: its cause group and its grid column are the
    unturned ones even when its row (made by hand, or read back from an edited JSON) names
    a turn, as the cause grid already counts it."""
    rows = [row("error", failed_at_turn=2), row("error", trial=2)]
    assert cause_groups(rows) == [CauseGroup("error", None, None, [1, 2])]
    assert cause_grid(rows) == {"error": {"1": 0, "2": 0, "-": 2, "all": 2}}


def test_the_cause_table_is_the_successes_then_the_most_frequent_failures() -> None:
    """The successes' group comes first even when fewer and later; then the failures by
    count, most first, a tie to the group with the earlier trial."""
    outcomes = ["loop", "stuck", "stuck", "escaped", "collision", "collision"]
    rows = [row(outcome, trial=trial) for trial, outcome in enumerate(outcomes, start=1)]
    groups = cause_groups(rows)
    assert [(g.result, g.trials) for g in groups] == [
        ("success", [4]),
        ("stuck", [2, 3]),
        ("collision", [5, 6]),
        ("loop", [1]),
    ]


def test_failures_without_a_turn_on_a_route_without_turns_have_no_turn_column() -> None:
    """A batch whose route turns are unknown (another backend) or none (a straight
    corridor), its failures without a turn: the grid is the unturned column and 'all'."""
    rows = [row(route_turns=0), row("hung", trial=2), row("loop", trial=3, route_turns=0)]
    assert cause_grid(rows) == {
        "hung": {"-": 1, "all": 1},
        "loop": {"-": 1, "all": 1},
    }
