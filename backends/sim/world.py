"""The pymunk world: a space without gravity and the maze's walls as static segments.

Units inside the simulator are the maze's: centimetres, seconds, kilograms (so a force is
in kg cm/s^2, a hundredth of a newton).
"""

from __future__ import annotations

import pymunk

from mazebot.maze import Maze

WALL_CATEGORY = 0b01
ROBOT_CATEGORY = 0b10
WALLS_ONLY = pymunk.ShapeFilter(mask=WALL_CATEGORY)
"""The filter for sensor rays: they see walls, never the robot."""

COLLISION_SLOP_CM = 0.02  # pymunk's default (0.1 unit) would be 1 mm of overlap at cm scale
WALL_FRICTION = 0.3  # guess: the robot's plastic sliding on wood


def build_space(maze: Maze) -> pymunk.Space:
    """A space holding the maze's walls, in the maze's order (so runs are reproducible)."""
    space = pymunk.Space()
    space.gravity = (0.0, 0.0)
    space.collision_slop = COLLISION_SLOP_CM
    radius = maze.wall_thickness_cm / 2.0
    for wall in maze.walls:
        shape = pymunk.Segment(space.static_body, (wall.x1, wall.y1), (wall.x2, wall.y2), radius)
        shape.friction = WALL_FRICTION
        shape.elasticity = 0.0
        shape.filter = pymunk.ShapeFilter(categories=WALL_CATEGORY)
        space.add(shape)
    return space
