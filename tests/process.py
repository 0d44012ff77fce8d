"""The command line as a user runs it: `python -m mazebot` in a fresh process."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def mazebot(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """Run `mazebot ARGS` in `cwd`; it must end within a minute."""
    return subprocess.run(
        [sys.executable, "-m", "mazebot", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
