# The paper's hill climber with backtracking, cell by cell (the paper's conclusion asks for
# "an algorithm with backtracking options" for mazes with dead ends and loops). It keeps
# the paper's preference: straight on while the road ahead is open, and at a wall the side
# that reads the larger distance (SensorGreater, as in hill_climb.yaml) first. It remembers
# on the blackboard map every passage it has crossed (Trémaux's marks, lib/passages.yaml):
# it takes a passage it has not tried, by that preference; from a dead end of any shape,
# or into a cell it has seen before by a new passage (a loop), it turns back; out of a
# branch that failed it takes the next untried one, and never a passage twice tried. In
# effect a depth-first search in the paper's order: where the paper's tree escapes, it
# takes the same route. docs/algorithms.md shows it.
description: "Hill climbing with backtracking: the paper's preference, junctions and branches remembered."

include: [lib/passages.yaml]

params:
  move: ClimbOrBacktrack

main: HillClimbBacktrack

trees:
  HillClimbBacktrack:
    Sequence:
      - SubTree: {id: StartCells, _autoremap: true}
      - SubTree: {id: MarkedCells, _autoremap: true}

  ClimbOrBacktrack:
    Fallback:
      - SubTree: {id: BackFromOldCell, _autoremap: true}          # a loop closed: back
      - SubTree: {id: AheadIfMarksBelow, _autoremap: true, below: 1}  # the road ahead, untried
      - Sequence:                                                 # the larger side first: left ...
          - SensorGreater: {sensor: left, other: right}
          - SubTree: {id: TurnIfMarksBelow, _autoremap: true, side: left, below: 1}
      - SubTree: {id: TurnIfMarksBelow, _autoremap: true, side: right, below: 1}  # ... or right
      - SubTree: {id: TurnIfMarksBelow, _autoremap: true, side: left, below: 1}
      - SubTree: {id: Retrace, _autoremap: true}                  # every branch tried: back
