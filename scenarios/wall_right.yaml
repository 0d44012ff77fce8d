# One wall ahead: a wall 12 cm to the left, open to the right (40 cm). The robot should
# turn right; after the turn and a short way out it is in the open (every sensor reads 255).
description: A wall ahead, the way on is to the right.
segments:
  - sensors: {front: {start_cm: 40}, left: 12, right: 40}
  - sensors: {front: 255, left: 12, right: 12}  # a short way out after the turn
    ends_after_s: 1
  - sensors: {}
