"""The wheel stands alone: only `mazebot` at the top of site-packages, the examples inside it,
and the paper's run from an empty directory by the shipped tree's name."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOT_SOURCE = shutil.ignore_patterns(
    ".git", ".venv", "build", "*.egg-info", "__pycache__", ".*_cache", ".hypothesis", "mutants"
)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wheel built by pip from a copy of the checkout (so no build/ lands in it)."""
    work = tmp_path_factory.mktemp("wheel")
    source = work / "source"
    shutil.copytree(ROOT, source, ignore=NOT_SOURCE)
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(work), str(source)],
        check=True,
        capture_output=True,
    )
    (built,) = work.glob("mazebot-*.whl")
    return built


@pytest.fixture(scope="module")
def installed(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh virtual environment with the wheel installed; its `bin` folder.

    The dependencies come from this test run's environment through a path entry, which adds
    its folder to sys.path without running its .pth files: the checkout's editable import
    hook is not installed there, so `mazebot` can only come from the wheel.
    """
    venv = tmp_path_factory.mktemp("venv")
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    bin_dir = venv / "bin"
    site = subprocess.run(
        [str(bin_dir / "python"), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    (Path(site) / "borrowed_dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n")
    subprocess.run(
        [
            str(bin_dir / "python"),
            "-m",
            "pip",
            "install",
            "-q",
            "--no-deps",
            "--no-index",
            str(wheel),
        ],
        check=True,
        capture_output=True,
    )
    return bin_dir


def run_in(cwd: Path, *argv: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    return subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def test_the_wheel_puts_only_mazebot_at_the_top_of_site_packages(wheel: Path) -> None:
    names = zipfile.ZipFile(wheel).namelist()
    assert {name.split("/")[0] for name in names} == {"mazebot", "mazebot-0.1.0.dist-info"}
    for shipped in (
        "mazebot/behaviours/motion.py",
        "mazebot/backends/sim/referee.py",
        "mazebot/backends/ev3/brick_server.py",
        "mazebot/examples/trees/hill_climb.yaml",
        "mazebot/examples/mazes/paper.yaml",
        "mazebot/examples/mazes/micromouse/classic/alljapan-001-1980.txt",
        "mazebot/examples/robots/ev3_paper.yaml",
        "mazebot/examples/scenarios/paper.yaml",
    ):
        assert shipped in names


def test_the_installed_wheel_runs_the_paper_by_name_from_an_empty_directory(
    installed: Path, tmp_path: Path
) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    done = run_in(empty, str(installed / "mazebot"), "run", "hill_climb", "--json")
    assert done.returncode == 0, done.stderr
    outcome = json.loads(done.stdout)
    assert (outcome["outcome"], outcome["turns"]) == ("escaped", 6)
    assert list(empty.iterdir()) == []  # nothing written beside the user's files


def test_the_installed_wheel_copies_its_examples_out_to_edit(
    installed: Path, tmp_path: Path
) -> None:
    done = run_in(tmp_path, str(installed / "mazebot"), "examples", "mine")
    assert done.returncode == 0, done.stderr
    copied = {p.relative_to(tmp_path / "mine").as_posix() for p in (tmp_path / "mine").rglob("*.*")}
    assert {"trees/hill_climb.yaml", "mazes/paper.yaml", "robots/ev3_paper.yaml"} <= copied
    assert "scenarios/paper.yaml" in copied
    edited = tmp_path / "mine" / "trees" / "hill_climb.yaml"
    edited.write_text(edited.read_text().replace("stop_cm: 10", "stop_cm: 12"))
    again = run_in(tmp_path, str(installed / "mazebot"), "examples", "mine")
    assert again.returncode == 0 and "stop_cm: 12" in edited.read_text()  # edits are kept
    checked = run_in(tmp_path, str(installed / "mazebot"), "validate", "mine/trees/hill_climb.yaml")
    assert checked.returncode == 0, checked.stderr


def test_the_engine_finds_no_top_level_behaviours_or_backends(installed: Path) -> None:
    probe = "import importlib.util as u; print(u.find_spec('behaviours'), u.find_spec('backends'))"
    done = run_in(installed, str(installed / "python"), "-c", probe)
    assert done.stdout.split() == ["None", "None"], done.stderr
