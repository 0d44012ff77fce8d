# The Pledge algorithm: head one way (the start heading) until a wall, then follow the wall
# with the hand, counting turns (left +1, right -1), and leave it again when the count is
# back to 0, facing the first way. Unlike a wall follower it escapes from an island (a wall
# not joined to the outer wall) to an exit in the outer wall. docs/algorithms.md shows it.
description: "Pledge: straight on, or wall following until every turn is unwound."

include: [lib/wall_following.yaml]

params:
  hand: right            # the hand kept on the wall while the count is not 0
  move: PledgeMove

main: Pledge

trees:
  Pledge:
    Sequence:
      - SubTree: {id: StartCells, _autoremap: true}
      - SubTree: {id: Cells, _autoremap: true}

  PledgeMove:
    Fallback:
      - Sequence:                # every turn unwound: straight on, or turn off the wall ahead
          - TurnCount: {equals: 0}
          - SubTree: {id: AheadOrAway, _autoremap: true}
      - SubTree: {id: HandRule, _autoremap: true}
