"""The simulator's direct chipmunk calls answer exactly what pymunk's public calls answer."""

from __future__ import annotations

from pathlib import Path

import pymunk
from hypothesis import given, settings
from hypothesis import strategies as st
from mazebot.backends.sim.chipmunk import (
    RayCaster,
    angle_getter,
    angle_setter,
    stepper,
    velocity_setter,
)
from mazebot.backends.sim.world import WALLS_ONLY, build_space

from mazebot.maze import load_maze
from mazebot.profile import load_profile

ROOT = Path(__file__).resolve().parent.parent
PAPER_MAZE = load_maze(ROOT / "mazes" / "paper.yaml")
SPACE = build_space(PAPER_MAZE)
CAST = RayCaster(SPACE, WALLS_ONLY)
coordinate = st.floats(-50.0, 250.0, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(coordinate, coordinate, coordinate, coordinate)
def test_a_ray_meets_the_wall_pymunk_finds(x1: float, y1: float, x2: float, y2: float) -> None:
    hit = SPACE.segment_query_first((x1, y1), (x2, y2), 0.0, WALLS_ONLY)
    got = CAST.first((x1, y1), (x2, y2))
    if hit is None:
        assert got is None
    else:
        assert got == (hit.alpha, hit.normal.x, hit.normal.y)


def test_rays_that_miss_and_rays_that_hit_are_both_seen() -> None:
    """The property above sees both answers: a ray along a road, and one into a wall."""
    assert CAST.first((-40.0, -40.0), (-45.0, -45.0)) is None
    alpha, nx, ny = CAST.first((-40.0, 15.0), (300.0, 15.0)) or (None, None, None)
    assert alpha is not None and 0.0 < alpha < 1.0 and (nx, ny) == (-1.0, 0.0)


def test_the_filter_is_the_one_given() -> None:
    """A filter that sees no category finds nothing where walls are."""
    blind = RayCaster(SPACE, pymunk.ShapeFilter(mask=0))
    assert blind.first((-40.0, 15.0), (300.0, 15.0)) is None


def _pushed_space(step_with_chipmunk: bool) -> tuple[float, float, float]:
    """A box driven into the paper maze's walls for 2 s through its ground, as the sim does."""
    space = build_space(PAPER_MAZE)
    box = pymunk.Body()
    box.position = (15.0, 15.0)
    box.angle = 0.3
    shape = pymunk.Poly.create_box(box, (10.0, 8.0))
    shape.mass = 0.8
    ground = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    joint = pymunk.PivotJoint(ground, box, (0.0, 0.0), (0.0, 0.0))
    joint.max_force = 500.0
    joint.max_bias = 0.0
    space.add(box, shape, ground, joint)
    step = stepper(space) if step_with_chipmunk else space.step
    set_velocity = velocity_setter(ground)
    set_angle = angle_setter(ground)
    for i in range(400):
        if step_with_chipmunk:
            set_velocity((30.0, 5.0 + i * 0.01))
            set_angle(0.001 * i)
        else:
            ground.velocity = (30.0, 5.0 + i * 0.01)
            ground.angle = 0.001 * i
        step(1 / 200)
    return box.position.x, box.position.y, box.angle


def test_stepping_through_chipmunk_is_pymunk_s_step_to_the_bit() -> None:
    direct = _pushed_space(step_with_chipmunk=True)
    public = _pushed_space(step_with_chipmunk=False)
    assert direct == public
    assert direct[0] > 16.0  # it moved, and met walls on the way


def test_angle_and_velocity_go_where_pymunk_s_properties_put_them() -> None:
    body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    angle_setter(body)(1.25)
    velocity_setter(body)((3.0, -4.0))
    assert body.angle == 1.25 and body.velocity == (3.0, -4.0)
    body.angle = -0.5
    assert angle_getter(body)() == -0.5


def test_the_robot_profile_s_body_is_driven_through_them() -> None:
    """The sim's robot moves its grounds with these setters: a forward command moves them."""
    from mazebot.backends.sim.body import RobotBody

    space = build_space(PAPER_MAZE)
    body = RobotBody(space, load_profile(ROOT / "robots" / "ev3_paper.yaml"), 15.0, 15.0, 90.0)
    body.drive(100.0, 0.0)
    left, right = body.grounds
    assert left.velocity == right.velocity
    assert abs(left.velocity.x) < 1e-9 and left.velocity.y > 0.0
    assert left.angle == body.body.angle
