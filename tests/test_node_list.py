"""The `core` entry point's NODES is every node class of behaviours/, so the list cannot
drift from the code (Nav2's hand-kept node list did)."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import mazebot.behaviours as behaviours

from mazebot.node import Leaf


def node_classes() -> set[type[Leaf]]:
    """The leaf classes defined in behaviours/, but for the bases that only serve others
    (no ports of their own, and another class built on them: Action, ByOdometry ...)."""
    found = set()
    for module_info in pkgutil.iter_modules(behaviours.__path__):
        module = importlib.import_module(f"{behaviours.__name__}.{module_info.name}")
        for value in vars(module).values():
            leaf = inspect.isclass(value) and issubclass(value, Leaf)
            if leaf and value.__module__ == module.__name__:
                found.add(value)
    bases = {c for c in found if "ports" not in vars(c) and any(c in d.__mro__[1:] for d in found)}
    return found - bases


def test_nodes_lists_every_node_class_of_behaviours_once() -> None:
    assert len(set(behaviours.NODES)) == len(behaviours.NODES)
    assert set(behaviours.NODES) == node_classes()


def test_the_bases_left_out_are_the_abstract_ones() -> None:
    every = {c.__name__ for c in node_classes()}
    assert {"Stop", "DriveUntil", "DriveParallelUntil", "TurnChecked"} <= every
    assert not {"Action", "ByOdometry", "Condition", "MapCondition", "TurnInPlace"} & every
