"""GIF animations of a run from its trace, drawn straight with Pillow (no matplotlib).

Each frame shows the maze, the path so far, the robot's footprint at its pose, its sensor
rays with their readings, the faults so far (incomplete turns, sensor misreads) where they
happened, and a caption with the time and the tree's running leaf. The last frame shows the
outcome and is held for HOLD_LAST_MS.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from pathlib import Path

from PIL import Image, ImageColor, ImageDraw, ImageFont

from mazebot.errors import MazebotError
from mazebot.maze import Maze
from mazebot.plot import (
    FAILED_COLOUR,
    FAULT_STYLES,
    GOAL_COLOUR,
    OTHER_FAULT,
    WALL_COLOUR,
    Fault,
    Run,
    faults,
    footprint,
    goal_cells,
    load_run,
    outcome_text,
    sensor_colour,
    sensor_rays,
    succeeded,
    to_world,
    wall_polygon,
    world_bounds,
)
from mazebot.profile import RobotProfile

LONGEST_SIDE_PX = 600
"""The maze's longer side in the GIF, in pixels."""
CAPTION_PX = 48
HOLD_LAST_MS = 2000
PATH_COLOUR = "#756bb1"
GOAL_SHADE = "#d5ecd5"
ROBOT_COLOURS = ("#9ecae1", "#08306b")
FAULT_PX = 7
"""Half the size of a fault's marker, in pixels."""
FontType = ImageFont.FreeTypeFont | ImageFont.ImageFont


def frame_ticks(times: list[float], every_s: float) -> list[int]:
    """The tick shown in each frame: the last one at or before each multiple of every_s,
    then the last tick if the run does not end on a multiple."""
    start, end = times[0], times[-1]
    count = math.floor((end - start) / every_s + 1e-9) + 1
    chosen = [bisect.bisect_right(times, start + k * every_s + 1e-9) - 1 for k in range(count)]
    if chosen[-1] != len(times) - 1:
        chosen.append(len(times) - 1)
    return chosen


def animate_run(
    trace_path: str | Path,
    out_path: str | Path,
    maze: Maze | None = None,
    profile: RobotProfile | None = None,
    fps: float = 10,
    every_s: float = 0.2,
) -> None:
    """Write a GIF of a run: one frame every `every_s` of run time, `fps` frames a second.

    It plays at every_s * fps times real time (2x by default). The maze and robot profile
    are read from the paths in the trace's header unless given; a trace without poses (the
    mock or EV3 backend) raises MazebotError.
    """
    save_gif(load_run(trace_path, maze, profile), out_path, fps, every_s)


def save_gif(run: Run, out_path: str | Path, fps: float = 10, every_s: float = 0.2) -> None:
    """Write the GIF of a run that is read already (see `animate_run`)."""
    if fps <= 0 or every_s <= 0:
        raise MazebotError(f"fps and every_s must be greater than 0, got {fps:g} and {every_s:g}")
    frames = render_frames(run, every_s)
    durations = [round(1000 / fps)] * (len(frames) - 1) + [HOLD_LAST_MS]
    try:
        frames[0].save(
            out_path,
            format="GIF",
            save_all=True,
            append_images=frames[1:],
            duration=durations,
            loop=0,
            optimize=False,
        )
    except OSError as exc:
        raise MazebotError(
            f"{out_path}: cannot write the animation: {exc.strerror or exc}"
        ) from None


@dataclass(frozen=True)
class Pixels:
    """World cm to image pixels (x right, y down): the picture's longer side LONGEST_SIDE_PX."""

    x0: float
    y1: float
    scale: float
    size: tuple[int, int]  # the picture above the caption

    @classmethod
    def of(cls, run: Run) -> Pixels:
        x0, y0, x1, y1 = world_bounds(run)
        scale = LONGEST_SIDE_PX / max(x1 - x0, y1 - y0)
        return cls(x0, y1, scale, (math.ceil((x1 - x0) * scale), math.ceil((y1 - y0) * scale)))

    def __call__(self, point: tuple[float, float]) -> tuple[float, float]:
        return (point[0] - self.x0) * self.scale, (self.y1 - point[1]) * self.scale


def render_frames(run: Run, every_s: float) -> list[Image.Image]:
    """The frames of the animation as palette images, one a frame time."""
    px = Pixels.of(run)
    font = _font(13)
    trail = _background(run, px)
    draw_trail = ImageDraw.Draw(trail)
    poses, times = run.poses, [float(tick["t"]) for tick in run.ticks]
    chosen = frame_ticks(times, every_s)
    width = max(2, round(0.8 * px.scale))
    frames: list[Image.Image] = []
    drawn = 0
    found = faults(run)  # each is drawn from the frame of its time on
    for n, i in enumerate(chosen):
        if i > drawn:  # the trail grows by the path since the last frame
            points = [px(p[:2]) for p in poses[drawn : i + 1]]
            draw_trail.line(points, fill=PATH_COLOUR, width=width, joint="curve")
            drawn = i
        frame = trail.copy()
        draw = ImageDraw.Draw(frame)
        _robot(draw, run, i, px)
        for fault in found:  # over the robot too: a fault happens where the robot is
            if fault.t <= times[i] + 1e-9:
                _fault(draw, fault, px)
        _caption(draw, run, i, n == len(chosen) - 1, px.size, font)
        frames.append(frame)
    palette = _palette(run)
    return [frame.quantize(palette=palette, dither=Image.Dither.NONE) for frame in frames]


def _palette(run: Run) -> Image.Image:
    """One palette for every frame: the colours drawn, their blends into white, greys."""
    drawn = [WALL_COLOUR, GOAL_COLOUR, GOAL_SHADE, FAILED_COLOUR, PATH_COLOUR, *ROBOT_COLOURS]
    drawn += [colour for _, colour in (*FAULT_STYLES.values(), OTHER_FAULT)]
    drawn += [sensor_colour(name, k) for k, name in enumerate(run.profile.sensors)]
    colours = {(v, v, v) for v in range(0, 256, 17)}
    for colour in drawn:
        r, g, b = ImageColor.getrgb(colour)[:3]
        for a in (0.0, 0.25, 0.5, 0.75):  # antialiased edges and text fade into white
            colours.add(
                (round(r + (255 - r) * a), round(g + (255 - g) * a), round(b + (255 - b) * a))
            )
    image = Image.new("P", (1, 1))
    image.putpalette([v for colour in sorted(colours) for v in colour])
    return image


def _font(size: int) -> FontType:
    try:
        return ImageFont.load_default(size)
    except (OSError, TypeError):  # Pillow without FreeType: the small bitmap font
        return ImageFont.load_default()


def _background(run: Run, px: Pixels) -> Image.Image:
    """The maze (goal or exit cells shaded, exits marked, walls with their thickness) and
    a blank caption strip under it."""
    image = Image.new("RGB", (px.size[0], px.size[1] + CAPTION_PX), "white")
    draw = ImageDraw.Draw(image)
    draw.line([(0, px.size[1]), (px.size[0], px.size[1])], fill="#bbbbbb", width=1)
    m = run.maze
    if m is None:
        return image
    for col, row in goal_cells(m):
        corners = (col * m.cell_cm, (row + 1) * m.cell_cm), ((col + 1) * m.cell_cm, row * m.cell_cm)
        draw.rectangle([px(corners[0]), px(corners[1])], fill=GOAL_SHADE)
    for gap in m.exits:
        draw.line([px((gap.x1, gap.y1)), px((gap.x2, gap.y2))], fill=GOAL_COLOUR, width=3)
    for wall in m.walls:
        draw.polygon([px(p) for p in wall_polygon(wall, m.wall_thickness_cm)], fill=WALL_COLOUR)
    return image


def _robot(draw: ImageDraw.ImageDraw, run: Run, i: int, px: Pixels) -> None:
    """The footprint at the pose of tick i, its heading, and each sensor's ray and reading."""
    pose = run.poses[i]
    names = list(run.profile.sensors)
    for ray in sensor_rays(pose, run.ticks[i]["readings"], run.profile):
        colour = sensor_colour(ray.sensor, names.index(ray.sensor))
        start, end = px(ray.start), px(ray.end)
        if ray.in_range:
            draw.line([start, end], fill=colour, width=2)
            draw.ellipse([end[0] - 3, end[1] - 3, end[0] + 3, end[1] + 3], fill=colour)
        else:
            _dashed(draw, start, end, colour)
    body = run.profile.body
    draw.polygon(
        [px(p) for p in footprint(pose, body)],
        fill=ROBOT_COLOURS[0],
        outline=ROBOT_COLOURS[1],
        width=2,
    )
    draw.line(
        [px(pose[:2]), px(to_world(pose, body.front_cm, 0.0))], fill=ROBOT_COLOURS[1], width=2
    )


def _fault(draw: ImageDraw.ImageDraw, fault: Fault, px: Pixels) -> None:
    """A fault's marker at its place: a cross, a diamond, or a dot, as in the plot (hollow
    for one the robot recovered from)."""
    marker, colour = fault.style
    x, y = px(fault.place)
    r, inside = FAULT_PX, "white" if fault.recovered else colour
    if marker == "X":
        strokes = ((6, colour), (2, inside)) if fault.recovered else ((4, colour),)
        for width, fill in strokes:
            draw.line([(x - r, y - r), (x + r, y + r)], fill=fill, width=width)
            draw.line([(x - r, y + r), (x + r, y - r)], fill=fill, width=width)
    elif marker == "D":
        draw.polygon([(x, y - r), (x + r, y), (x, y + r), (x - r, y)], inside, colour, 2)
    else:
        draw.ellipse([x - r, y - r, x + r, y + r], inside, colour, 2)


def _dashed(
    draw: ImageDraw.ImageDraw, a: tuple[float, float], b: tuple[float, float], colour: str
) -> None:
    """A line from a to b in dashes of about 4 px."""
    pieces = max(1, int(math.dist(a, b) // 4))

    def at(f: float) -> tuple[float, float]:
        return a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f

    for k in range(0, pieces, 2):
        draw.line([at(k / pieces), at((k + 1) / pieces)], fill=colour, width=2)


def _caption(
    draw: ImageDraw.ImageDraw, run: Run, i: int, last: bool, size: tuple[int, int], font: FontType
) -> None:
    """Two lines under the maze: time and running leaf (or the outcome); the readings."""
    tick = run.ticks[i]
    top = size[1] + 6
    if last and run.outcome is not None:
        colour = GOAL_COLOUR if succeeded(run) else FAILED_COLOUR
        draw.text((6, top), outcome_text(run), fill=colour, font=font)
    else:
        draw.text(
            (6, top), f"{tick['t']:.1f} s   {tick.get('active', '')}", fill="black", font=font
        )
    x = 6.0
    for k, name in enumerate(run.profile.sensors):
        reading = tick["readings"].get(name)
        if reading is None:
            continue
        text = f"{name} {reading:.1f}   "
        draw.text((x, top + 19), text, fill=sensor_colour(name, k), font=font)
        x += draw.textlength(text, font=font)
