# Wall following, cell by cell: the hand rule as a Fallback over the map's walls.
description: Shared subtrees of the wall follower and Pledge.

include: [cell_motion.yaml]

params:
  move: HandRule                 # the subtree that chooses and makes each move

trees:
  HandRule:                      # keep a hand on the wall: its side if open, else on
    Fallback:
      - Sequence:
          - SubTree: {id: OpenAt, _autoremap: true, side: hand}
          - SubTree: {id: TurnAndDrive, _autoremap: true, to: hand}
      - SubTree: {id: AheadOrAway, _autoremap: true}

  AheadOrAway:                   # straight on if open, else the other side, else back
    Fallback:
      - Sequence:
          - SubTree: {id: OpenAt, _autoremap: true, side: front}
          - SubTree: {id: DriveOn, _autoremap: true}
      - Sequence:
          - SubTree: {id: OpenAt, _autoremap: true, side: away}
          - SubTree: {id: TurnAndDrive, _autoremap: true, to: away}
      - SubTree: {id: TurnAndDrive, _autoremap: true, to: back}

  Cells:                         # until the goal: sense the cell, then make the move $move
    ReactiveFallback:
      - AtGoal
      - KeepRunningUntilFailure:
          Sequence:
            - SenseWalls
            - SubTree: {id: $move, _autoremap: true}
