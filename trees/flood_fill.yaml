# Flood fill, the micromouse algorithm. The flood gives every cell its distance in cells to
# a target over the walls seen so far, unknown walls counted open; at each cell the robot
# senses the walls, floods again if it saw a new one, and moves to the neighbour one step
# closer: straight on first, then left, right, back. Phases: explore to the goal; explore
# back to the start (and on to the goal again, up to $prove_legs round trips) until the
# shortest path is proven (no unknown wall could make a shorter one), then return to the
# start by known cells; then a speed run from the start along the
# shortest known path (unknown walls counted walls), straight stretches driven as one
# drive, at $run_speed_cm_s. The tree ends its own run: reaching the goal the first time
# does not end it (ends_own_run). docs/algorithms.md shows it at work.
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

  Prove:                         # explore back to the start and on to the goal, again and
    ForceSuccess:                # again, until the shortest path is proven (else run the
      RetryUntilSuccessful:      # shortest known)
        num_attempts: $prove_legs
        child:
          ReactiveFallback:
            - PathProven: {start: $start_cell, goal: $goal}
            - Sequence:
                - SubTree: {id: Explore, _autoremap: true, target: $start_cell, unknown: open}
                - SubTree: {id: Explore, _autoremap: true, target: $goal, unknown: open}
                - PathProven: {start: $start_cell, goal: $goal}

  Explore:                       # to `target`: sense, flood, one cell downhill, until there
    Sequence:
      - Flood: {target: "{target}", unknown: "{unknown}"}
      - ReactiveFallback:
          - AtTarget
          - KeepRunningUntilFailure:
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
          - Downhill: {side: back}
          - SubTree: {id: TurnAndDrive, _autoremap: true, to: back}

  SpeedRun:                      # from the start along the shortest known path, fast
    Sequence:
      - Flood: {target: $goal, unknown: wall}
      - ReactiveFallback:
          - AtTarget
          - KeepRunningUntilFailure:
              Fallback:
                - Sequence:      # the whole straight stretch ahead in one drive
                    - DownhillCells: {cells: "{run_cells}"}
                    - DriveCells: {cells: "{run_cells}", speed_cm_s: $run_speed_cm_s}
                - Sequence:
                    - Downhill: {side: left}
                    - TurnTo: {to: left, speed_deg_s: $run_turn_speed_deg_s}
                - Sequence:
                    - Downhill: {side: right}
                    - TurnTo: {to: right, speed_deg_s: $run_turn_speed_deg_s}
                - Sequence:
                    - Downhill: {side: back}
                    - TurnTo: {to: back, hand: $hand, speed_deg_s: $run_turn_speed_deg_s}
