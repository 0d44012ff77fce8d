# One wall ahead: open to the left (40 cm), a wall 12 cm to the right. The robot should
# turn left; after the turn and a short way out it is in the open (every sensor reads 255).
description: A wall ahead, the way on is to the left.
segments:
  - sensors: {front: {start_cm: 40}, left: 40, right: 12}
  - sensors: {front: 255, left: 12, right: 12}  # a short way out after the turn
    ends_after_s: 1
  - sensors: {}
