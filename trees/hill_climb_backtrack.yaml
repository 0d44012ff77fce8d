# The paper's hill climber with backtracking, for mazes with dead ends (the paper's
# conclusion asks for it). It climbs as in hill_climb.yaml; at a wall where the front,
# the left and the right all read short it is in a dead end: it turns around, drives back
# until a side opens up (the junction it came through), lines up with that side road and
# takes it: the branch it did not take. Built from hill_climb.yaml's subtrees, with the
# library's existing nodes only.
description: Hill climbing with backtracking out of dead ends.

include: [hill_climb.yaml]

params:
  short_cm: 25         # a side closer than this is a wall (a 30 cm road reads about 15)
  open_cm: 40          # a side farther than this is a road: the junction
  junction_ahead_cm: 14  # from where a side sensor sees the road open to the middle of it
  search_cm: 240       # give up driving back after this far (the board's length)

main: HillClimbBacktrack

trees:
  HillClimbBacktrack:
    Sequence:
      - ReactiveFallback:
          - OutOfMaze: {for_s: $open_for_s}
          - KeepRunningUntilFailure:
              SubTree: {id: ClimbOrBacktrack}
      - DriveDistance: {distance_cm: $clear_cm, speed_cm_s: $speed_cm_s}

  ClimbOrBacktrack:
    Sequence:
      - SubTree: {id: ApproachWall}              # from hill_climb.yaml
      - Fallback:
          - SubTree: {id: Backtrack}             # a dead end: back to the junction
          - SubTree: {id: TurnTowardLarger}      # from hill_climb.yaml

  Backtrack:
    Sequence:
      - SubTree: {id: DeadEnd}
      - Turn: {angle_deg: 180, speed_deg_s: $turn_speed_deg_s}
      - ForceSuccess:                            # back the way it came, until a side opens
          ReactiveSequence:
            - Inverter: {SensorAbove: {sensor: left, cm: $open_cm}}
            - Inverter: {SensorAbove: {sensor: right, cm: $open_cm}}
            - DriveDistance: {distance_cm: $search_cm, speed_cm_s: $speed_cm_s, timeout_s: 60}
      - DriveDistance: {distance_cm: $junction_ahead_cm, speed_cm_s: $speed_cm_s}
      - SubTree: {id: TurnTowardLarger}          # the open side: the branch not taken

  DeadEnd:                                       # front, left and right all short
    Sequence:
      - SensorBelow: {sensor: front, cm: $short_cm}
      - SensorBelow: {sensor: left, cm: $short_cm}
      - SensorBelow: {sensor: right, cm: $short_cm}
