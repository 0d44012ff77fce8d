"""The output of `mazebot trials`: the Markdown tables of the rows and their summaries (per
maze, as Table 1, or per tree and maze set), and the JSON, JSON Lines and CSV documents
(docs/formats.md). The charts are mazebot.trial_plot's."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from mazebot.errors import MazebotError
from mazebot.outcome import ordinal
from mazebot.stats import Spread
from mazebot.trial_stats import CauseGroup, GroupSummary, MazeSummary, Quartiles
from mazebot.trials import ESCAPED, FAULTS, REACHED_GOAL, TrialRow


def format_table(
    rows: Sequence[TrialRow], summaries: Sequence[MazeSummary], max_rows: int | None = None
) -> str:
    """Per maze, a Markdown table in the shape of the paper's Table 1 (Trial, Result, Time,
    Remarks), the cause table and grid, and the summary below them; `max_rows` cuts each
    per-trial table short."""
    sections = []
    for summary in summaries:
        key = (summary.tree, summary.maze_set, summary.maze)
        trials = [r for r in rows if (r.tree, r.maze_set, r.maze) == key]
        shown = trials if max_rows is None else trials[:max_rows]
        table = [["Trial", "Result", "Time", "Remarks"]]
        table += [[str(r.trial), _result_word(r), _time(r), _remarks(r)] for r in shown]
        if len(shown) < len(trials):
            table.append(["...", "", "", f"{len(trials) - len(shown)} more trials"])
        seeds = sorted(r.seed for r in trials)
        heading = f"### {summary.maze}" + (f" (seeds {seeds[0]} to {seeds[-1]})" if seeds else "")
        parts = [heading, _markdown(table, (True, False, True, False))]
        parts += [format_causes(summary), _summary_text(summary)]
        sections.append("\n\n".join(part for part in parts if part))
    return "\n\n".join(sections) + "\n"


def format_causes(summary: MazeSummary) -> str:
    """The cause table (Trials, Result, Remarks, n) and, when trials failed, the grid of
    causes by route turn; both Markdown."""
    table = [["Trials", "Result", "Remarks", "n"]]
    for group in summary.causes:
        remarks = _group_remarks(group)
        table.append([_trial_list(group.trials), group.result, remarks, str(group.count)])
    parts = ["Why:", _markdown(table, (False, False, False, True))]
    if summary.cause_grid:
        columns = list(next(iter(summary.cause_grid.values())))
        grid = [["cause × route turn", *columns]]  # noqa: RUF001
        grid += [[cause, *map(str, line.values())] for cause, line in summary.cause_grid.items()]
        parts.append(_markdown(grid, (False, *[True] * len(columns))))
    return "\n\n".join(parts)


def _trial_list(trials: list[int], shown: int = 3) -> str:
    """'2, 6, 17', or '2, 6, 17 … (12)' when there are more than `shown` + 1."""
    if len(trials) <= shown + 1:
        return ", ".join(map(str, trials))
    return ", ".join(map(str, trials[:shown])) + f" … ({len(trials)})"


def _group_remarks(group: CauseGroup) -> str:
    if group.result == "success":
        return "-"
    if group.result in FAULTS:
        return "no result"
    return _failed_at(group.turn, group.cause)


def _failed_at(turn: int | None, cause: str | None) -> str:
    """'failed at 2nd turn (sensor misread)', 'failed at 2nd turn', 'failed (loop)'."""
    where = f"failed at {ordinal(turn)} turn" if turn is not None else "failed"
    return f"{where} ({cause})" if cause else where


def _result_word(row: TrialRow) -> str:
    return "success" if row.succeeded else row.outcome


def _time(row: TrialRow) -> str:
    return f"{row.time_s:.1f} s" if row.succeeded else "-"


def _remarks(row: TrialRow) -> str:
    """'-' for a success; for a failure with a cause, as the paper's: 'failed at 2nd turn
    (incomplete turn)'; else the reason, led by the turn it failed at (a trial without a
    result: the reason and the command that reproduces it)."""
    if row.succeeded:
        return "-"
    if row.reproduce is not None:
        return f"{row.reason}; reproduce: {row.reproduce}"
    if row.cause:
        return _failed_at(row.failed_at_turn, row.cause)
    if row.failed_at_turn is None or f"{ordinal(row.failed_at_turn)} turn" in row.reason:
        return row.reason
    return f"failed at {ordinal(row.failed_at_turn)} turn: {row.reason}"


def _markdown(table: list[list[str]], right: tuple[bool, ...]) -> str:
    """A Markdown table; the columns `right` is true for aligned to the right."""
    cells = [[c.replace("|", "\\|") for c in line] for line in table]
    widths = [max(3, *(len(line[k]) for line in cells)) for k in range(len(cells[0]))]

    def line(values: list[str]) -> str:
        padded = (
            v.rjust(w) if r else v.ljust(w) for v, w, r in zip(values, widths, right, strict=True)
        )
        return "| " + " | ".join(padded) + " |"

    rule = line(["-" * (w - 1) + ":" if r else "-" * w for w, r in zip(widths, right, strict=True)])
    return "\n".join([line(cells[0]), rule, *map(line, cells[1:])])


def _success_words(s: MazeSummary) -> tuple[str, str]:
    """('escaped', 'escape time'), ('reached the goal', 'time to the goal'), or for a mix
    ('succeeded', 'time to success')."""
    if set(s.outcomes) == {REACHED_GOAL}:
        return "reached the goal", "time to the goal"
    if set(s.outcomes) <= {ESCAPED}:
        return "escaped", "escape time"
    return "succeeded", "time to success"


def _summary_text(s: MazeSummary) -> str:
    low, high = s.interval
    failures = ", ".join(f"{name} {count}" for name, count in s.failures.items()) or "none"
    word, time_word = _success_words(s)
    kinds = ""
    if word == "succeeded":
        kinds = " (" + ", ".join(f"{name} {count}" for name, count in s.outcomes.items()) + ")"
    return "\n".join(
        [
            f"- {word}: {s.successes} of {s.n}{kinds} ({s.success_rate:.0%}; "
            f"95% Wilson interval {low:.1%} to {high:.1%})",
            f"- {time_word}: {_spread(s.time_s, 's')}",
            f"- turns: {_spread(s.turns, '', whole=True)}",
            f"- path length: {_spread(s.distance_cm, 'cm')}",
            f"- failures: {failures}",
        ]
    )


def _spread(spread: Spread | None, unit: str, whole: bool = False) -> str:
    """'37.2 ± 1.3 s (min 35.0 s, max 39.9 s)', over the successes."""
    if spread is None:
        return "- (no successes)"
    unit = f" {unit}" if unit else ""
    sd = f" ± {spread.sd:.1f}" if spread.sd is not None else ""
    extreme = "{:.0f}" if whole else "{:.1f}"
    low, high = extreme.format(spread.min), extreme.format(spread.max)
    return f"{spread.mean:.1f}{sd}{unit} (min {low}{unit}, max {high}{unit})"


# -- JSON


def _summary_dict(s: MazeSummary) -> dict[str, Any]:
    data = asdict(s)
    data["causes"] = [asdict(g) | {"count": g.count} for g in s.causes]
    return data


def to_json(
    rows: Sequence[TrialRow],
    summaries: Sequence[MazeSummary],
    groups: Sequence[GroupSummary] = (),
) -> str:
    """{"trials": [every row], "summary": [one object per tree and maze], "groups": [one
    per tree and maze set]} (docs/formats.md)."""
    data = {
        "trials": [asdict(r) for r in rows],
        "summary": [_summary_dict(s) for s in summaries],
        "groups": [asdict(g) for g in groups],
    }
    return json.dumps(data, indent=2)


def flat_row(row: TrialRow) -> dict[str, Any]:
    """A row with its objects spread into dotted keys: misreads.front, provenance.seed,
    provenance.params.stop_cm, ... (one column each in a data frame)."""
    flat: dict[str, Any] = {}

    def spread(prefix: str, value: Any) -> None:
        if not isinstance(value, dict):
            flat[prefix] = value
            return
        for key, inner in value.items():  # an empty one leaves no column
            spread(f"{prefix}.{key}", inner)

    for key, value in asdict(row).items():
        spread(key, value)
    return flat


def to_jsonl(rows: Sequence[TrialRow]) -> str:
    """One JSON object a line, one line a trial: its `flat_row` (docs/formats.md)."""
    return "".join(json.dumps(flat_row(r)) + "\n" for r in rows)


def rows_from_json(text: str) -> list[TrialRow]:
    """The rows of a `to_json` document (summarise them again for the summaries)."""
    return [TrialRow(**row) for row in json.loads(text)["trials"]]


# -- CSV

CSV_COLUMNS = (
    "tree",
    "maze_set",
    "maze",
    "trial",
    "seed",
    "outcome",
    "succeeded",
    "reason",
    "time_s",
    "turns",
    "distance_cm",
    "path_cells",
    "route_cells",
    "path_ratio",
    "failed_at_turn",
    "cause",
    "cause_detail",
    "slipped_turns",
    "route_turns",
    "reproduce",
    "command",
    "speed_run_cells",
    "speed_run_ratio",
)
"""The columns of `--csv`, in this order (docs/formats.md): new ones only ever at the end."""


def to_csv(rows: Sequence[TrialRow]) -> str:
    """One CSV line a trial under a header of CSV_COLUMNS; an empty cell for null."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for row in rows:
        values = asdict(row) | {
            "succeeded": row.succeeded,
            "command": row.provenance.get("command"),
        }
        writer.writerow(["" if values[c] is None else values[c] for c in CSV_COLUMNS])
    return out.getvalue()


def write_csv(path: str, rows: Sequence[TrialRow]) -> None:
    """Write `to_csv` to `path`; MazebotError when it cannot be written."""
    try:
        Path(path).write_text(to_csv(rows), encoding="utf-8")
    except OSError as exc:
        raise MazebotError(f"{path}: cannot write the CSV: {exc.strerror or exc}") from None


# -- per tree and maze set


def is_table_1(rows: Sequence[TrialRow]) -> bool:
    """Whether the rows are one tree's, each maze set a single maze file: Table 1 serves."""
    return len({r.tree for r in rows}) <= 1 and all(r.maze_set in ("", r.maze) for r in rows)


def format_report(
    rows: Sequence[TrialRow],
    summaries: Sequence[MazeSummary],
    groups: Sequence[GroupSummary],
    max_rows: int | None = None,
) -> str:
    """The terminal report: Table 1 per maze for one tree on single mazes (format_table),
    else the table per tree and maze set and the trials without a result."""
    if is_table_1(rows):
        return format_table(rows, summaries, max_rows)
    parts = [format_groups(groups)]
    faults = [r for r in rows if r.faulted]
    if faults:
        lines = [f"- {r.outcome}: {r.reason}; reproduce: {r.reproduce}" for r in faults]
        parts.append("Trials without a result:\n\n" + "\n".join(lines[:max_rows]))
    return "\n\n".join(parts) + "\n"


def format_groups(groups: Sequence[GroupSummary]) -> str:
    """A Markdown table, one line per tree and maze set; a speed-run ratio column after the
    path ratio only when some group had a speed run (flood fill)."""
    speed_run = any(g.speed_run_ratio is not None for g in groups)
    head = ["tree", "maze set", "mazes", "success", "95 % interval", "path cells", "path ratio"]
    table = [[*head, *(["speed-run ratio"] if speed_run else []), "time", "failures"]]
    for g in groups:
        low, high = g.interval
        failures = ", ".join(f"{cause} {count}" for cause, count in g.causes.items()) or "-"
        ratios = [_quartiles(g.path_ratio, "{:.2f}")]
        if speed_run:
            ratios.append(_quartiles(g.speed_run_ratio, "{:.2f}"))
        table.append(
            [
                Path(g.tree).name,
                g.maze_set,
                str(g.mazes),
                f"{g.successes} of {g.n} ({g.success_rate:.0%})",
                f"{low:.1%} to {high:.1%}",
                _quartiles(g.path_cells, "{:.0f}"),
                *ratios,
                "-" if g.time_s is None else f"{g.time_s.median:.1f} s",
                failures,
            ]
        )
    right = (False, False, *[True] * (len(table[0]) - 3), False)
    return _markdown(table, right)


def _quartiles(q: Quartiles | None, number: str) -> str:
    """'1.12 (1.00 to 1.40)': the median and, in brackets, the quartiles."""
    if q is None:
        return "-"
    return f"{number.format(q.median)} ({number.format(q.q1)} to {number.format(q.q3)})"
