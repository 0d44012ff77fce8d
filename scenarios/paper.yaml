# The maze of the paper (Rakhmanov et al.) as a mock run, for the hill-climbing tree.
# Each segment is one corridor: the front reading falls 1 cm per cm driven (rises again
# when the robot backs off), the open side reads 60 cm and the wall side 12 cm, so the
# larger side is the way on. A segment ends when the robot has turned 80 degrees.
# Six corridors (3 right turns, 3 left), a last stretch to the exit, then open space.
description: The paper's maze, six turns (R L L R L R), then out of the maze.
segments:
  - sensors: {front: {start_cm: 60}, left: 12, right: 60}  # 1: turn right
  - sensors: {front: {start_cm: 45}, left: 60, right: 12}  # 2: turn left
  - sensors: {front: {start_cm: 70}, left: 60, right: 12}  # 3: turn left
  - sensors: {front: {start_cm: 40}, left: 12, right: 60}  # 4: turn right
  - sensors: {front: {start_cm: 55}, left: 60, right: 12}  # 5: turn left
  - sensors: {front: {start_cm: 50}, left: 12, right: 60}  # 6: turn right
  - sensors: {front: 255, left: 12, right: 12}             # 7: the way out, 2 s long
    ends_after_s: 2
  - sensors: {}                                            # out: nothing in range
