# Cell-by-cell motion for maze algorithms: start the map, sense a cell's walls, turn and
# drive one cell. A library of subtrees (include it); each SubTree that uses them shares
# the map and the pose (`_autoremap: true`).
description: Shared subtrees that move a robot cell by cell and keep its map.

params:
  # The maze, as a contest robot is told it. A run with a maze file (the simulator) fills
  # these from the maze (docs/algorithms.md); on a robot give them with --set.
  maze_size: 16x16       # columns x rows (the classic contest's)
  cell_cm: 18            # post centre to post centre (the classic contest's)
  wall_cm: 1.2           # wall thickness (the classic contest's)
  start_cell: "0,0"      # the south-west corner (the contest's start)
  start_heading: north
  goal: centre           # exit, centre, or cells such as "7,7 7,8"
  # How it moves:
  hand: left             # the side `hand` means in TurnTo and WallAt
  cell_speed_cm_s: 20
  turn_speed_deg_s: 90
  check_turns: false     # true: each turn is checked by the sensors and completed if short

trees:
  StartCells:                    # the pose at the start, and an empty map
    StartMap:
      size: $maze_size
      cell_cm: $cell_cm
      wall_cm: $wall_cm
      start: $start_cell
      heading: $start_heading
      goal: $goal

  DriveOn:                       # one cell straight on
    DriveCells: {speed_cm_s: $cell_speed_cm_s}

  TurnAndDrive:                  # turn to the side `to` (left, right, back, hand, away), then one cell
    Sequence:
      - TurnTo:
          to: "{to}"
          hand: $hand
          speed_deg_s: $turn_speed_deg_s
          check: $check_turns
          sweep_deg: 180       # a back turn that slips is short by up to 135 degrees
          agree_share: 0.67    # two thirds agreeing before the turn: a turn's few seconds count
      - DriveCells: {speed_cm_s: $cell_speed_cm_s}

  OpenAt:                        # the side `side` has no wall
    Inverter:
      WallAt: {side: "{side}", hand: $hand}
