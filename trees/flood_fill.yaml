# Flood fill, the micromouse algorithm. The flood gives every cell its distance in cells to
# a target over the walls seen so far, unknown walls counted open; at each cell the robot
# senses the walls, floods again if it saw a new one, and moves to the neighbour one step
# closer: straight on first, then left, right, back. Phases: explore to the goal; explore
# back to the start and on to the goal again (up to $prove_legs round trips) until the
# shortest path is proven (no unknown wall could make a shorter one); return to the start
# by known cells; then a speed run from the start along the shortest known path (unknown
# walls counted walls), each straight stretch one drive, at $run_speed_cm_s. The tree ends
# its own run (ends_own_run): reaching the goal the first time does not end it. Loops are
# checked at each cell, not reactively, so a tick costs what the wall follower's does.
# Toward an exit (goal: exit) the flood starts outside, beyond every boundary side not seen
# to be a wall, and the run ends where the robot leaves the maze.
# docs/algorithms.md shows it at work.
description: Flood fill with exploration back to the start and a speed run.

include: [lib/cell_motion.yaml]

ends_own_run: true       # the goal's first arrival does not end the run: the tree's success does

params:
  run_speed_cm_s: 30     # the speed run's cruising speed
  run_turn_speed_deg_s: 90
  prove_legs: 4          # round trips start to goal to prove the path, at most

main: FloodFill

trees:
  FloodFill:
    Sequence:
      - SubTree: {id: StartCells, _autoremap: true}
      - SubTree: {id: Explore, _autoremap: true, target: $goal, unknown: open}
      - SubTree: {id: Prove, _autoremap: true}
      - SubTree: {id: Explore, _autoremap: true, target: $start_cell, unknown: wall}
      - SubTree: {id: SpeedRun, _autoremap: true}

  Prove:                         # round trips start to goal until the shortest path is
    ForceSuccess:                # proven (else the speed run takes the shortest known)
      RetryUntilSuccessful:
        num_attempts: $prove_legs
        child:
          Sequence:
            - SubTree: {id: ExploreUntilProven, _autoremap: true, target: $start_cell}
            - SubTree: {id: ExploreUntilProven, _autoremap: true, target: $goal}
            - PathProven: {start: $start_cell, goal: $goal}

  Explore:                       # to `target`: at each cell, unless there, a step downhill
    Sequence:
      - Flood: {target: "{target}", unknown: "{unknown}"}
      - Fallback:
          - KeepRunningUntilFailure:
              Sequence:
                - Inverter: AtTarget
                - SubTree: {id: Step, _autoremap: true}
          - AtTarget             # the loop ended there, else it found no way on

  ExploreUntilProven:            # Explore, unknown walls open, until there or proven
    Sequence:
      - Flood: {target: "{target}", unknown: open}
      - Fallback:
          - KeepRunningUntilFailure:
              Sequence:
                - Inverter:
                    Fallback:
                      - AtTarget
                      - PathProven: {start: $start_cell, goal: $goal}
                - SubTree: {id: Step, _autoremap: true, unknown: open}
          - AtTarget
          - PathProven: {start: $start_cell, goal: $goal}

  Step:                          # sense the cell, flood again if a wall is new, move downhill
    Sequence:
      - SenseWalls
      - Flood: {target: "{target}", unknown: "{unknown}"}
      - SubTree: {id: StepDownhill, _autoremap: true}

  StepDownhill:                  # one cell toward the lowest neighbour: ahead first
    Fallback:
      - Sequence:
          - Downhill: {side: front}
          - SubTree: {id: DriveOn, _autoremap: true}
      - Sequence:
          - Downhill: {side: left}
          - SubTree: {id: TurnAndDrive, _autoremap: true, to: left}
      - Sequence:
          - Downhill: {side: right}
          - SubTree: {id: TurnAndDrive, _autoremap: true, to: right}
      - Sequence:
          - Downhill: {side: back, seen: true}
          - SubTree: {id: TurnAndDrive, _autoremap: true, to: back}
      - Sequence:                # behind, unseen (the start's back, in an exit maze):
          - Downhill: {side: back}  # face it; the next step senses it
          - TurnTo: {to: back, hand: $hand, speed_deg_s: $turn_speed_deg_s, check: $check_turns}

  SpeedRun:                      # from the start along the shortest known path, fast
    Sequence:
      - Flood: {target: $goal, unknown: wall}
      - Fallback:
          - KeepRunningUntilFailure:
              Sequence:
                - Inverter: AtTarget
                - Fallback:
                    - Sequence:  # the whole straight stretch ahead in one drive
                        - DownhillCells: {cells: "{run_cells}"}
                        - DriveCells: {cells: "{run_cells}", speed_cm_s: $run_speed_cm_s}
                    - Sequence:
                        - Downhill: {side: left}
                        - TurnTo: {to: left, speed_deg_s: $run_turn_speed_deg_s, check: $check_turns}
                    - Sequence:
                        - Downhill: {side: right}
                        - TurnTo: {to: right, speed_deg_s: $run_turn_speed_deg_s, check: $check_turns}
                    - Sequence:
                        - Downhill: {side: back}
                        - TurnTo: {to: back, hand: $hand, speed_deg_s: $run_turn_speed_deg_s, check: $check_turns}
          - AtTarget
