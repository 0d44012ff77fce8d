"""What a run needs to be run again: its inputs, its numbers and the versions that ran it.

`mazebot run --trace` writes it into the trace's header, and every row of `mazebot trials
--json`/`--jsonl` carries it (docs/formats.md).
"""

from __future__ import annotations

from functools import cache
from importlib import metadata
from typing import Any

from mazebot.settings import RunSettings

PACKAGES = ("mazebot", "py_trees", "pymunk")
"""The distributions whose versions decide a run's numbers."""


@cache
def versions() -> dict[str, str]:
    """{distribution: version} of PACKAGES; 'unknown' for one that is not installed."""
    found = {}
    for name in PACKAGES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = "unknown"
    return found


def provenance(settings: RunSettings, params: dict[str, Any]) -> dict[str, Any]:
    """The inputs of a run: files (paths as given), backend, preset, seed, the tree's
    resolved `params`, the `--set` overrides, the `--model` overrides and the versions."""
    return {
        "tree": settings.tree,
        "maze": settings.maze,
        "cell_cm": settings.cell_cm,
        "robot": settings.robot,
        "scenario": settings.scenario,
        "backend": settings.backend,
        "preset": settings.preset,
        "seed": settings.seed,
        "tick_s": settings.tick_s,
        "time_limit_s": settings.time_limit_s,
        "params": dict(params),
        "overrides": dict(settings.overrides),
        "model": dict(settings.model),
        "versions": versions(),
    }
