"""The robot's map in the pictures: `mazebot plot` and `run --plot` draw the final map over
the maze, `plot --map-text` prints it, and a trace without a map plots as it did."""

from __future__ import annotations

import dataclasses
import io
from pathlib import Path

import pytest
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.text import Annotation
from test_trace_maps import WALL_FOLLOWER, mazebot, wall_follower_run

from mazebot.cell_map import STEPS
from mazebot.map_text import map_text
from mazebot.plot import (
    MAP_POSE_COLOUR,
    MAP_VISIT_COLOUR,
    MAP_WALL_COLOUR,
    figure,
    load_run,
    map_wall_segments,
)
from mazebot.trace import load_trace

MAP_LABELS = {"walls seen", "cells entered", "believed pose"}


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Path]:
    """(maze, trace with maps, the same trace with its map lines taken out)."""
    folder = tmp_path_factory.mktemp("plot_maps")
    maze, trace = wall_follower_run(folder)
    bare = folder / "bare.jsonl"
    lines = trace.read_text().splitlines(keepends=True)
    bare.write_text("".join(line for line in lines if not line.startswith('{"map"')))
    return maze, trace, bare


def png(fig: Figure) -> bytes:
    out = io.BytesIO()
    fig.savefig(out, format="png", dpi=fig.dpi)
    return out.getvalue()


def legend_labels(fig: Figure) -> set[str]:
    return {text.get_text() for legend in fig.legends for text in legend.get_texts()}


def test_the_plot_draws_the_final_map(files: tuple[Path, Path, Path]) -> None:
    _, trace, _ = files
    record = load_trace(trace).final_map()
    assert record is not None
    fig = figure(load_run(trace))
    (ax,) = [a for a in fig.axes if a.get_xlabel() == "x (cm)"]
    seen = [
        c
        for c in ax.collections
        if isinstance(c, LineCollection) and to_rgba(MAP_WALL_COLOUR) in map(tuple, c.get_colors())
    ]
    assert len(seen) == 1
    drawn = sorted(tuple(map(tuple, segment)) for segment in seen[0].get_segments())
    expected = sorted(tuple(segment) for segment in map_wall_segments(record))
    assert drawn == expected and len(drawn) == len(record["walls"])
    shaded = [
        c
        for c in ax.collections
        if isinstance(c, PolyCollection)
        and tuple(c.get_facecolor()[0][:3]) == to_rgba(MAP_VISIT_COLOUR)[:3]
    ]
    assert len(shaded) == 1 and len(shaded[0].get_paths()) == len(record["visits"])
    (arrow,) = [t for t in ax.texts if isinstance(t, Annotation) and t.arrow_patch]
    col, row, heading = record["pose"][:3]
    (dx, dy), size = STEPS[heading], record["cell_cm"]
    assert arrow.xy == pytest.approx(((col + 0.5 + 0.3 * dx) * size, (row + 0.5 + 0.3 * dy) * size))
    assert arrow.arrow_patch is not None
    assert to_rgba(arrow.arrow_patch.get_edgecolor()) == to_rgba(MAP_POSE_COLOUR)
    assert legend_labels(fig) >= MAP_LABELS


def test_a_trace_without_its_map_plots_as_before(files: tuple[Path, Path, Path]) -> None:
    _, trace, bare = files
    with_map, without = load_run(trace), load_run(bare)
    assert with_map.map is not None and without.map is None
    plain = figure(without)
    assert not MAP_LABELS & legend_labels(plain)
    assert png(plain) == png(figure(dataclasses.replace(with_map, map=None)))  # the map alone
    assert png(figure(with_map)) != png(plain)


def test_mazebot_plot_and_run_plot_draw_the_map(
    files: tuple[Path, Path, Path], tmp_path: Path
) -> None:
    maze, trace, bare = files
    drawn, plain, ran = tmp_path / "map.png", tmp_path / "plain.png", tmp_path / "ran.png"
    assert mazebot("plot", str(trace), "-o", str(drawn))[0] == 0
    assert mazebot("plot", str(bare), "-o", str(plain))[0] == 0
    code, out = mazebot("run", str(WALL_FOLLOWER), "--maze", str(maze), "--plot", str(ran))
    assert code == 0, out
    assert drawn.read_bytes() != plain.read_bytes()
    assert ran.read_bytes() == drawn.read_bytes()  # the same run, the same picture


def test_map_text_prints_the_last_map_and_draws_nothing(
    files: tuple[Path, Path, Path],
) -> None:
    _, trace, _ = files
    record = load_trace(trace).final_map()
    assert record is not None
    code, out = mazebot("plot", str(trace), "--map-text")
    assert code == 0 and out == map_text(record) + "\n"
    assert out.count("\n") == 2 * 5 + 1 and "^" in out  # 5 rows, the robot facing north
    assert not trace.with_suffix(".png").exists()


def test_map_text_with_an_output_draws_that_too(
    files: tuple[Path, Path, Path], tmp_path: Path
) -> None:
    _, trace, _ = files
    out = tmp_path / "also.png"
    code, printed = mazebot("plot", str(trace), "--map-text", "-o", str(out))
    assert code == 0 and printed.startswith("o---o") and out.stat().st_size > 0


def test_map_text_of_a_trace_without_a_map_is_an_error(
    files: tuple[Path, Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    _, _, bare = files
    from mazebot.cli import main

    assert main(["plot", str(bare), "--map-text"]) == 2
    err = capsys.readouterr().err
    assert f"{bare}: the trace has no map" in err and "Traceback" not in err
