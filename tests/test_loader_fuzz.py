"""Whatever a tree file holds, loading it ends in a compiled tree or a MazebotError.

Random YAML documents (shaped like tree files, or not), random mutations of the real
tree files, and random text go to the loader; no other exception may come out, and every
error must say something, at a place inside the file it names.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import pytest
import yaml
from fuzz_text import YAML_CHARS, mutants
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from mazebot.compiler import CompiledTree, compile_tree, parse_overrides
from mazebot.errors import MazebotError
from mazebot.ports import Port
from mazebot.registry import NodeType, default_registry
from mazebot.source import load_text

ROOT = Path(__file__).resolve().parent.parent
TREE_FILES = sorted((ROOT / "trees").glob("*.yaml"))
SENSORS = ("front", "left", "right")

REGISTRY = default_registry()
NODE_NAMES = sorted(REGISTRY.node_types)
PORT_NAMES = sorted({p.name for t in REGISTRY.node_types.values() for p in t.ports})
TREE_NAMES = ["Main", "A", "B", "Lib", "HillClimb", "Stop"]
PARAM_NAMES = ["stop_cm", "turn_deg", "x"]
TOP_KEYS = ["trees", "main", "params", "blackboard", "include", "description", "tress"]
INCLUDES = ["lib.yaml", "doc.yaml", "missing.yaml", "", ".", "sub", "../lib.yaml", "a\0b"]

FUZZ = settings(
    max_examples=200,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A directory with a valid library to include and a subdirectory (not a file)."""
    path = tmp_path_factory.mktemp("fuzz")
    (path / "lib.yaml").write_text("trees:\n  Lib:\n    DriveDistance: {distance_cm: -5}\n")
    (path / "sub").mkdir()
    return path


@pytest.fixture(scope="module")
def trees_copy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of trees/, so that mutants sit beside the files they include."""
    path = tmp_path_factory.mktemp("trees") / "trees"
    shutil.copytree(ROOT / "trees", path)
    return path


def check_loads(path: Path, text: str, **kwargs: Any) -> CompiledTree | None:
    """Compile `path` (which holds `text`): a tree, or a MazebotError that says where."""
    try:
        tree = compile_tree(path, **kwargs)
    except MazebotError as error:
        check_error(error, text, path)
        return None
    assert tree.root is not None
    return tree


def check_error(error: MazebotError, text: str, path: Path | None) -> None:
    assert error.problems, "a MazebotError must carry at least one problem"
    lines = sum(text.count(c) for c in "\n\r\x85\u2028\u2029") + 1  # YAML's line breaks
    for problem in error.problems:
        assert problem.message.strip(), error.problems
        assert str(problem).strip()
        if problem.mark is None:
            continue
        assert problem.mark.line >= 1 and problem.mark.column >= 1, problem
        if path is not None and problem.mark.file == str(path):
            assert problem.mark.line <= lines, (problem, lines)


# -- (a) random YAML documents --

unit_strings = st.builds(
    lambda n, u: f"{n:g} {u}",
    st.floats(-1e6, 1e6, allow_nan=False),
    st.sampled_from(["cm", "mm", "m", "deg", "rad", "s", "ms", "cm/s", "m/s", "deg/s", "km", ""]),
)
references = st.one_of(
    st.sampled_from(PARAM_NAMES).map(lambda n: f"${n}"),
    st.sampled_from(PARAM_NAMES).map(lambda n: f"-${n}"),
    st.sampled_from(["value", "reading", "limit", "9bad"]).map(lambda k: f"{{{k}}}"),
)
names = st.sampled_from([*NODE_NAMES, *PORT_NAMES, *TREE_NAMES, *SENSORS, "child", "children"])
scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**30), 10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    names,
    references,
    unit_strings,
)
keys = st.one_of(
    names, st.sampled_from(["name", "id", "_autoremap", *TOP_KEYS]), st.text(max_size=6)
)
anything = st.recursive(
    scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(keys, inner, max_size=4)),
    max_leaves=25,
)


def node_strategy() -> st.SearchStrategy[Any]:
    """Nodes as a tree file writes them, with mistakes mixed in."""
    port_value = st.one_of(scalars, st.sampled_from(TREE_NAMES), anything)
    ports = st.dictionaries(st.one_of(st.sampled_from(PORT_NAMES), keys), port_value, max_size=4)
    return st.recursive(
        st.one_of(st.sampled_from(NODE_NAMES), st.text(max_size=8)),
        lambda inner: st.one_of(
            st.dictionaries(
                st.sampled_from(NODE_NAMES),
                st.one_of(st.none(), ports, st.lists(inner, max_size=3), inner),
                min_size=1,
                max_size=1,
            ),
            st.builds(
                lambda t, p, c: {t: {**p, "child": c}}, st.sampled_from(NODE_NAMES), ports, inner
            ),
            st.builds(
                lambda t, c: {t: {"children": c}},
                st.sampled_from(NODE_NAMES),
                st.lists(inner, max_size=3),
            ),
            st.builds(
                lambda i, p: {"SubTree": {"id": i, **p}},
                st.one_of(st.sampled_from(TREE_NAMES), references),
                ports,
            ),
        ),
        max_leaves=12,
    )


tree_documents = st.fixed_dictionaries(
    {"trees": st.dictionaries(st.sampled_from(TREE_NAMES), node_strategy(), max_size=3)},
    optional={
        "main": st.one_of(st.sampled_from(TREE_NAMES), scalars),
        "params": st.dictionaries(
            st.sampled_from(PARAM_NAMES), st.one_of(scalars, anything), max_size=3
        ),
        "blackboard": st.dictionaries(st.one_of(names, keys), scalars, max_size=3),
        "include": st.one_of(st.lists(st.sampled_from(INCLUDES), max_size=2), scalars),
        "description": scalars,
        "tress": anything,
    },
)

# Mostly valid trees, built from the registry's declarations, so that the documents get
# past the first checks into parameters, units, subtrees and the blackboard.

UNIT_WORDS = {
    "cm": ["cm", "mm", "m"],
    "cm/s": ["cm/s", "mm/s"],
    "deg": ["deg", "rad"],
    "s": ["s", "ms"],
}
KEY_REFS = st.sampled_from(["{limit}", "{reading}", "{value}"])


def value_for(port: Port) -> st.SearchStrategy[Any]:
    if port.direction == "out":
        return st.one_of(KEY_REFS, st.just({"reading": None}))
    if port.sensor:
        return st.sampled_from([*SENSORS, "frnt", "{reading}"])
    if port.type is bool:
        return st.booleans()
    if port.type is str:
        return st.sampled_from(port.choices or ("x",))
    numbers = st.integers(-3, 300) if port.type is int else st.floats(-500, 500, allow_nan=False)
    words = UNIT_WORDS.get(port.unit, [port.unit or "cm"])
    with_unit = st.builds(lambda n, u: f"{n:g} {u}", numbers, st.sampled_from([*words, "km"]))
    params = st.sampled_from(["$stop_cm", "-$stop_cm", "$turn_deg", "$x", "{limit}", "{reading}"])
    return st.one_of(numbers, with_unit, params)


def ports_for(node_type: NodeType) -> st.SearchStrategy[dict[str, Any]]:
    needed = [p for p in node_type.ports if p.required or p.direction == "out"]
    optional = [p for p in node_type.ports if p not in needed]
    return st.fixed_dictionaries(
        {p.name: value_for(p) for p in needed},
        optional={p.name: value_for(p) for p in optional},
    )


def valid_node(node_type: NodeType, inner: st.SearchStrategy[Any]) -> st.SearchStrategy[Any]:
    name = node_type.name
    if name == "SubTree":
        return st.builds(
            lambda i, r: {name: {"id": i, **r}},
            st.sampled_from(TREE_NAMES[:4]),
            st.dictionaries(st.sampled_from(["reading", "limit"]), KEY_REFS, max_size=2),
        )
    ports = ports_for(node_type)
    if node_type.category == "control":
        children = st.lists(inner, min_size=1, max_size=3)
        return st.one_of(
            st.builds(lambda c: {name: c}, children),
            st.builds(lambda p, c: {name: {**p, "children": c}}, ports, children),
        )
    if node_type.category == "decorator":
        return st.one_of(
            st.builds(lambda c: {name: c}, inner),
            st.builds(lambda p, c: {name: {**p, "child": c}}, ports, inner),
        )
    return st.builds(lambda p: {name: p} if p else name, ports)


LEAF_TYPES = [t for t in REGISTRY.node_types.values() if t.category not in ("control", "decorator")]
plausible_nodes = st.recursive(
    st.one_of(*(valid_node(t, st.nothing()) for t in LEAF_TYPES)),
    lambda inner: st.one_of(
        *(valid_node(t, inner) for t in REGISTRY.node_types.values()),
        anything,  # the odd mistake
    ),
    max_leaves=10,
)
plausible_documents = st.fixed_dictionaries(
    {
        "params": st.fixed_dictionaries(
            {"stop_cm": st.just(10), "turn_deg": st.just("90 deg")},
            optional={"x": scalars},
        ),
        "main": st.just("Main"),
        "trees": st.fixed_dictionaries(
            {"Main": plausible_nodes}, optional={"A": plausible_nodes, "B": plausible_nodes}
        ),
    },
    optional={
        "blackboard": st.fixed_dictionaries({"limit": st.one_of(st.just(12), scalars)}),
        "include": st.lists(st.sampled_from(INCLUDES), max_size=1),
    },
)
overrides = st.dictionaries(st.sampled_from([*PARAM_NAMES, "nope"]), scalars, max_size=2)


@FUZZ
@given(
    doc=st.one_of(plausible_documents, tree_documents, anything),
    set_=overrides,
    with_sensors=st.booleans(),
)
def test_random_yaml_documents(
    workdir: Path, doc: Any, set_: dict[str, Any], with_sensors: bool
) -> None:
    text = yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)
    path = workdir / "doc.yaml"
    path.write_text(text, encoding="utf-8")
    check_loads(path, text, overrides=set_, sensors=SENSORS if with_sensors else None)


def _outcome(workdir: Path, doc: Any) -> str:
    path = workdir / "probe.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    try:
        compile_tree(path, sensors=SENSORS)
    except MazebotError as error:
        return " ".join(p.message for p in error.problems)
    return "compiled"


def test_the_documents_reach_deep_into_the_compiler(workdir: Path) -> None:
    """The generator is no sieve of first-line errors: it makes trees that compile, and
    trees whose mistakes only the later checks (blackboard, subtrees, parameters) find."""
    wanted = {"compiled", "is read before any node writes it", "subtree cycle", "(from $"}
    seen: set[str] = set()

    @settings(
        max_examples=200, phases=[Phase.generate], derandomize=True, database=None, deadline=None
    )
    @given(doc=plausible_documents)
    def collect(doc: Any) -> None:
        outcome = _outcome(workdir, doc)
        seen.update(w for w in wanted if w in outcome)

    collect()
    assert seen == wanted


@FUZZ
@given(assignments=st.lists(st.text(max_size=20), max_size=3))
def test_random_set_assignments(assignments: list[str]) -> None:
    try:
        parse_overrides(assignments)
    except MazebotError as error:
        check_error(error, "", None)


# -- (b) random mutations of the real tree files --


@pytest.mark.parametrize("original", TREE_FILES, ids=lambda p: p.name)
def test_the_real_tree_files_compile(original: Path) -> None:
    """The starting point of the mutations is valid (else the fuzz below tests nothing)."""
    assert compile_tree(original, sensors=SENSORS).root is not None


@pytest.mark.parametrize("original", TREE_FILES, ids=lambda p: p.name)
@settings(FUZZ, max_examples=max(300 // max(len(TREE_FILES), 1), 60))
@given(data=st.data())
def test_mutated_tree_files(trees_copy: Path, original: Path, data: st.DataObject) -> None:
    text = data.draw(mutants(original.read_text(encoding="utf-8")), label="mutant")
    path = trees_copy / f"mutant_{original.name}"
    path.write_text(text, encoding="utf-8")
    check_loads(path, text, sensors=SENSORS)


# -- (c) random raw text --


@FUZZ
@given(text=st.one_of(st.text(), st.text(alphabet=YAML_CHARS, max_size=60)))
def test_random_text(text: str) -> None:
    try:
        load_text(text, "random.yaml")
    except MazebotError as error:
        check_error(error, text, Path("random.yaml"))
