"""Chipmunk's own calls for the simulator's inner loop, through pymunk's binding.

pymunk wraps each call in Python: `Space.step` checks new bodies and runs the work queued
during the step, `Space.segment_query_first` builds a result tuple, a shape lookup and two
vectors per ray, and a Body's setters go through a typing hook. In the inner loop (ten
physics steps, up to 21 sensor rays and four body updates every 50 ms tick) that wrapping
cost more than chipmunk's work. These call the same chipmunk functions pymunk calls, with
pymunk's own handles, so the physics is pymunk's to the bit (tests/test_chipmunk.py checks
each against the public call). They hold only while nothing is added, removed or queued
between steps, as in `SimRobot`, whose space is complete before its first step.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import pymunk
from pymunk._chipmunk_cffi import ffi, lib


def stepper(space: pymunk.Space) -> Callable[[float], None]:
    """`space.step` without pymunk's bookkeeping around it (nothing is ever queued here)."""
    return functools.partial(lib.cpSpaceStep, space._space)


def angle_getter(body: pymunk.Body) -> Callable[[], float]:
    """`body.angle`, read straight from chipmunk."""
    return functools.partial(lib.cpBodyGetAngle, body._body)


def angle_setter(body: pymunk.Body) -> Callable[[float], None]:
    """`body.angle = a`, straight into chipmunk."""
    return functools.partial(lib.cpBodySetAngle, body._body)


def velocity_setter(body: pymunk.Body) -> Callable[[tuple[float, float]], None]:
    """`body.velocity = (vx, vy)`, straight into chipmunk."""
    return functools.partial(lib.cpBodySetVelocity, body._body)


class RayCaster:
    """The first shape a segment meets, as `Space.segment_query_first` with radius 0 finds it.

    Answers the fraction of the segment travelled and the surface normal there, reusing one
    result struct instead of building pymunk's query info for every ray.
    """

    def __init__(self, space: pymunk.Space, shape_filter: pymunk.ShapeFilter) -> None:
        self._query = functools.partial(lib.cpSpaceSegmentQueryFirst, space._space)
        self._filter = shape_filter
        self._info = ffi.new("cpSegmentQueryInfo *")

    def first(
        self, start: tuple[float, float], end: tuple[float, float]
    ) -> tuple[float, float, float] | None:
        """(alpha, normal x, normal y) of the first hit from start to end, or None."""
        info = self._info
        if self._query(start, end, 0.0, self._filter, info) == ffi.NULL:
            return None
        normal = info.normal
        return info.alpha, normal.x, normal.y
