# The paper's hill climber made robust against the two causes of its failures (Table 1 of
# Rakhmanov et al.: a sensor misread, an incomplete turn). The algorithm is the paper's:
# forward to a wall, stop, back off, turn 90 degrees toward the larger side distance.
# What changes is how it senses and turns:
#   - the front wall is judged on the median of its last readings, so one misread neither
#     stops the robot early nor lets it drive on;
#   - the sides are compared on medians over half a second, and compared again before the
#     robot commits to a side (two measurements that disagree are measured again);
#   - each turn is checked by the sensors (TurnChecked): the wall that was ahead should now
#     be beside the robot, where it was predicted; a turn whose wheels turned 90 degrees but
#     whose body did not is completed by turning on until that sensor is square to the wall.
description: The paper's hill climber with filtered readings, re-measured decisions and checked turns.

include: [hill_climb.yaml]  # the paper's numbers (its params) and its trees, for reference

params:
  median_s: 0.3     # not in the paper: the front is the median of the last 0.3 s (3 readings)
  stop_cm: 12       # the median lags the last reading by about 0.15 s (2 cm at 15 cm/s):
                    # a median of 12 cm stops the robot where the paper's 10 cm reading did
  compare_s: 0.5    # not in the paper: each side comparison is the median of 0.5 s (5 readings)

main: RobustClimb

trees:
  RobustClimb:                           # the paper's loop, as HillClimb, with the steps below
    Sequence:
      - ReactiveFallback:
          - OutOfMaze: {for_s: $open_for_s}  # every sensor reads open space: out
          - KeepRunningUntilFailure:     # otherwise climb, one wall after another
              Sequence:
                - SubTree: {id: FilteredApproach}
                - SubTree: {id: CheckedTurnTowardLarger}
      - DriveDistance: {distance_cm: $clear_cm, speed_cm_s: $speed_cm_s}  # and drive clear

  FilteredApproach:                      # forward to 10 cm (the front's median), stop, back off 5 cm
    Sequence:
      - DriveParallelUntil: {sensor: front, below_cm: $stop_cm, speed_cm_s: $speed_cm_s, median_s: $median_s}
      - Stop
      - DriveDistance: {distance_cm: -$backoff_cm, speed_cm_s: $speed_cm_s}

  CheckedTurnTowardLarger:               # the larger side, measured twice; a checked turn toward it
    Fallback:
      - Sequence:
          - MedianGreater: {sensor: left, other: right, for_s: $compare_s}
          - MedianGreater: {sensor: left, other: right, for_s: $compare_s}  # re-measured
          - TurnChecked: {angle_deg: $turn_deg, speed_deg_s: $turn_speed_deg_s}
      - Sequence:
          - MedianGreater: {sensor: right, other: left, for_s: $compare_s}
          - MedianGreater: {sensor: right, other: left, for_s: $compare_s}  # re-measured
          - TurnChecked: {angle_deg: -$turn_deg, speed_deg_s: $turn_speed_deg_s}
      - TurnChecked: {angle_deg: -$turn_deg, speed_deg_s: $turn_speed_deg_s}  # a tie: right, as the paper
