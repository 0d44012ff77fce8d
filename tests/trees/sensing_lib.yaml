# A subtree library for tests/test_tree_language.py: included by uses_sensing_lib.yaml.
description: Sensing subtrees that take the side to look at as a port.

params:
  margin_cm: 5      # the including file sets its own

trees:
  SideIsOpen:       # succeed when `side` reads farther than the front, by margin_cm
    SensorGreater: {sensor: "{side}", other: front, margin_cm: $margin_cm}
