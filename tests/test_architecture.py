"""The layers of DESIGN.md, read from the source: arrows point down, and no import circles."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {
    "mazebot": ROOT / "mazebot",
    "behaviours": ROOT / "behaviours",
    "backends": ROOT / "backends",
}


def module_name(path: Path) -> str:
    """The installed name: behaviours/motion.py is mazebot.behaviours.motion."""
    top = path.relative_to(ROOT).parts[0]
    parts = [*path.relative_to(ROOT).with_suffix("").parts]
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts if top == "mazebot" else ["mazebot", *parts])


def project_imports() -> dict[str, set[str]]:
    """Every project module and the project modules it imports, anywhere in its body."""
    files = [f for package in PACKAGES.values() for f in package.rglob("*.py")]
    modules = {module_name(f): f for f in files}
    graph: dict[str, set[str]] = {}
    for name, file in modules.items():
        found: set[str] = set()
        for node in ast.walk(ast.parse(file.read_text(encoding="utf-8"))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                targets = [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
            found |= {t for t in targets if t in modules and t != name}
        graph[name] = found
    return graph


GRAPH = project_imports()


def test_the_graph_covers_every_layer() -> None:
    assert {"mazebot.runner", "mazebot.behaviours.motion", "mazebot.backends.sim.referee"} <= set(
        GRAPH
    )


@pytest.mark.parametrize(
    "module",
    sorted(m for m in GRAPH if not m.startswith(("mazebot.behaviours", "mazebot.backends"))),
)
def test_the_engine_imports_no_behaviour_and_no_backend(module: str) -> None:
    below = {t for t in GRAPH[module] if t.startswith(("mazebot.behaviours", "mazebot.backends"))}
    assert not below, f"{module} imports {below}: the engine finds them through the registry"


def test_behaviours_and_backends_do_not_import_each_other() -> None:
    for module, targets in GRAPH.items():
        for layer, other in (
            ("mazebot.behaviours", "mazebot.backends"),
            ("mazebot.backends", "mazebot.behaviours"),
        ):
            if module.startswith(layer):
                assert not {t for t in targets if t.startswith(other)}, module


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Each import circle once, as the modules along it."""
    found: list[list[str]] = []
    seen: set[frozenset[str]] = set()

    def visit(path: list[str]) -> None:
        for target in sorted(graph[path[-1]]):
            if target == path[0]:
                if frozenset(path) not in seen:
                    seen.add(frozenset(path))
                    found.append(path)
            elif target not in path and target > path[0]:
                visit([*path, target])

    for start in sorted(graph):
        visit([start])
    return found


def test_cycles_finds_a_planted_circle() -> None:
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_module_imports_itself_back() -> None:
    assert cycles(GRAPH) == []
