"""The maze sets of `mazebot trials --maze`: files, folders, globs and `generate:` specs.

A maze set is one `--maze` argument, and the mazes it stands for:

- a maze file, or a shipped maze's name: that maze;
- a folder: every maze file in it (.yaml, .yml, .txt), by name;
- a glob (`mazes/*.txt`): the maze files it matches, by name;
- `generate:16x16,braid=10,goal=centre,n=100`: n mazes of mazebot.generate, seeds `seed` to
  `seed` + n - 1, written as YAML files to a folder (`--keep-mazes DIR`, or a temporary one).

A generated maze is named by its own one-maze spec (`generate:16x16,braid=10,goal=centre,
seed=7`), which `mazebot run --maze` takes too: a trial's reproduce command regenerates its
maze and needs no file. Specs default to 30 cm cells (the paper's roads), not the contest's.
"""

from __future__ import annotations

import glob
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass, replace
from pathlib import Path

from mazebot.errors import MazebotError, unknown
from mazebot.generate import ALGORITHMS, GOALS, SEEDS, SIZE
from mazebot.maze import CELL_CM

PREFIX = "generate:"
SPEC_CELL_CM = 30.0
"""The cell of a generated maze: the paper's robot needs 30 cm roads."""
MAX_GENERATED = 10_000
"""A spec's n: more mazes than trials would ever run on."""
MAZE_SUFFIXES = (".yaml", ".yml", ".txt")
KEYS = ("algorithm", "braid", "goal", "n", "seed", "cell_cm")
GLOB_CHARS = re.compile(r"[*?\[]")


@dataclass(frozen=True)
class MazeSpec:
    """A `generate:` spec: `n` mazes of `cols` x `rows` cells, seeds `seed` onwards."""

    cols: int
    rows: int
    algorithm: str = "backtracker"
    braid_pct: float = 0.0
    goal: str = "exit"
    seed: int = 0
    n: int = 1
    cell_cm: float = SPEC_CELL_CM

    def __str__(self) -> str:
        """The spec's text, its defaults left out: `parse_spec(str(spec)) == spec`."""
        parts = [f"{self.cols}x{self.rows}"]
        default = MazeSpec(self.cols, self.rows)
        for key, name in (("algorithm", "algorithm"), ("braid", "braid_pct"), ("goal", "goal")):
            if getattr(self, name) != getattr(default, name):
                parts.append(f"{key}={_shown(getattr(self, name))}")
        for key in ("seed", "n", "cell_cm"):
            if getattr(self, key) != getattr(default, key) or (key == "seed" and self.n == 1):
                parts.append(f"{key}={_shown(getattr(self, key))}")
        return PREFIX + ",".join(parts)

    def each(self) -> list[MazeSpec]:
        """Its mazes, one spec each (n = 1), seeds in order."""
        return [replace(self, seed=self.seed + i, n=1) for i in range(self.n)]

    def file_name(self) -> str:
        """The YAML file of a one-maze spec, named after everything that made it."""
        braid, cell = (_shown(v).replace(".", "p") for v in (self.braid_pct, self.cell_cm))
        return (
            f"{self.cols}x{self.rows}-{self.algorithm}-braid{braid}-{self.goal}-"
            f"cell{cell}-seed{self.seed}.yaml"
        )


def _shown(value: object) -> str:
    """A key's value as the spec writes it: 10 for 10.0, and every float exactly."""
    return repr(value).removesuffix(".0") if isinstance(value, float) else str(value)


@dataclass(frozen=True)
class MazeEntry:
    """One maze of a set: the file a trial loads (None: the backend's default), the label
    of its rows, and what `mazebot run --maze` is given to run it again."""

    path: str | None
    label: str
    replay: str | None


@dataclass(frozen=True)
class MazeSet:
    """One `--maze` argument and its mazes."""

    name: str
    mazes: tuple[MazeEntry, ...]


def is_spec(text: str) -> bool:
    """Whether a --maze argument is a `generate:` spec."""
    return text.startswith(PREFIX)


def parse_spec(text: str) -> MazeSpec:
    """Read `generate:COLSxROWS,key=value,...`; MazebotError naming the spec and the key."""
    body = text.removeprefix(PREFIX)
    size, *items = [item.strip() for item in body.split(",")]
    cols, rows = _size(text, size)
    values: dict[str, str] = {}
    for item in items:
        key, sep, value = (part.strip() for part in item.partition("="))
        if key not in KEYS:
            raise _error(text, unknown("key", key, KEYS) if key else "an empty key")
        if not sep or not value:
            raise _error(text, f"{key}: expected {key}=VALUE")
        if key in values:
            raise _error(text, f"{key}: given twice")
        values[key] = value
    spec = MazeSpec(
        cols,
        rows,
        algorithm=_choice(text, "algorithm", values.get("algorithm", "backtracker"), ALGORITHMS),
        braid_pct=_number(text, "braid", values.get("braid", "0"), 0, 100),
        goal=_choice(text, "goal", values.get("goal", "exit"), GOALS),
        seed=_whole(text, "seed", values.get("seed", "0"), *SEEDS),
        n=_whole(text, "n", values.get("n", "1"), 1, MAX_GENERATED),
        cell_cm=_number(text, "cell_cm", values.get("cell_cm", "30"), CELL_CM.low, CELL_CM.high),
    )
    return _checked(text, spec)


def _checked(text: str, spec: MazeSpec) -> MazeSpec:
    """What the keys allow only together: a centre on even sizes, the last seed in range."""
    if spec.goal == "centre" and (spec.cols % 2 or spec.rows % 2):
        raise _error(text, f"goal: centre needs even columns and rows, got {spec.cols}x{spec.rows}")
    if spec.seed + spec.n - 1 > SEEDS[1]:
        raise _error(text, f"seed: the last maze's seed {spec.seed + spec.n - 1} is above 2**32-1")
    return spec


def _error(text: str, message: str) -> MazebotError:
    return MazebotError(f"--maze {text}: {message}")


def _size(text: str, size: str) -> tuple[int, int]:
    match = re.fullmatch(r"(\d{1,6})[xX](\d{1,6})", size)
    if match is None:
        raise _error(text, f"size: expected COLSxROWS such as 16x16 first, got {size!r}")
    cols, rows = int(match[1]), int(match[2])
    if not (SIZE[0] <= cols <= SIZE[1] and SIZE[0] <= rows <= SIZE[1]):
        raise _error(text, f"size: columns and rows must each be {SIZE[0]} to {SIZE[1]}")
    return cols, rows


def _choice(text: str, key: str, value: str, choices: Iterable[str]) -> str:
    options = list(choices)
    if value not in options:
        raise _error(text, f"{key}: {unknown(key, value, options)}")
    return value


def _number(text: str, key: str, value: str, low: float, high: float) -> float:
    try:
        number = float(value)
    except ValueError:
        number = math.nan
    if not (math.isfinite(number) and low <= number <= high):
        raise _error(text, f"{key}: expected a number from {low:g} to {high:g}, got {value!r}")
    return number


def _whole(text: str, key: str, value: str, low: int, high: int) -> int:
    if not re.fullmatch(r"\d{1,20}", value) or not low <= int(value) <= high:
        top = "2**32-1" if high == SEEDS[1] else str(high)
        raise _error(text, f"{key}: expected a whole number from {low} to {top}, got {value!r}")
    return int(value)


# -- expanding the --maze arguments


def maze_sets(arguments: list[str], folder: Path) -> list[MazeSet]:
    """The maze sets of --maze's arguments (each once, in order); generated mazes are
    written to `folder`. MazebotError for a spec with mistakes, or a folder or glob
    without maze files; a file that does not exist is the loader's to report."""
    return [maze_set(argument, folder) for argument in dict.fromkeys(arguments)]


def maze_set(argument: str, folder: Path) -> MazeSet:
    """The maze set of one --maze argument."""
    from mazebot.shipped import find

    if is_spec(argument):
        specs = parse_spec(argument).each()
        mazes = [MazeEntry(str(write_maze(one, folder)), str(one), str(one)) for one in specs]
        return MazeSet(argument, tuple(mazes))
    path = Path(argument)
    if _is_dir(path):
        files = sorted(str(f) for f in path.iterdir() if _is_maze_file(f))
        return MazeSet(argument, _entries(argument, files, "in the folder"))
    if GLOB_CHARS.search(argument) and not path.exists():
        files = sorted(f for f in glob.glob(argument) if _is_maze_file(Path(f)))
        return MazeSet(argument, _entries(argument, files, "matching the glob"))
    found = str(find(argument, "mazes"))
    return MazeSet(argument, (MazeEntry(found, found, found),))


def _entries(argument: str, files: list[str], where: str) -> tuple[MazeEntry, ...]:
    if not files:
        kinds = ", ".join(MAZE_SUFFIXES)
        raise MazebotError(f"--maze {argument}: no maze files ({kinds}) {where}")
    return tuple(MazeEntry(f, f, f) for f in files)


def _is_dir(path: Path) -> bool:
    try:
        return path.is_dir()
    except (OSError, ValueError):
        return False


def _is_maze_file(path: Path) -> bool:
    return path.suffix.lower() in MAZE_SUFFIXES and path.is_file()


def write_maze(spec: MazeSpec, folder: Path) -> Path:
    """Write the maze of a one-maze spec to `folder` (made if need be) as YAML; its path."""
    from mazebot.maze_command import Options, maze_text
    from mazebot.maze_writer import write_text

    path = folder / spec.file_name()
    options = Options(
        str(path),
        spec.cols,
        spec.rows,
        spec.algorithm,
        spec.braid_pct,
        spec.goal,
        spec.seed,
        spec.cell_cm,
    )
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise MazebotError(f"{folder}: cannot make the folder: {exc.strerror}") from None
    text, _route = maze_text(options)
    write_text(str(path), text)
    return path


def single_spec(text: str) -> MazeSpec:
    """The spec of `mazebot run --maze generate:...`: one maze (n = 1)."""
    spec = parse_spec(text)
    if spec.n != 1:
        raise _error(text, f"n: a run takes one maze, got n={spec.n}; give its seed= instead")
    return spec
