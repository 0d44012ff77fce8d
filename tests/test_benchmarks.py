"""The benchmarks run and judge each target with PASS or MISS; their timings and measured
numbers are not tested (a busy machine would fail them, and the measurements take minutes),
only that they print a verdict beside every target."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize(
    ("script", "args", "targets"),
    [
        (
            "tick_overhead.py",
            ["--ticks", "20", "--rounds", "1"],
            {"yaml/hand (same leaves)": "<= 1.05"},
        ),
        (
            "sim_speed.py",
            ["--rounds", "1"],
            {
                "real-time factor": ">= 300",
                "mazebot/bare": "<= 1.3",
                "16x16 maze real-time factor": ">= 300",
                "16x16 flood fill real-time factor": ">= 300",
            },
        ),
        (  # measurements, not timings: a tiny run of each checks that they work
            "agreement.py",
            ["--generated", "2", "--no-classic", "--size", "6x6", "--braid-pct", "30"],
            {"agreement %": ">= 95"},
        ),
        (  # the emulated brick in real time: a few ticks check that it works
            "ev3_io.py",
            ["--ticks", "10", "--tick-s", "0.02"],
            {"agent round trips/tick": "<= 1"},
        ),
        (
            "exit_mazes.py",
            ["--mazes", "1", "--size", "6x6"],
            {
                "escaped % wall_follower.yaml hand=left": ">= 100",
                "escaped % wall_follower.yaml hand=right": ">= 100",
                "escaped % pledge.yaml (hand=right)": ">= 100",
            },
        ),
    ],
)
def test_a_benchmark_prints_pass_or_miss_beside_each_target(
    script: str, args: list[str], targets: dict[str, str]
) -> None:
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / script), *args],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    verdicts = re.findall(
        r"^(.+?)\s+=\s+[\d.]+\s+target (\S+ \S+)\s+(PASS|MISS)$", done.stdout, re.M
    )
    assert {label.strip(): target for label, target, _ in verdicts} == targets, done.stdout
