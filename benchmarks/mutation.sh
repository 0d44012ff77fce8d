#!/usr/bin/env bash
# Mutation testing of the safety-relevant code with mutmut: do the tests fail when the
# behaviour they name breaks? Each mutant is the code with one small change (a `<` made
# `<=`, a constant moved, an argument dropped); a mutant the tests still pass "survived".
#
#   benchmarks/mutation.sh                                           # every target
#   benchmarks/mutation.sh mazebot/runner.py behaviours/motion.py   # only these
#   benchmarks/mutation.sh --report [FILE ...]          # the last run's numbers again
#   benchmarks/mutation.sh --resume [FILE ...]    # finish a run that was cut short
#
# Targets (paths in the checkout): behaviours/ (every file), mazebot/runner.py,
# mazebot/controls.py, backends/sim/referee.py, backends/ev3/robot.py, backends/ev3/agent.py.
# Prints, per file and in total, mutants, killed, survived and the kill rate, PASS or MISS against 90 %,
# then the survivors (in the staging directory, `mutmut show NAME` prints one's diff).
# Not run in CI: a full run takes about an hour on two cores. docs/testing.md has the
# numbers of the last full run and says which survivors cannot change behaviour.
#
# Environment:
#   MUTATION_REV         the commit to test (default HEAD); `worktree` takes the files as
#                        they are, uncommitted changes included
#   MUTATION_DIR         the staging directory (default $TMPDIR/mazebot-mutation, else
#                        /tmp/mazebot-mutation); wiped at the start; outside the checkout
#   MUTMUT_MAX_CHILDREN  mutants tested at once (default 2: the machine is shared)
#   PYTHON               the Python with mutmut and the project (default .venv/bin/python)
#   MUTMUT_DEBUG         set: mutmut prints each pytest command and its output
#
# Why a staging directory: mutmut 3 names a module after its file's path and imports the
# mutated copy from its mutants/ directory, but behaviours/ and backends/ are installed as
# mazebot.behaviours and mazebot.backends (pyproject's package-dir mapping). So the
# script lays out the wheel's layout with .ci/stage (mazebot/ with behaviours/ and
# backends/ inside), copies the rest of the checkout beside it (tests/, trees/, mazes/,
# robots/, scenarios/, docs/, README.md ...: the tests and mazebot.shipped read them
# there), appends mutmut's settings to the copy of pyproject.toml (so pytest runs with
# the project's own options), and runs mutmut in that directory, never in the checkout.
# mutmut puts mutants/ first on sys.path, ahead of the editable install's finder (a
# meta-path finder, consulted after the path finder); the pytest plugin `mutation_plugin`
# written below checks, in every pytest run mutmut makes, that mazebot and the target
# modules come from mutants/, and stops the run if not, so a run can never test the
# checkout instead of the mutants. It also charges what runs while modules load to every
# test (mutmut would charge it to the first test alone).
set -euo pipefail

TARGETS=(behaviours mazebot/runner.py mazebot/controls.py backends/sim/referee.py backends/ev3/robot.py
  backends/ev3/agent.py)

# Tests left out of mutation runs (they cost much and add nothing to these files):
# - test_cli.py, test_wheel.py (a wheel built and installed), test_benchmarks.py, and the
#   subprocess tests of test_tree_errors.py, test_signals.py and test_sim_backend.py (its
#   fresh-process determinism test): their code runs in a child process, where mutmut
#   cannot see which functions a test reaches, so they are never chosen to kill a mutant
#   anyway; they would only slow the three whole-suite runs and tie them to process
#   timing. (test_signals.py's in-process tests, tests/test_stop_paths.py and
#   tests/test_run_endings.py check the runner's signal handling in-process, and
#   tests/test_determinism.py determinism, slips included.)
# - the [rpyc] variants of test_ev3_backend.py: the same Ev3Robot code as the [local]
#   variants, each call a network round trip; the link-lost paths of
#   backends/ev3/robot.py stay covered by test_ev3_link.py and test_ev3_devices.py, which
#   are kept but for the CLI race and the brick server's own tests (it is no target).
# - test_trials.py and test_docs.py (many seeded runs; `trials --jobs 2` starts worker
#   processes with multiprocessing's spawn, which under mutmut re-runs mutmut itself, so
#   they fail there whatever the mutant), test_pictures.py (matplotlib),
#   test_loader_fuzz.py and test_input_fuzz.py (hypothesis fuzzing of the loaders):
#   seconds each, and none of them asserts anything about these files that the unit
#   tests do not.
# - test_architecture.py: reads the checkout's layout (behaviours/ at the top), which the
#   staged wheel layout does not have; it checks imports, not behaviour.
# - test_ev3_faults.py, test_latency_proxy.py, test_sim_brick.py, and the agent's tests and
#   [agent] variants: the agent and `mazebot run` run in processes of their own, in real
#   time; the [local] variants run the same robot and the agent's Brick in-process.
IGNORED=(test_cli test_wheel test_benchmarks test_trials test_docs test_pictures test_loader_fuzz
  test_input_fuzz test_architecture test_ev3_faults test_latency_proxy test_sim_brick)
# Substrings of the names of the tests left out (pytest -k):
DESELECTED=(rpyc agent subprocess fresh_process brick_server brick_dies exits_130
  whose_node_hangs)

fail() {
  echo "mutation.sh: $*" >&2
  exit 2
}

quoted() { printf '"%s", ' "$@" | sed 's/, $//'; }

# Checkout paths -> the staged files, as globs for mutmut's only_mutate (into `globs`).
staged_globs() {
  local target staged
  globs=()
  for target in "$@"; do
    target="${target%/}"
    [ -e "$root/$target" ] || fail "no such file in the checkout: $target"
    case "$target" in
      behaviours | behaviours/* | backends | backends/*) staged="mazebot/$target" ;;
      mazebot/*) staged="$target" ;;
      *) fail "$target is not part of the mazebot package" ;;
    esac
    if [ -d "$root/$target" ]; then
      globs+=("$staged/*.py")
    else
      globs+=("$staged")
    fi
  done
}

# The staging directory: the package as the wheel lays it out, and the rest of the
# checkout beside it (not .git, the venv, caches or build output), from the commit
# MUTATION_REV (default HEAD: the numbers belong to a commit, whatever else is being
# edited in the checkout), or from the working tree as it is with MUTATION_REV=worktree.
stage() {
  local src entry name sha
  rm -rf "$work"
  mkdir -p "$work"
  if [ "$rev" = worktree ]; then
    src="$root"
    described="staged the working tree of $root"
  else
    sha="$(git -C "$root" rev-parse --verify "$rev^{commit}")" || fail "no such commit: $rev"
    src="$work/checkout"
    mkdir -p "$src"
    git -C "$root" archive "$sha" | tar -x -C "$src"
    described="staged $rev ($sha)"
  fi
  "$src/.ci/stage" "$work"
  copied=()
  for entry in "$src"/* "$src"/.ci; do
    name="$(basename "$entry")"
    case "$name" in
      mazebot | behaviours | backends | checkout | build | out | *.egg-info) continue ;;
    esac
    cp -r "$entry" "$work/$name"
    [ "$name" = pyproject.toml ] || copied+=("$name")
  done
  find "$work" \( -name __pycache__ -o -name .pytest_cache -o -name .hypothesis \) -prune \
    -exec rm -rf {} +
}

configure() {
  local ignored
  grep -q '^\[tool\.mutmut\]' "$work/pyproject.toml" &&
    fail "pyproject.toml has a [tool.mutmut] table; this script writes its own"
  {
    echo
    echo "# Written by benchmarks/mutation.sh for this staging directory only."
    echo "[tool.mutmut]"
    echo "debug = $([ -n "${MUTMUT_DEBUG:-}" ] && echo true || echo false)"
    echo "# All of mazebot is copied to mutants/ (so that the package imports whole); only"
    echo "# the targets are mutated."
    echo 'source_paths = ["mazebot"]'
    echo "only_mutate = [$(quoted "${globs[@]}")]"
    echo "also_copy = [$(quoted "${copied[@]}" mutation_plugin.py)]"
    echo 'pytest_add_cli_args = ["-p", "no:cacheprovider", "-p", "mutation_plugin"]'
    echo "# Each mutant's tests import mazebot afresh with the mutant switched on, so that"
    echo "# functions called while a module loads (timeout_port in a class body) run"
    echo "# mutated too; the fork server preloads only third-party modules."
    echo 'process_isolation = "forkserver"'
    echo 'forkserver_warmup = "import"'
    echo "preload_modules_file = \"$work/preload_modules.txt\""
    echo 'pytest_add_cli_args_test_selection = ['
    echo '  "tests",'
    for ignored in "${IGNORED[@]}"; do
      echo "  \"--ignore=tests/$ignored.py\","
    done
    echo "  \"-k\", \"not ($(printf '%s or ' "${DESELECTED[@]}" | sed 's/ or $//'))\","
    echo ']'
  } >>"$work/pyproject.toml"

  printf '%s\n' pytest hypothesis py_trees pymunk yaml rpyc jsonschema \
    ev3dev2.motor ev3dev2.sensor.lego matplotlib.pyplot PIL.Image >"$work/preload_modules.txt"

  cat >"$work/mutation_plugin.py" <<'EOF'
"""pytest plugin of benchmarks/mutation.sh, loaded in every pytest run mutmut makes.

1. The tests must import mazebot from mutants/, not from the checkout.
2. Functions that run while a module loads (timeout_port in the class bodies of the
   actions; controls' _composite and _decorator, which build CONTROLS) are charged by
   mutmut's stats run to the first test only, as if no other test depended on them. This
   plugin charges them to every test, so their mutants meet the whole suite.
"""

import importlib
import os
from pathlib import Path

import pytest

TARGETS = (
    "mazebot.behaviours",
    "mazebot.runner",
    "mazebot.controls",
    "mazebot.backends.sim.referee",
    "mazebot.backends.ev3.robot",
)
_loaded: frozenset = frozenset()


def pytest_sessionstart(session: pytest.Session) -> None:
    if os.environ.get("MUTANT_UNDER_TEST") == "stats":
        # mutmut keeps its mode in-process too; a child process (a test running mazebot
        # in a subprocess) then runs unmutated, instead of recording calls no one reads.
        del os.environ["MUTANT_UNDER_TEST"]
    here = Path.cwd().resolve()  # mutmut runs pytest in mutants/
    for name in ("mazebot", "mazebot.behaviours", "mazebot.backends", *TARGETS):
        where = Path(str(importlib.import_module(name).__file__)).resolve()
        if here.name != "mutants" or here not in where.parents:
            raise pytest.UsageError(f"{name} comes from {where}, not from {here}")


def pytest_collection_finish(session: pytest.Session) -> None:
    global _loaded
    from mutmut.state import state

    _loaded = frozenset(state()._stats)  # in the stats run: what ran while modules loaded


@pytest.hookimpl(tryfirst=True)  # before mutmut's own teardown hook collects the calls
def pytest_runtest_teardown(item: pytest.Item) -> None:
    if _loaded:
        from mutmut.state import state

        state()._stats.update(_loaded)
EOF
}

# CI=1: the property tests replay their fixed examples (tests/conftest.py), so a mutant is
# killed or not the same way every run. mutmut redraws its progress line with carriage
# returns; the filter keeps one line every 50 mutants.
run_mutmut() {
  local status
  cd "$work"
  echo "mutation.sh: $described in $work; mutating ${globs[*]}"
  set +e
  CI=1 "$mutmut" run --max-children "$children" 2>&1 | tr '\r' '\n' | awk '
    /^(⠋|⠙|⠹|⠸|⠼|⠴|⠦|⠧|⠇|⠏) / {
      if (match($0, /[0-9]+\/[0-9]+/)) {
        split(substr($0, RSTART, RLENGTH), n, "/")
        if (n[1] != last && (n[1] % 50 == 0 || n[1] == n[2])) { print; last = n[1] }
      }
      next
    }
    { print; fflush() }'
  status="${PIPESTATUS[0]}"
  set -e
  if [ "$status" != 0 ]; then
    echo "mutation.sh: mutmut failed (exit $status); MUTMUT_DEBUG=1 shows the pytest output" >&2
    exit "$status"
  fi
}

report() {
  [ -d "$work/mutants" ] || fail "no mutation run in $work"
  cd "$work"
  "$python" - "${globs[@]}" <<'EOF'
import fnmatch
import json
import sys
from pathlib import Path

from mutmut.stats import status_by_exit_code

TARGET = 0.90
# Killed: the tests failed; or pytest's exit 2 (mutmut says "check was interrupted by
# user", but no one is there to press Ctrl-C): a KeyboardInterrupt escaped the tests, as
# it does from a mutant of the runner's signal handling; or a "suspicious" negative code,
# the tests' process dying of a signal (SIGALRM, when a mutant leaves the runner's alarm
# set without its handler). A timeout (or "segfault": mutmut's CPU limit killed the
# process) is counted apart, and as killed too.
KILLED = ("killed", "check was interrupted by user", "crashed")
TIMEOUT = ("timeout", "segfault")


def status(code):
    found = status_by_exit_code[code]
    return "crashed" if found == "suspicious" and code is not None and code < 0 else found


globs = sys.argv[1:]
rows, survivors = [], []
for meta in sorted(Path("mutants/mazebot").rglob("*.py.meta")):
    staged = str(meta.relative_to("mutants"))[: -len(".meta")]
    if not any(fnmatch.fnmatch(staged, g) for g in globs):
        continue
    codes = json.loads(meta.read_text())["exit_code_by_key"]
    statuses = {name: status(code) for name, code in codes.items()}
    if not statuses:
        continue
    killed = sum(s in KILLED for s in statuses.values())
    timeout = sum(s in TIMEOUT for s in statuses.values())
    survivors += [(n, s) for n, s in statuses.items() if s not in KILLED + TIMEOUT]
    parts = Path(staged).parts[1:]  # as in the checkout: behaviours/ and backends/ at the top
    shown = "/".join(parts) if parts[0] in ("behaviours", "backends") else staged
    rows.append((shown, len(statuses), killed, timeout, len(statuses) - killed - timeout))

if not rows:
    sys.exit("mutation.sh: no mutants were made")
print()
def line(name, n, killed, timeout, survived):
    rate = (killed + timeout) / n
    verdict = "PASS" if rate >= TARGET else "MISS"
    print(f"{name:<28} {n:>8} {killed:>7} {timeout:>8} {survived:>9} {rate:>7.1%}  {verdict}")
    return rate


print(f"{'file':<28} {'mutants':>8} {'killed':>7} {'timeout':>8} {'survived':>9} {'rate':>7}")
for row in rows:
    line(*row)
total = [sum(r[i] for r in rows) for i in range(1, 5)]
rate = line("total", *total)
print("(the rate counts a timeout, the tests hanging until mutmut's limit, as killed;")
print(" survived counts every mutant no test failed for, also those no test ran)")
print(f"{'PASS' if rate >= TARGET else 'MISS'}: {rate:.1%} of mutants killed in total (target {TARGET:.0%})")
if survivors:
    print(f"\nsurvivors ({len(survivors)}; docs/testing.md says which cannot change behaviour):")
    for name, how in sorted(survivors):
        print(f"  {name}: {how}")
EOF
}

main() {
  root="$(cd "$(dirname "$0")/.." && pwd)"
  python="${PYTHON:-$root/.venv/bin/python}"
  mutmut="$(dirname "$python")/mutmut"
  children="${MUTMUT_MAX_CHILDREN:-2}"
  work="$(realpath -m "${MUTATION_DIR:-${TMPDIR:-/tmp}/mazebot-mutation}")"
  rev="${MUTATION_REV:-HEAD}"
  local mode=run
  case "${1:-}" in
    --report | --resume)
      mode="${1#--}"
      shift
      ;;
  esac
  (($#)) || set -- "${TARGETS[@]}"
  [ -x "$mutmut" ] || fail "no mutmut at $mutmut (pip install mutmut==3.8.1)"
  case "$work/" in "$root"/*) fail "MUTATION_DIR must be outside the checkout" ;; esac
  staged_globs "$@"
  case "$mode" in
    run)
      stage
      configure
      run_mutmut
      ;;
    resume)  # mutmut keeps each mutant's result: it tests those not yet tested
      [ -f "$work/mutation_plugin.py" ] || fail "no mutation run to resume in $work"
      described="resuming the run"
      run_mutmut
      ;;
  esac
  report
}

main "$@"  # the whole file is read before this line runs: editing it mid-run is safe
