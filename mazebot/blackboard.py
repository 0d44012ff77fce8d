"""A blackboard for one run, on py_trees' blackboard but in a namespace of its own.

py_trees keeps one global blackboard per process. Each run gets a fresh namespace and
removes every entry it made when it closes, so nothing leaks from one run to the next.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping
from typing import Any

import py_trees

_run_numbers = itertools.count(1)
_MISSING = object()


class RunBlackboard:
    """The entries one run may read and write, by name."""

    def __init__(self, keys: Iterable[str], initial: Mapping[str, Any] | None = None) -> None:
        self.namespace = f"/mazebot/run{next(_run_numbers)}"
        self._prefix = self.namespace + "/"
        self.client = py_trees.blackboard.Client(name=self.namespace, namespace=self.namespace)
        self.keys = tuple(sorted(set(keys)))
        self.closed = False
        for key in self.keys:
            self.client.register_key(key, access=py_trees.common.Access.WRITE)
        for key, value in (initial or {}).items():
            self.client.set(key, value)

    def get(self, key: str) -> Any:
        """An entry's value: read from py_trees' storage, as the client would (it costs a
        tenth of a tick of a cell-by-cell tree through the client); KeyError if none."""
        value = py_trees.blackboard.Blackboard.storage.get(self._prefix + key, _MISSING)
        if value is _MISSING:
            return self.client.get(key)  # py_trees' own error for an entry with no value
        return value

    def set(self, key: str, value: Any) -> None:
        self.client.set(key, value, overwrite=True)

    def exists(self, key: str) -> bool:
        return self._prefix + key in py_trees.blackboard.Blackboard.storage

    def snapshot(self) -> dict[str, Any]:
        """Every entry that has a value, for the trace: read from py_trees' storage at once,
        since through the client each read costs what a tick of a small tree does."""
        storage, prefix = py_trees.blackboard.Blackboard.storage, self._prefix
        found = ((key, storage.get(prefix + key, _MISSING)) for key in self.keys)
        return {key: value for key, value in found if value is not _MISSING}

    def close(self) -> None:
        """Forget this run's entries and the client, leaving the global blackboard as found."""
        if self.closed:
            return
        self.closed = True
        self.client.unregister(clear=True)
        prefix = self.namespace + "/"
        for key in [k for k in py_trees.blackboard.Blackboard.storage if k.startswith(prefix)]:
            del py_trees.blackboard.Blackboard.storage[key]
