# Includes sensing_lib.yaml and overrides its parameter (tests/test_tree_language.py).
include: [sensing_lib.yaml]

params:
  margin_cm: 2      # overrides the library's 5

main: Main

trees:
  Main:
    SubTree: {id: SideIsOpen, side: left}
