"""`mazebot plot TRACE`: a saved trace drawn as a plot and a GIF, and its bad inputs."""

from __future__ import annotations

import argparse
import json
import os
import re
from pathlib import Path

import pytest
from PIL import Image
from test_pictures import FAULTS, PAPER_MAZE, PNG_SIGNATURE, escaped, route_ticks, write_trace

from mazebot.animate import frame_ticks
from mazebot.errors import MazebotError
from mazebot.maze import load_maze
from mazebot.plot_command import add_plot_command, output_path


def parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mazebot")
    sub = parser.add_subparsers(required=True)
    add_plot_command(lambda name, _summary: sub.add_parser(name))
    return parser.parse_args(["plot", *argv])


def plot(*argv: str) -> int:
    args = parse(*argv)
    return int(args.command(args))


@pytest.fixture
def trace(tmp_path: Path) -> Path:
    ticks = route_ticks(load_maze(PAPER_MAZE))
    outcome = {**escaped(ticks), "details": {"faults": FAULTS}}
    return write_trace(tmp_path / "run.jsonl", ticks, outcome)


def test_the_plot_goes_beside_the_trace_by_default(trace: Path) -> None:
    assert plot(str(trace)) == 0
    assert (trace.parent / "run.png").read_bytes()[:8] == PNG_SIGNATURE
    assert not (trace.parent / "run.gif").exists()


def test_output_and_gif_are_where_they_are_asked_for(trace: Path, tmp_path: Path) -> None:
    out, gif = tmp_path / "pic.svg", tmp_path / "anim.gif"
    assert plot(str(trace), "-o", str(out), "--gif", str(gif)) == 0
    assert b"<svg" in out.read_bytes()[:500]
    times = [float(json.loads(line)["t"]) for line in trace.read_text().splitlines()[1:-1]]
    with Image.open(gif) as image:
        assert image.n_frames == len(frame_ticks(times, 0.2))
    assert not (tmp_path / "run.png").exists()


def test_a_trace_without_an_extension_gets_png_added() -> None:
    assert output_path(parse("runs/trial_7")) == Path("runs/trial_7.png")
    assert output_path(parse("a.jsonl", "--output", "b.pdf")) == Path("b.pdf")


def test_a_trace_cut_short_still_plots(tmp_path: Path) -> None:
    trace = write_trace(tmp_path / "cut.jsonl", route_ticks(load_maze(PAPER_MAZE))[:40], None)
    assert plot(str(trace)) == 0
    assert (tmp_path / "cut.png").stat().st_size > 0


def test_a_missing_trace_is_named(tmp_path: Path) -> None:
    with pytest.raises(MazebotError, match=r"nope\.jsonl: no such trace file"):
        plot(str(tmp_path / "nope.jsonl"))


def test_a_line_that_is_not_json_is_named_with_its_line(trace: Path, tmp_path: Path) -> None:
    lines = trace.read_text().splitlines()
    lines[4] = lines[4][:30]  # a tick cut off half way, as by a crash
    trace.write_text("\n".join(lines) + "\n")
    with pytest.raises(
        MazebotError, match=rf"{re.escape(str(trace))}:5:\d+: not a mazebot trace: not JSON"
    ):
        plot(str(trace))
    assert not (tmp_path / "run.png").exists()


def test_a_line_that_is_json_but_no_object_is_named(trace: Path) -> None:
    with trace.open("a") as file:
        file.write("[1, 2]\n")
    count = len(trace.read_text().splitlines())
    with pytest.raises(MazebotError, match=rf":{count}:1: not a mazebot trace: a list"):
        plot(str(trace))


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path: Path) -> None:
    fifo = tmp_path / "run.jsonl"
    os.mkfifo(fifo)
    with pytest.raises(MazebotError, match=r"run\.jsonl: cannot read the trace: it is a FIFO"):
        plot(str(fifo), "-o", str(tmp_path / "x.png"))


def test_a_device_is_refused(tmp_path: Path) -> None:
    if not Path("/dev/zero").exists():
        pytest.skip("no /dev/zero")
    with pytest.raises(MazebotError, match="/dev/zero: cannot read the trace: it is a character"):
        plot("/dev/zero", "-o", str(tmp_path / "x.png"))


def test_a_missing_maze_in_the_header_is_named(tmp_path: Path) -> None:
    ticks = route_ticks(load_maze(PAPER_MAZE))[:40]
    trace = write_trace(tmp_path / "run.jsonl", ticks, None, maze=str(tmp_path / "gone.yaml"))
    with pytest.raises(MazebotError) as caught:
        plot(str(trace))
    assert [str(p) for p in caught.value.problems] == [
        f"{trace}: cannot draw it without the maze its header names",
        f"{tmp_path / 'gone.yaml'}: no such maze file",
    ]


def test_an_unknown_picture_type_is_refused_before_anything_is_drawn(
    trace: Path, tmp_path: Path
) -> None:
    gif = tmp_path / "run.gif"
    with pytest.raises(MazebotError, match=r"unknown picture type '\.jpgg'"):
        plot(str(trace), "-o", str(tmp_path / "run.jpgg"), "--gif", str(gif))
    assert not gif.exists()


def test_a_picture_may_not_overwrite_the_trace(trace: Path) -> None:
    with pytest.raises(MazebotError, match="would overwrite the trace"):
        plot(str(trace), "--gif", str(trace))
    assert trace.read_text().startswith('{"header"')


def test_the_command_factory_of_the_cli_is_used_as_given() -> None:
    made: list[tuple[str, str]] = []
    sub = argparse.ArgumentParser().add_subparsers()

    def command(name: str, summary: str) -> argparse.ArgumentParser:
        made.append((name, summary))
        return sub.add_parser(name)

    parser = add_plot_command(command)
    assert made and made[0][0] == "plot" and "trace" in made[0][1]
    assert {"-o", "--output", "--gif"} <= set(parser._option_string_actions)


def test_mazebot_plot_exits_2_on_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from mazebot.cli import main

    assert main(["plot", str(tmp_path / "nope.jsonl")]) == 2
    assert (
        capsys.readouterr().err
        == f"mazebot: error: {tmp_path / 'nope.jsonl'}: no such trace file\n"
    )


def test_a_trace_is_drawn_at_the_cell_size_it_ran_at(tmp_path: Path) -> None:
    from mazebot.plot import load_run
    from mazebot.session import run
    from mazebot.settings import RunSettings

    trace = tmp_path / "big.jsonl"
    tree = str(Path(__file__).parent.parent / "trees" / "hill_climb.yaml")
    run(RunSettings(tree=tree, cell_cm=40.0, time_limit_s=1.0, trace=str(trace)))
    assert load_run(trace).maze.cell_cm == 40.0
