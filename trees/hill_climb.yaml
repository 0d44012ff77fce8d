# The hill-climbing robot of Rakhmanov et al., "Experimentation on the motion of an
# obstacle avoiding robot" (Nile University of Nigeria), Figure 3, as a behaviour tree:
# drive straight; 10 cm from the front wall stop; back off 5 cm; compare the left and
# right distances; turn 90 degrees toward the larger (the "higher hill"); repeat until
# the robot is out of the maze.
description: The paper's hill climber; no dead ends or loops allowed.

# The paper's numbers (paraphrased, not quoted):
params:
  stop_cm: 10       # paper: when the front distance reaches 10 cm, the robot stops
  backoff_cm: 5     # paper: it then steps back a small distance, 5 cm, before deciding
  speed_cm_s: 15    # paper: the robot was programmed to go slowly so that it decides correctly;
                    # 15 cm/s (30 % of the EV3's top speed) gives the paper's escape time of
                    # about 37 s for its 350 cm route (Table 1; calibrated in docs/simulator.md)
  turn_deg: 90      # paper: it turns 90 degrees toward the side with the larger distance
  turn_speed_deg_s: 90  # not in the paper: one turn in about a second
  open_for_s: 0.3   # not in the paper: out of the maze when every sensor reads open space
                    # this long (a turn at a wall can lose every echo for a moment)
  clear_cm: 15      # not in the paper: then drive this far to leave the maze

main: HillClimb

trees:
  HillClimb:
    Sequence:
      - ReactiveFallback:
          - OutOfMaze: {for_s: $open_for_s}  # every sensor reads open space: out
          - KeepRunningUntilFailure:     # otherwise climb, one wall after another
              SubTree: {id: ClimbStep}
      - DriveDistance: {distance_cm: $clear_cm, speed_cm_s: $speed_cm_s}  # and drive clear

  ClimbStep:                             # one pass of the paper's loop
    Sequence:
      - SubTree: {id: ApproachWall}
      - SubTree: {id: TurnTowardLarger}

  ApproachWall:                          # forward to 10 cm, stop, back off 5 cm
    Sequence:
      - DriveUntil: {sensor: front, below_cm: $stop_cm, speed_cm_s: $speed_cm_s}
      - Stop
      - DriveDistance: {distance_cm: -$backoff_cm, speed_cm_s: $speed_cm_s}

  TurnTowardLarger:                      # hill climbing: the larger distance is the better state
    Fallback:
      - Sequence:
          - SensorGreater: {sensor: left, other: right}
          - Turn: {angle_deg: $turn_deg, speed_deg_s: $turn_speed_deg_s}
      - Turn: {angle_deg: -$turn_deg, speed_deg_s: $turn_speed_deg_s}
