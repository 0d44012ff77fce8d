"""A malformed tree file is rejected before anything runs, with file:line:column, the
node's path, what was expected and a did-you-mean: one test per class of mistake.

Every expected line:column below is counted by hand from the text the test writes
(lines and columns count from 1; a flow value's column is that of its first character).
"""

from __future__ import annotations

import dataclasses
import textwrap
from pathlib import Path
from typing import Any

import pytest
from process import mazebot

from mazebot import cli
from mazebot.compiler import CompiledTree, compile_tree, parse_overrides
from mazebot.errors import MazebotError
from mazebot.registry import NodeType, Registry, default_registry
from mazebot.source import load_text

ROOT = Path(__file__).resolve().parent.parent
SENSORS = ("front", "left", "right")


def write(tmp_path: Path, text: str, name: str = "bad.yaml") -> Path:
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text).lstrip("\n"), encoding="utf-8")
    return path


def rejected(path: Path, **kwargs: object) -> list[str]:
    """The problems compile_tree reports for a file it must reject, as printed."""
    with pytest.raises(MazebotError) as info:
        compile_tree(path, **kwargs)  # type: ignore[arg-type]
    assert info.value.problems, "a MazebotError must say what is wrong"
    return [str(problem) for problem in info.value.problems]


def only(path: Path, **kwargs: object) -> str:
    """The single problem reported for a file with exactly one mistake."""
    problems = rejected(path, **kwargs)
    assert len(problems) == 1, problems
    return problems[0]


def at(path: Path, line: int, column: int, node: str = "") -> str:
    """The start of a printed problem: file:line:column, then the node path if any."""
    return f"{path}:{line}:{column}: " + (f"{node}: " if node else "")


# -- YAML itself --


def test_yaml_syntax_error(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        trees:
          Main:
            DriveUntil: below_cm: 10
        """,
    )
    # line 3 is "    DriveUntil: below_cm: 10"; the second ':' is character 25
    problem = only(path)
    assert problem.startswith(at(path, 3, 25)), problem
    assert "YAML syntax error" in problem
    assert "mapping values are not allowed here" in problem
    assert problem.endswith("(DriveUntil: {below_cm: 10}) or quote a value that holds ': '")


def test_unclosed_flow_sequence_points_past_the_end(tmp_path: Path) -> None:
    path = write(tmp_path, "trees:\n  Main:\n    Sequence: [Stop, Stop\n")
    problem = only(path)
    assert problem.startswith(at(path, 4, 1)), problem
    assert "YAML syntax error: expected ',' or ']'" in problem


def test_a_character_yaml_does_not_allow(tmp_path: Path) -> None:
    path = write(tmp_path, "trees:\n  Main:\n    Turn: {angle_deg: 9\x0c0}\n")
    # "    Turn: {angle_deg: 9" is 23 characters: the form feed is the 24th
    assert only(path) == f"{path}:3:24: YAML error: character #x000c is not allowed"


@pytest.mark.parametrize(
    "value",
    [
        "!!python/object/apply:os.system ['touch {marker}']",
        "!!python/object/new:builtins.dict [[[Main, Stop]]]",
        "!!python/name:os.system",
        "!!set {Main: null}",
        "!custom {Main: Stop}",
    ],
)
def test_yaml_tags_that_construct_objects_are_refused(tmp_path: Path, value: str) -> None:
    marker = tmp_path / "pwned"
    path = write(tmp_path, f"trees: {value.replace('{marker}', str(marker))}\n")
    problem = only(path)
    assert problem.startswith(at(path, 1, 8)), problem  # where the tag is
    assert "is not supported here" in problem or "bad value" in problem
    assert not marker.exists()


def test_python_tag_in_a_port_value_is_refused(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        trees:
          Main:
            DriveUntil: {below_cm: !!python/object/apply:int ['7']}
        """,
    )
    problem = only(path)
    # "    DriveUntil: {" is 17 characters, "below_cm: " 10 more: the tag starts at 28
    assert problem.startswith(at(path, 3, 28)), problem
    assert "python/object/apply:int" in problem
    assert "not supported" in problem


@pytest.mark.parametrize("text", ["a: !!bool maybe\n", "a: !!int ''\n", "a: !!timestamp x\n"])
def test_a_bad_explicitly_tagged_scalar_is_a_mazebot_error(text: str) -> None:
    with pytest.raises(MazebotError) as info:
        load_text(text, "t.yaml")
    assert str(info.value).startswith("t.yaml:1:4: bad value")


def test_yaml_nested_thousands_deep_is_a_mazebot_error(tmp_path: Path) -> None:
    path = write(tmp_path, "trees:\n  Main: " + "[" * 5000 + "]" * 5000 + "\n")
    assert only(path) == f"{path}:1:1: YAML nested too deeply"


def test_subtrees_calling_subtrees_a_thousand_deep_is_a_mazebot_error(tmp_path: Path) -> None:
    chain = "".join(f"  T{i}:\n    SubTree: {{id: T{i + 1}}}\n" for i in range(1500))
    path = write(tmp_path, f"main: T0\ntrees:\n{chain}  T1500: Stop\n")
    assert only(path) == f"{path}:1:1: the tree is nested too deeply"


def test_alias_shared_values_keep_messages_short(tmp_path: Path) -> None:
    """A few lines of aliases stand for 10**8 strings; the message must not spell them out."""
    lines = ["  x0: &a0 [s, s, s, s, s, s, s, s, s, s]"]
    lines += [f"  x{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 8)]
    text = "blackboard:\n" + "\n".join(lines) + "\ntrees:\n  Main:\n    Stop: *a7\n"
    path = write(tmp_path, text)
    problem = only(path)
    # an alias's value is shown where it is defined: the anchor &a7 on line 9, column 7
    assert problem.startswith(at(path, 9, 7, "Main/Stop")), problem
    assert "Stop takes a mapping of its ports, got [[" in problem
    assert len(problem) < 1000

    # the same list, read from the blackboard by a number port
    path.write_text(text.replace("Stop: *a7", "DriveUntil: {below_cm: '{x7}'}"))
    problem = only(path)
    assert problem.startswith(at(path, 12, 28, "Main/DriveUntil")), problem
    assert "port 'below_cm': expected a number in cm, got [[" in problem
    assert len(problem) < 1000


# -- nodes --


def test_unknown_node_type_with_did_you_mean(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        trees:
          Main:
            Sequence:
              - DriveUntil: {below_cm: 10}
              - Stpo
        """,
    )
    problem = only(path)  # and no "Sequence needs at least one child" on top of it
    assert problem.startswith(at(path, 5, 9, "Main/Sequence[1]")), problem
    assert "unknown node type 'Stpo'" in problem
    assert "expected one of: AtGoal, AtTarget, Downhill, DownhillCells, DriveCells" in problem
    assert problem.endswith("did you mean 'Stop'?")


def test_unknown_node_type_far_from_any_name_has_no_did_you_mean(tmp_path: Path) -> None:
    path = write(tmp_path, "trees:\n  Main: Xyzzy\n")
    problem = only(path)
    assert problem.startswith(at(path, 2, 9, "Main")), problem
    assert "unknown node type 'Xyzzy'" in problem
    assert "did you mean" not in problem


def test_unknown_port_with_did_you_mean(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        trees:
          Main:
            DriveUntil: {below_cm: 10, sped_cm_s: 5}
        """,
    )
    # "    DriveUntil: {" is 17 characters, "below_cm: 10, " 14 more: the key is at 32
    problem = only(path)
    assert problem.startswith(at(path, 3, 32, "Main/DriveUntil")), problem
    assert "unknown port of DriveUntil 'sped_cm_s'" in problem
    assert "below_cm, median_s, sensor, speed_cm_s, timeout_s" in problem
    assert problem.endswith("did you mean 'speed_cm_s'?")


def test_missing_required_port(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        trees:
          Main:
            Sequence:
              - Stop
              - Turn: {speed_deg_s: 30}
        """,
    )
    problem = only(path)
    assert problem.startswith(at(path, 5, 9, "Main/Sequence[1]/Turn")), problem
    assert "Turn needs port 'angle_deg'" in problem


def test_missing_output_port(tmp_path: Path) -> None:
    path = write(tmp_path, "trees:\n  Main:\n    ReadSensor: {sensor: left}\n")
    problem = only(path)
    assert problem.startswith(at(path, 3, 5, "Main/ReadSensor")), problem
    assert "ReadSensor needs port 'value'" in problem


def test_wrong_type(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        trees:
          Main:
            DriveUntil: {below_cm: ten}
        """,
    )
    problem = only(path)
    assert problem.startswith(at(path, 3, 28, "Main/DriveUntil")), problem
    assert "port 'below_cm': expected a number in cm, got 'ten'" in problem


def test_a_list_for_a_port_is_reported_once(tmp_path: Path) -> None:
    path = write(tmp_path, "trees:\n  Main:\n    DriveUntil: {below_cm: [1, 2]}\n")
    problem = only(path)
    assert problem.startswith(at(path, 3, 28, "Main/DriveUntil")), problem
    assert "port 'below_cm' takes a value, a $parameter or a {blackboard} entry" in problem


def test_a_number_too_large_for_a_float_is_a_wrong_value(tmp_path: Path) -> None:
    path = write(tmp_path, "trees:\n  Main:\n    DriveUntil: {below_cm: 1" + "0" * 400 + "}\n")
    problem = only(path)
    assert problem.startswith(at(path, 3, 28, "Main/DriveUntil")), problem
    assert "port 'below_cm': expected a finite number" in problem


def test_wrong_unit(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        trees:
          Main:
            Turn: {angle_deg: 90 cm}
        """,
    )
    problem = only(path)
    assert problem.startswith(at(path, 3, 23, "Main/Turn")), problem
    assert "port 'angle_deg': 'cm' is not a unit of this port, which takes deg, rad" in problem


@pytest.mark.parametrize(
    ("node", "attribute", "expected"),
    [
        ("DriveUntil: {below_cm: 100 mm}", "below_cm", 10.0),
        ("DriveUntil: {below_cm: 0.25 m}", "below_cm", 25.0),
        ("DriveUntil: {below_cm: 7, speed_cm_s: 50 mm/s}", "speed_cm_s", 5.0),
        ("Turn: {angle_deg: 3.14159265358979 rad}", "angle_deg", 180.0),
        ("Turn: {angle_deg: -90 deg}", "angle_deg", -90.0),
        ("Turn: {angle_deg: 90, timeout_s: 1500 ms}", "timeout_s", 1.5),
    ],
)
def test_a_unit_that_converts(tmp_path: Path, node: str, attribute: str, expected: float) -> None:
    path = write(tmp_path, f"trees:\n  Main:\n    {node}\n")
    tree = compile_tree(path)
    assert getattr(tree.root, attribute) == pytest.approx(expected)


# -- parameters --

PARAM_TREE = """
params:
  stop_cm: 10
trees:
  Main:
    DriveUntil: {below_cm: $stop_cm}
"""


def test_unknown_parameter_with_did_you_mean(tmp_path: Path) -> None:
    path = write(tmp_path, PARAM_TREE.replace("$stop_cm", "$stop_c"))
    problem = only(path)
    assert problem.startswith(at(path, 5, 28, "Main/DriveUntil")), problem
    assert "unknown parameter 'stop_c' (expected one of: stop_cm)" in problem
    assert problem.endswith("did you mean 'stop_cm'?")


def test_parameter_of_the_wrong_type_says_where_it_came_from(tmp_path: Path) -> None:
    path = write(tmp_path, PARAM_TREE.replace("stop_cm: 10", "stop_cm: near"))
    problem = only(path)
    assert problem.startswith(at(path, 5, 28, "Main/DriveUntil")), problem
    assert problem.endswith("expected a number in cm, got 'near' (from $stop_cm)")


def test_set_of_an_unknown_parameter(tmp_path: Path) -> None:
    path = write(tmp_path, PARAM_TREE)
    problem = only(path, overrides=parse_overrides(["stopcm=12"]))
    assert problem == (
        "--set: unknown parameter 'stopcm' (expected one of: stop_cm); did you mean 'stop_cm'?"
    )


def test_set_with_a_bad_value(tmp_path: Path) -> None:
    path = write(tmp_path, PARAM_TREE)
    problem = only(path, overrides=parse_overrides(["stop_cm=ten"]))
    # the mistake is shown where the parameter is used, and blamed on --set
    assert problem.startswith(at(path, 5, 28, "Main/DriveUntil")), problem
    assert problem.endswith("port 'below_cm': expected a number in cm, got 'ten' (from --set)")


def test_set_with_a_value_that_works(tmp_path: Path) -> None:
    path = write(tmp_path, PARAM_TREE)
    assert compile_tree(path).root.below_cm == 10.0  # type: ignore[attr-defined]
    tree = compile_tree(path, parse_overrides(["stop_cm=12"]))
    assert tree.root.below_cm == 12.0  # type: ignore[attr-defined]
    assert tree.params == {"stop_cm": 12}
    tree = compile_tree(path, parse_overrides(["stop_cm=120 mm"]))
    assert tree.root.below_cm == pytest.approx(12.0)  # type: ignore[attr-defined]


@pytest.mark.parametrize(
    ("assignment", "message"),
    [
        ("stop_cm", "--set stop_cm: expected NAME=VALUE, e.g. --set stop_cm=12"),
        ("=12", "--set =12: expected NAME=VALUE, e.g. --set stop_cm=12"),
        ("stop_cm=[1]", "--set stop_cm=[1]: a parameter takes a number, string or boolean"),
        ("stop_cm={a: 1}", "--set stop_cm={a: 1}: a parameter takes a number, string or boolean"),
    ],
)
def test_set_that_is_not_an_assignment(assignment: str, message: str) -> None:
    with pytest.raises(MazebotError) as info:
        parse_overrides([assignment])
    assert [str(p) for p in info.value.problems] == [message]


def test_set_with_broken_yaml() -> None:
    with pytest.raises(MazebotError) as info:
        parse_overrides(["stop_cm=[1"])
    assert "YAML syntax error" in str(info.value)
    assert str(info.value).startswith("--set stop_cm:")


# -- layout: indentation, ports beside their node, a parameter without its $ --

LAYOUT_MISTAKES = [
    pytest.param(  # a key indented deeper than the list item above it
        """
        trees:
          Main:
            Sequence:
              - Stop
               name: x
        """,
        (5, 12),  # the ':' after 7 spaces and 'name'
        "mapping values are not allowed here; check the indentation of line 5 against the "
        "line above",
        id="key deeper than the item above",
    ),
    pytest.param(  # a key under a plain value
        """
        params:
          stop_cm: 10
            backoff_cm: 5
        """,
        (3, 15),
        "mapping values are not allowed here; check the indentation of line 3 against the "
        "line above",
        id="key under a value",
    ),
    pytest.param(  # a tree that lines up with nothing above
        """
        trees:
            Main:
              Stop
          Other:
              Stop
        """,
        (4, 3),
        "expected <block end>, but found '<block mapping start>'; check the indentation of "
        "line 4 against the line above",
        id="key between two levels",
    ),
    pytest.param(  # a list item one column short of its siblings
        """
        trees:
          Main:
            Sequence:
              - Stop
             - Stop
        """,
        (5, 6),
        "expected <block end>, but found '<block sequence start>'; check the indentation of "
        "line 5 against the line above",
        id="list item short of its siblings",
    ),
    pytest.param(  # a list item at the level of the key that holds the list
        """
        trees:
          Main:
            Sequence:
              - Stop
            - Stop
        """,
        (5, 5),
        "expected <block end>, but found '-'; check the indentation of line 5 against the "
        "line above",
        id="list item at its key's level",
    ),
    pytest.param(  # comments and blank lines between: the line above is named
        """
        trees:
          Main: Stop
        # a comment

             Other: Stop
        """,
        (5, 6),
        "expected <block end>, but found '<block mapping start>'; check the indentation of "
        "line 5 against line 2 above it",
        id="the line above is named past comments",
    ),
    pytest.param(
        "trees:\n\tMain: Stop\n",
        (2, 1),
        "found character '\\t' that cannot start any token; indent with spaces: YAML does "
        "not allow tabs",
        id="tab",
    ),
    pytest.param(  # not a matter of indentation: two ': ' on one line
        """
        trees:
          Main:
            Sequence:
              - DriveUntil: sensor: front
        """,
        (4, 27),
        "mapping values are not allowed here; line 4 has a second ': ': write a node's ports "
        "in braces (DriveUntil: {sensor: front}) or quote a value that holds ': '",
        id="two colons on one line",
    ),
]


@pytest.mark.parametrize(("text", "where", "message"), LAYOUT_MISTAKES)
def test_yaml_layout_mistakes_say_which_line_to_check(
    tmp_path: Path, text: str, where: tuple[int, int], message: str
) -> None:
    path = write(tmp_path, text)
    assert only(path) == at(path, *where) + "YAML syntax error: " + message


def test_a_yaml_error_of_another_kind_has_no_indentation_hint(tmp_path: Path) -> None:
    path = write(tmp_path, "trees:\n  Main:\n    Sequence: [Stop, Stop\n")
    assert "indentation" not in only(path)


def test_ports_at_the_level_of_their_node(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        trees:
          Main:
            Sequence:
              - DriveUntil:
                sensor: front
                below_cm: 10
              - Stop
        """,
    )
    # `- DriveUntil:` puts DriveUntil at column 9; the ports below it start there too
    assert only(path) == at(path, 5, 9, "Main/Sequence[0]") + (
        "ports 'sensor', 'below_cm' are written at the level of DriveUntil, making one "
        "mapping of 3 keys: indent the ports under the node, further in than 'DriveUntil' "
        "(line 4, column 9)"
    )
    fixed = write(
        tmp_path,
        path.read_text()
        .replace("        sensor", "          sensor")
        .replace("        below", "          below"),
        "fixed.yaml",
    )
    assert compile_tree(fixed, sensors=SENSORS).root is not None


def test_one_port_left_behind_at_the_level_of_its_node(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        trees:
          Main:
            DriveUntil:
              sensor: front
            below_cm: 10
        """,
    )
    assert only(path) == at(path, 5, 5, "Main") + (
        "port 'below_cm' is written at the level of DriveUntil, making one mapping of 2 keys: "
        "indent the ports under the node, further in than 'DriveUntil' (line 3, column 5)"
    )


def test_ports_of_a_decorators_child_at_the_childs_level(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        trees:
          Main:
            Inverter:
              SensorBelow:
              cm: 20
        """,
    )
    assert only(path) == at(path, 5, 7, "Main/Inverter") + (
        "port 'cm' is written at the level of SensorBelow, making one mapping of 2 keys: "
        "indent the ports under the node, further in than 'SensorBelow' (line 4, column 7)"
    )


def test_a_decorators_own_ports_beside_its_child_are_not_a_layout_mistake(
    tmp_path: Path,
) -> None:
    path = write(tmp_path, "trees:\n  Main:\n    Timeout: {after_s: 2, Stop: }\n")
    assert "indent" not in "\n".join(rejected(path))


def test_two_nodes_in_one_list_item(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        trees:
          Main:
            Sequence:
              - Stop:
                Turn: {angle_deg: 90}
        """,
    )
    assert only(path) == at(path, 5, 9, "Main/Sequence[0]") + (
        "one node expected, got 2 side by side in one mapping (Stop, Turn): give each its "
        "own list item, '- Turn', or indent it under the node it belongs to"
    )


@pytest.mark.parametrize(
    ("ports", "column", "message"),
    [
        # "    DriveUntil: {" is 17 characters, "below_cm: " 10 more: the value is at 28
        (
            "below_cm: stop_cm",
            28,
            "port 'below_cm': expected a number in cm, got 'stop_cm'; did you mean '$stop_cm'?",
        ),
        (
            "below_cm: -stop_cm",
            28,
            "port 'below_cm': expected a number in cm, got '-stop_cm'; did you mean '-$stop_cm'?",
        ),
        (
            "below_cm: limit_cm",
            28,
            "port 'below_cm': expected a number in cm, got 'limit_cm'; did you mean '{limit_cm}'?",
        ),
        # 28 - 10 + "below_cm: 5, " (13) + "sensor: " (8): the value is at 39
        (
            "below_cm: 5, sensor: side",
            39,
            "port 'sensor': unknown sensor 'side' (expected one of: front, left, right); "
            "did you mean '$side'?",
        ),
    ],
)
def test_a_parameter_written_without_its_dollar(
    tmp_path: Path, ports: str, column: int, message: str
) -> None:
    path = write(
        tmp_path,
        f"""
        params:
          stop_cm: 10
          side: left
        blackboard:
          limit_cm: 20
        trees:
          Main:
            DriveUntil: {{{ports}}}
        """,
    )
    assert only(path, sensors=SENSORS) == at(path, 8, column, "Main/DriveUntil") + message


def test_a_word_that_names_no_parameter_has_no_dollar_hint(tmp_path: Path) -> None:
    path = write(tmp_path, PARAM_TREE.replace("$stop_cm", "near"))
    assert only(path).endswith("expected a number in cm, got 'near'")


# -- the blackboard --


def test_blackboard_entry_read_before_any_node_writes_it(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        trees:
          Main:
            Sequence:
              - DriveUntil: {below_cm: "{limit}"}
              - ReadSensor: {sensor: left, value: "{limit}"}
        """,
    )
    # "      - DriveUntil: {" is 21 characters, "below_cm: " 10 more: the quote is at 32
    problem = only(path)
    assert problem.startswith(at(path, 4, 32, "Main/Sequence[0]/DriveUntil")), problem
    assert "blackboard entry 'limit' is read before any node writes it" in problem
    assert "give it under 'blackboard'" in problem


@pytest.mark.parametrize(
    "text",
    [
        # written earlier (in tick order) by ReadSensor's output port
        """
        trees:
          Main:
            Sequence:
              - ReadSensor: {sensor: left, value: "{limit}"}
              - DriveUntil: {below_cm: "{limit}"}
        """,
        # the same, with the unquoted {limit} form
        """
        trees:
          Main:
            Sequence:
              - ReadSensor: {sensor: left, value: {limit}}
              - DriveUntil: {below_cm: {limit}}
        """,
        # given in the file
        """
        blackboard:
          limit: 12
        trees:
          Main:
            DriveUntil: {below_cm: "{limit}"}
        """,
    ],
    ids=["written-earlier", "unquoted", "given"],
)
def test_blackboard_entry_written_earlier_or_given(tmp_path: Path, text: str) -> None:
    tree = compile_tree(write(tmp_path, text))
    assert "limit" in tree.keys


def test_blackboard_entry_of_the_wrong_type(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        trees:
          Main:
            Sequence:
              - ReadSensor: {sensor: left, value: "{reading}"}
              - SensorBelow: {sensor: "{reading}", cm: 5}
        """,
    )
    problem = only(path)
    # "      - SensorBelow: {" is 22 characters, "sensor: " 8 more: the quote is at 31
    assert problem.startswith(at(path, 5, 31, "Main/Sequence[1]/SensorBelow")), problem
    assert "port 'sensor' takes a sensor, but 'reading' holds a number" in problem


def test_output_port_needs_a_blackboard_entry(tmp_path: Path) -> None:
    path = write(tmp_path, "trees:\n  Main:\n    ReadSensor: {sensor: left, value: 3}\n")
    problem = only(path)
    # "    ReadSensor: {" is 17 characters, "sensor: left, value: " 21 more: 3 is at 39
    assert problem.startswith(at(path, 3, 39, "Main/ReadSensor")), problem
    assert "output port 'value' must name a blackboard entry, e.g. {value}" in problem


# -- decorators, subtrees, includes --


def test_decorator_with_two_children_as_a_list(tmp_path: Path) -> None:
    path = write(tmp_path, "trees:\n  Main:\n    Inverter: [Stop, Stop]\n")
    problem = only(path)
    assert problem.startswith(at(path, 3, 5, "Main/Inverter")), problem
    assert "Inverter is a decorator and takes exactly one child, got 2" in problem


def test_decorator_with_two_children_under_child(tmp_path: Path) -> None:
    path = write(tmp_path, "trees:\n  Main:\n    Inverter: {child: [Stop, Stop]}\n")
    problem = only(path)  # and no "got 0" on top of it
    # "    Inverter: {" is 15 characters, "child: " 7 more: the list is at 23
    assert problem.startswith(at(path, 3, 23, "Main/Inverter")), problem
    assert "Inverter is a decorator and takes exactly one child, got 2" in problem


def test_decorator_with_two_children_inside_a_sequence(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        trees:
          Main:
            Sequence:
              - Stop
              - ForceSuccess:
                  - Stop
                  - Stop
        """,
    )
    problem = only(path)
    assert problem.startswith(at(path, 5, 9, "Main/Sequence[1]/ForceSuccess")), problem
    assert "ForceSuccess is a decorator and takes exactly one child, got 2" in problem


def test_decorator_without_a_child_and_control_without_children(tmp_path: Path) -> None:
    path = write(tmp_path, "trees:\n  Main:\n    Sequence:\n      - Inverter\n      - Fallback\n")
    problems = rejected(path)
    assert problems == [
        at(path, 4, 9, "Main/Sequence[0]/Inverter")
        + "Inverter is a decorator and takes exactly one child, got 0",
        at(path, 5, 9, "Main/Sequence[1]/Fallback") + "Fallback needs at least one child, got 0",
    ]


def test_subtree_cycle(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        main: A
        trees:
          A:
            SubTree: {id: B}
          B:
            Sequence:
              - Stop
              - SubTree: {id: A}
        """,
    )
    problem = only(path)
    assert problem.startswith(at(path, 8, 9, "B/Sequence[1]/SubTree")), problem
    assert problem.endswith("subtree cycle: A -> B -> A")


def test_subtree_that_calls_itself(tmp_path: Path) -> None:
    path = write(tmp_path, "trees:\n  Loop:\n    Inverter:\n      SubTree: {id: Loop}\n")
    problem = only(path)
    assert problem.startswith(at(path, 4, 7, "Loop/Inverter/SubTree")), problem
    assert problem.endswith("subtree cycle: Loop -> Loop")


def test_subtree_of_an_unknown_tree(tmp_path: Path) -> None:
    path = write(tmp_path, "trees:\n  Main:\n    SubTree: {id: Climb}\n  Climbing: Stop\n")
    problem = only(path)
    # "    SubTree: {" is 14 characters, "id: " 4 more: the name is at 19
    assert problem.startswith(at(path, 3, 19, "Main/SubTree")), problem
    assert "unknown tree 'Climb'" in problem
    assert problem.endswith("did you mean 'Climbing'?")


def test_subtree_id_cannot_be_a_blackboard_entry(tmp_path: Path) -> None:
    path = write(tmp_path, "trees:\n  Main:\n    SubTree: {id: '{which}'}\n")
    problem = only(path)
    assert problem.startswith(at(path, 3, 19, "Main/SubTree")), problem
    assert "port 'id' of SubTree is read when the file loads" in problem


def test_missing_include(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        include:
          - lib/missing.yaml
        trees:
          Main: Stop
        """,
    )
    problem = only(path)
    assert problem.startswith(at(path, 2, 5)), problem
    assert "included file 'lib/missing.yaml' not found" in problem
    assert str(tmp_path / "lib" / "missing.yaml") in problem


@pytest.mark.parametrize("name", ["a\\0b", "x" * 5000])
def test_include_name_the_system_cannot_open(tmp_path: Path, name: str) -> None:
    path = write(tmp_path, f'include: ["{name}"]\ntrees:\n  Main: Stop\n')
    problem = only(path)
    assert problem.startswith(at(path, 1, 11)), problem
    assert "cannot include" in problem


def test_include_that_works_and_mistakes_inside_an_included_file(tmp_path: Path) -> None:
    write(tmp_path, "trees:\n  Back:\n    DriveDistance: {distance_cm: -5}\n", "lib/ok.yaml")
    main = write(
        tmp_path,
        "include: [lib/ok.yaml]\ntrees:\n  Main:\n    Sequence: [Stop, SubTree: {id: Back}]\n",
        "main.yaml",
    )
    assert compile_tree(main).root.children[1].distance_cm == -5.0  # type: ignore[attr-defined]

    lib = write(tmp_path, "trees:\n  Back:\n    DriveDistance: {distanse_cm: -5}\n", "lib/ok.yaml")
    typo, missing = rejected(main)
    # the mistakes are shown in the included file, where they are
    assert typo.startswith(at(lib, 3, 21, "Back/DriveDistance")), typo
    assert typo.endswith("did you mean 'distance_cm'?")
    assert missing.startswith(at(lib, 3, 5, "Back/DriveDistance")), missing
    assert "DriveDistance needs port 'distance_cm'" in missing


def test_files_that_include_each_other_are_read_once(tmp_path: Path) -> None:
    write(tmp_path, "include: [a.yaml]\ntrees:\n  B: Stop\n", "b.yaml")
    a = write(tmp_path, "include: [b.yaml]\ntrees:\n  A:\n    SubTree: {id: B}\n", "a.yaml")
    assert set(compile_tree(a).source.trees) == {"A", "B"}


# -- sensors and the top level --


def test_unknown_sensor_when_sensors_are_given(tmp_path: Path) -> None:
    path = write(tmp_path, "trees:\n  Main:\n    DriveUntil: {sensor: frnt, below_cm: 10}\n")
    problem = only(path, sensors=SENSORS)
    # "    DriveUntil: {" is 17 characters, "sensor: " 8 more: the name is at 26
    assert problem.startswith(at(path, 3, 26, "Main/DriveUntil")), problem
    assert "port 'sensor': unknown sensor 'frnt' (expected one of: front, left, right)" in problem
    assert problem.endswith("did you mean 'front'?")
    compile_tree(path)  # with no robot to ask, any sensor name will do


def test_unknown_top_level_key_with_did_you_mean(tmp_path: Path) -> None:
    path = write(tmp_path, "description: typo\ntress:\n  Main: Stop\n")
    problems = rejected(path)
    assert len(problems) == 2, problems
    missing, typo = problems
    assert missing == f"{path}:1:1: missing 'trees': a tree file defines at least one tree"
    assert typo.startswith(at(path, 2, 1)), typo
    assert "unknown key 'tress'" in typo
    assert (
        "expected one of: blackboard, description, ends_own_run, include, main, params, trees"
        in typo
    )
    assert typo.endswith("did you mean 'trees'?")


def test_main_that_names_no_tree(tmp_path: Path) -> None:
    path = write(tmp_path, "main: HillClim\ntrees:\n  HillClimb: Stop\n")
    problem = only(path)
    assert problem.startswith(at(path, 1, 7)), problem
    assert problem.endswith(
        "unknown tree 'HillClim' (expected one of: HillClimb); did you mean 'HillClimb'?"
    )


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", ":1:1: the tree file is empty; it needs 'trees'"),
        ("- Stop\n", ":1:1: expected a mapping, got a list"),
        ("trees:\n  Main: Stop\n  Main: Stop\n", ":3:3: duplicate key 'Main'"),
        ("trees:\n  Stop: Stop\n", ":2:3: tree 'Stop' has the name of a node type; rename it"),
        ("trees: {}\n", ":1:8: 'trees' is empty: define at least one tree"),
        ("description: none\ntrees:\n", ":2:7: 'trees' is empty: define at least one tree"),
    ],
)
def test_file_that_is_no_tree_file(tmp_path: Path, text: str, message: str) -> None:
    path = write(tmp_path, text)
    assert rejected(path) == [f"{path}{message}"]


def test_several_mistakes_are_all_reported_at_once(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
        params:
          stop_cm: 10
        trees:
          Main:
            Sequence:
              - DriveUntil: {below_cm: $stopcm}
              - Turn: {angle_deg: 90 cm}
              - Stpo
              - Inverter: [Stop, Stop]
              - DriveDistance: {speed_cm_s: 5}
              - DriveUntil: {sensor: frnt, below_cm: ten}
        """,
    )
    with pytest.raises(MazebotError) as info:
        compile_tree(path, sensors=SENSORS)
    found = sorted(
        info.value.problems, key=lambda p: (p.mark.line, p.mark.column) if p.mark else ()
    )
    problems = [str(problem) for problem in found]
    expected = [
        (6, 32, "Main/Sequence[0]/DriveUntil", "unknown parameter 'stopcm'"),
        (7, 27, "Main/Sequence[1]/Turn", "'cm' is not a unit of this port"),
        (8, 9, "Main/Sequence[2]", "unknown node type 'Stpo'"),
        (9, 9, "Main/Sequence[3]/Inverter", "takes exactly one child, got 2"),
        (10, 9, "Main/Sequence[4]/DriveDistance", "needs port 'distance_cm'"),
        (11, 30, "Main/Sequence[5]/DriveUntil", "unknown sensor 'frnt'"),
        (11, 46, "Main/Sequence[5]/DriveUntil", "expected a number in cm, got 'ten'"),
    ]
    assert len(problems) == len(expected), problems
    for problem, (line, column, node, words) in zip(problems, expected, strict=True):
        assert problem.startswith(at(path, line, column, node)), problem
        assert words in problem


def test_nothing_is_built_when_the_file_has_a_mistake(tmp_path: Path) -> None:
    """A file is rejected as a whole: not one node of it is constructed."""
    built: list[str] = []

    def counting(node_type: NodeType) -> NodeType:
        def build(name: str, values: dict[str, Any], children: list[Any]) -> Any:
            built.append(name)
            return node_type.build(name, values, children)

        return dataclasses.replace(node_type, build=build)

    registry = Registry(counting(t) for t in default_registry().node_types.values())
    good = write(tmp_path, "trees:\n  Main:\n    Sequence: [Stop, Stop]\n", "good.yaml")
    assert isinstance(compile_tree(good, registry=registry), CompiledTree)
    assert sorted(built) == ["Main", "Stop", "Stop"]
    built.clear()
    bad = write(tmp_path, "trees:\n  Main:\n    Sequence: [Stop, Stpo, Stop]\n")
    rejected(bad, registry=registry)
    assert built == []


# -- through the command line --


def test_cli_validate_bad_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, "trees:\n  Main:\n    DriveUntil: {below_cm: ten}\n")
    assert cli.main(["validate", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err == (
        f"mazebot: error: {path}:3:28: Main/DriveUntil: "
        "port 'below_cm': expected a number in cm, got 'ten'\n"
    )


def test_cli_validate_reports_every_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = write(tmp_path, "trees:\n  Main:\n    DriveUntil: {sensor: frnt, below_cm: 10}\n")
    good = ROOT / "trees" / "hill_climb.yaml"
    assert cli.main(["validate", str(bad), str(good)]) == 2
    out, err = capsys.readouterr()
    assert out == f"{good}: ok (tree)\n"
    # validate checks sensor names against the default robot's
    assert err.startswith(f"mazebot: error: {bad}:3:26: Main/DriveUntil: port 'sensor'")
    assert "did you mean 'front'?" in err
    assert "Traceback" not in out + err


def test_cli_run_rejects_the_tree_before_any_backend_is_made(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def no_backend(self: Registry, name: str) -> None:
        raise AssertionError("a backend was asked for although the tree is bad")

    monkeypatch.setattr(Registry, "backend", no_backend)
    path = write(tmp_path, PARAM_TREE)
    assert cli.main(["run", str(path), "--backend", "mock", "--set", "stop_cm=ten"]) == 2
    assert cli.main(["run", str(path), "--backend", "mock", "--set", "stopcm=1"]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.splitlines() == [
        f"mazebot: error: {path}:5:28: Main/DriveUntil: port 'below_cm': "
        "expected a number in cm, got 'ten' (from --set)",
        "mazebot: error: --set: unknown parameter 'stopcm' (expected one of: stop_cm); "
        "did you mean 'stop_cm'?",
    ]


def test_cli_validate_missing_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["validate", str(tmp_path / "nope.yaml")]) == 2
    assert capsys.readouterr().err == f"mazebot: error: {tmp_path / 'nope.yaml'}: no such file\n"


def test_cli_validate_the_example_tree(capsys: pytest.CaptureFixture[str]) -> None:
    path = ROOT / "trees" / "hill_climb.yaml"
    assert cli.main(["validate", str(path)]) == 0
    assert capsys.readouterr().out == f"{path}: ok (tree)\n"


def test_subprocess_validate_bad_file(tmp_path: Path) -> None:
    write(
        tmp_path,
        """
        trees:
          Main:
            Sequence:
              - Stop
              - Stpo
        """,
    )
    result = mazebot("validate", "bad.yaml", cwd=tmp_path)
    assert result.returncode == 2
    assert result.stdout == ""
    assert result.stderr.startswith("mazebot: error: bad.yaml:5:9: Main/Sequence[1]: ")
    assert "unknown node type 'Stpo'" in result.stderr
    assert "did you mean 'Stop'?" in result.stderr
    assert "Traceback" not in result.stderr


def test_subprocess_validate_hostile_yaml(tmp_path: Path) -> None:
    write(tmp_path, "trees: !!python/object/apply:os.system ['touch pwned']\n")
    result = mazebot("validate", "bad.yaml", cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr.startswith("mazebot: error: bad.yaml:1:8: YAML tag")
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "pwned").exists()


def test_subprocess_validate_the_example_tree() -> None:
    result = mazebot("validate", "trees/hill_climb.yaml", cwd=ROOT)
    assert result.returncode == 0, result.stderr
    assert result.stdout == "trees/hill_climb.yaml: ok (tree)\n"
    assert result.stderr == ""
