# Passage marks, Trémaux's chalk, cell by cell: each move marks the passage it crossed on
# the map (MarkPassage), and the moves choose by the marks (Marks). A library of subtrees
# shared by trees/tremaux.yaml and trees/hill_climb_backtrack.yaml; each SubTree that uses
# them shares the map and the pose (`_autoremap: true`).
description: Shared subtrees of the trees that mark passages (Trémaux, the backtracking hill climber).

include: [cell_motion.yaml]

params:
  move: MarkedMove               # the subtree that chooses and makes each move

trees:
  MarkedCells:                   # until the goal: sense the cell, make the move $move, mark the passage crossed
    ReactiveFallback:
      - AtGoal
      - KeepRunningUntilFailure:
          Sequence:
            - SenseWalls
            - SubTree: {id: $move, _autoremap: true}
            - MarkPassage: {side: back}

  BackFromOldCell:               # into a cell seen before by a new passage (marked once): back through it
    Sequence:
      - Visited: {side: here, times: 2}
      - Marks: {side: back, below: 2}
      - SubTree: {id: TurnAndDrive, _autoremap: true, to: back}

  AheadIfMarksBelow:             # straight on, into a passage of fewer marks than `below`
    Sequence:
      - SubTree: {id: OpenAt, _autoremap: true, side: front}
      - Marks: {side: front, below: "{below}"}
      - SubTree: {id: DriveOn, _autoremap: true}

  TurnIfMarksBelow:              # turn to the side `side`, into a passage of fewer marks than `below`
    Sequence:
      - SubTree: {id: OpenAt, _autoremap: true}
      - Marks: {side: "{side}", hand: $hand, below: "{below}"}
      - SubTree: {id: TurnAndDrive, _autoremap: true, to: "{side}"}

  Retrace:                       # no passage unmarked: one marked once (never one marked twice)
    Fallback:
      - SubTree: {id: AheadIfMarksBelow, _autoremap: true, below: 2}
      - SubTree: {id: TurnIfMarksBelow, _autoremap: true, side: left, below: 2}
      - SubTree: {id: TurnIfMarksBelow, _autoremap: true, side: right, below: 2}
      - SubTree: {id: TurnIfMarksBelow, _autoremap: true, side: back, below: 2}
