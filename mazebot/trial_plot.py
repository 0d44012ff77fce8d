"""The charts of `mazebot trials --plot FILE`: per tree and maze set, the success rate with
its 95% Wilson interval, and box plots of the path ratio (path_cells / route_cells) over the
successes. mazebot.trial_stats computes, this module only draws; matplotlib runs on its Agg
canvas (no pyplot, no global state)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from mazebot.errors import MazebotError
from mazebot.plot import check_picture_type
from mazebot.trial_stats import GroupSummary
from mazebot.trials import TrialRow

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


def plot_trials(rows: Sequence[TrialRow], groups: Sequence[GroupSummary], out: str) -> None:
    """Draw the charts of `groups` (the path ratios from `rows`) to `out`, .png, .svg ..."""
    check_picture_type(out)
    fig = figure(rows, groups)
    try:
        fig.savefig(out, dpi=fig.dpi)
    except OSError as exc:
        raise MazebotError(f"{out}: cannot write the plot: {exc.strerror or exc}") from None


def figure(rows: Sequence[TrialRow], groups: Sequence[GroupSummary]) -> Figure:
    """The two charts side by side, one row of each per tree and maze set, as a Figure."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    height = 1.5 + 0.45 * len(groups)
    fig = Figure(figsize=(11, height), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    rates, ratios = fig.subplots(1, 2, sharey=True)
    labels = [f"{Path(g.tree).name}\n{g.maze_set}" for g in groups]
    _success_rates(rates, groups)
    _path_ratios(ratios, rows, groups)
    rates.set_yticks(range(len(groups)), labels, fontsize=8)
    rates.invert_yaxis()  # the first group on top, as in the table
    fig.suptitle("mazebot trials: per tree and maze set")
    return fig


def _success_rates(ax: Axes, groups: Sequence[GroupSummary]) -> None:
    """Success rate dots with their Wilson interval as bars."""
    rates = [g.success_rate for g in groups]
    low = [g.success_rate - g.interval[0] for g in groups]
    high = [g.interval[1] - g.success_rate for g in groups]
    colours = [f"C{k % 10}" for k in _tree_index(groups)]
    for y, (rate, lo, hi, colour) in enumerate(zip(rates, low, high, colours, strict=True)):
        ax.errorbar(rate, y, xerr=[[lo], [hi]], fmt="o", color=colour, capsize=4)
        ax.annotate(f"{rate:.0%}", (rate, y), xytext=(0, 6), textcoords="offset points")
    ax.set_xlim(-0.02, 1.05)
    ax.set_xlabel("success rate (95 % Wilson interval)")
    ax.grid(axis="x", alpha=0.3)


def _path_ratios(ax: Axes, rows: Sequence[TrialRow], groups: Sequence[GroupSummary]) -> None:
    """A box plot of each group's path ratios over its successes (empty without any)."""
    data = [
        [
            r.path_ratio
            for r in rows
            if (r.tree, r.maze_set or r.maze) == (g.tree, g.maze_set) and r.path_ratio is not None
        ]
        for g in groups
    ]
    positions = list(range(len(groups)))
    ax.boxplot(data, positions=positions, orientation="horizontal", widths=0.5)
    ax.axvline(1.0, color="grey", linestyle=":", linewidth=1)
    ax.set_xlabel("path ratio: cells driven / shortest path, over the successes")
    ax.grid(axis="x", alpha=0.3)


def _tree_index(groups: Sequence[GroupSummary]) -> list[int]:
    """Each group's tree as a number, in order of appearance: one colour per tree."""
    trees = list(dict.fromkeys(g.tree for g in groups))
    return [trees.index(g.tree) for g in groups]
