# The wall follower: keep one hand on the wall, cell by cell. At each cell it senses the
# walls into its map, then takes the hand's side if it is open, else goes straight on, else
# takes the other side, else turns back. It escapes any maze whose walls all join the outer
# wall (a perfect maze, for one), and gives up when it comes into a cell the same way twice:
# round an island it would go for ever. docs/algorithms.md shows it at work.
description: Wall follower (left or right hand), cell by cell, with a map on the blackboard.

include: [lib/wall_following.yaml]

params:
  hand: left             # left or right: the hand kept on the wall
  move: FollowWall

main: WallFollower

trees:
  WallFollower:
    Sequence:
      - SubTree: {id: StartCells, _autoremap: true}
      - SubTree: {id: Cells, _autoremap: true}

  FollowWall:
    Sequence:
      - Inverter:                # here before with this heading: the rule goes round for ever
          Visited: {side: here, same_heading: true, times: 2}
      - SubTree: {id: HandRule, _autoremap: true}
