"""Robot profiles: geometry, ports and device models, read from `robots/*.yaml`.

Coordinates on the robot: origin at the midpoint of the wheel axle, x forward, y to the
left, in centimetres; headings in degrees, counter-clockwise from straight ahead.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, TypeVar

from mazebot.errors import Mark, MazebotError, Problems, unknown
from mazebot.schema import Fields
from mazebot.source import load_file


@dataclass(frozen=True)
class SensorMount:
    """Where an ultrasonic sensor sits on the robot and which input port it uses."""

    name: str
    port: str
    x_cm: float
    y_cm: float
    heading_deg: float


@dataclass(frozen=True)
class Body:
    """The robot's footprint, a rectangle, measured from the wheel axle."""

    length_cm: float
    width_cm: float
    front_cm: float  # from the axle forward to the front of the body
    mass_kg: float = 0.75


def _bounds(
    low: float | None = None, high: float | None = None, positive: bool = False
) -> dict[str, Any]:
    return {"low": low, "high": high, "positive": positive}


@dataclass(frozen=True)
class MotorModel:
    """How the simulator's wheels follow their commands (the EV3 backend ignores it)."""

    time_constant_s: float = field(default=0.05, metadata=_bounds(positive=True))
    tyre_friction: float = field(default=0.8, metadata=_bounds(positive=True))
    turn_slip_probability: float = field(default=0.0, metadata=_bounds(0, 1))
    turn_slip_fraction: float = field(default=0.3, metadata=_bounds(0, 1))


@dataclass(frozen=True)
class UltrasonicModel:
    """How the simulator's ultrasonic sensors measure (the EV3 backend ignores it)."""

    update_period_s: float = field(default=0.1, metadata=_bounds(positive=True))
    cone_deg: float = field(default=20.0, metadata=_bounds(0, 90))
    rays: int = field(default=7, metadata=_bounds(1))
    min_range_cm: float = field(default=3.0, metadata=_bounds(0))
    max_range_cm: float = field(default=250.0, metadata=_bounds(1, 255))
    resolution_cm: float = field(default=0.1, metadata=_bounds(positive=True))
    noise_fraction: float = field(default=0.01, metadata=_bounds(0, 1))
    max_incidence_deg: float = field(default=45.0, metadata=_bounds(0, 90))
    misread_probability: float = field(default=0.0, metadata=_bounds(0, 1))


@dataclass(frozen=True)
class Preset:
    """A named set of model overrides, e.g. `paper` (chosen with `--preset` or a backend option)."""

    name: str
    motor_model: MotorModel
    ultrasonic_model: UltrasonicModel


@dataclass(frozen=True)
class RobotProfile:
    """Everything a backend and the kinematics need to know about one robot."""

    name: str
    file: str
    wheel_diameter_cm: float
    track_width_cm: float
    max_wheel_speed_deg_s: float
    left_motor_port: str
    right_motor_port: str
    body: Body
    sensors: dict[str, SensorMount] = field(default_factory=dict)
    motor_model: MotorModel = field(default_factory=MotorModel)
    ultrasonic_model: UltrasonicModel = field(default_factory=UltrasonicModel)
    presets: dict[str, Preset] = field(default_factory=dict)

    @property
    def sensor_names(self) -> tuple[str, ...]:
        return tuple(self.sensors)

    def with_preset(self, name: str | None) -> RobotProfile:
        """This profile with the models of preset `name`; None or `default` changes nothing."""
        if name is None or name == "default":
            return self
        preset = self.presets.get(name)
        if preset is None:
            raise MazebotError(
                f"{self.file}: " + unknown("preset", name, ["default", *self.presets])
            )
        return replace(
            self, motor_model=preset.motor_model, ultrasonic_model=preset.ultrasonic_model
        )


Model = TypeVar("Model", MotorModel, UltrasonicModel)


def _read_model(fields: Fields, base: Model) -> Model:
    """A model section: every field optional (defaults from `base`), within its bounds."""
    values: dict[str, Any] = {}
    for f in dataclasses.fields(base):
        default = getattr(base, f.name)
        if isinstance(default, int):
            values[f.name] = fields.integer(f.name, default, low=f.metadata["low"])
        else:
            values[f.name] = fields.number(f.name, default, **f.metadata)
    fields.done()
    model = type(base)(**values)
    if isinstance(model, UltrasonicModel) and model.min_range_cm >= model.max_range_cm:
        fields.problems.add(
            fields.mark, "'min_range_cm' must be less than 'max_range_cm'", fields.path
        )
    return model


def load_profile(path: str | Path) -> RobotProfile:
    """Read and check a robot profile; every mistake is reported at once."""
    data = load_file(path, "robot profile")
    problems = Problems()
    top = Fields(data, problems, "", Mark(str(path), 1, 1))
    name = top.text("name", Path(path).stem)
    wheels = top.child("wheels")
    diameter = wheels.number("diameter_cm", positive=True)
    track = wheels.number("track_width_cm", positive=True)
    wheels.done()
    motors = top.child("motors")
    left_port = motors.text("left_port", "outB")
    right_port = motors.text("right_port", "outC")
    max_speed = motors.number("max_speed_deg_s", 1050.0, positive=True)
    motors.done()
    body_fields = top.child("body")
    body = Body(
        length_cm=body_fields.number("length_cm", positive=True),
        width_cm=body_fields.number("width_cm", positive=True),
        front_cm=body_fields.number("front_cm", positive=True),
        mass_kg=body_fields.number("mass_kg", Body.mass_kg, positive=True),
    )
    body_fields.done()
    sensors: dict[str, SensorMount] = {}
    for sensor_name, _value, _mark in top.items("sensors"):
        s = top.child("sensors").child(sensor_name)
        sensors[sensor_name] = SensorMount(
            name=sensor_name,
            port=s.text("port"),
            x_cm=s.number("x_cm"),
            y_cm=s.number("y_cm"),
            heading_deg=s.number("heading_deg", low=-180, high=180),
        )
        s.done()
    if not sensors:
        problems.add(top.mark, "a robot needs at least one sensor under 'sensors'")
    ports = [m.port for m in sensors.values()]
    for mount in sensors.values():
        if ports.count(mount.port) > 1:
            problems.add(
                top.child("sensors").child(mount.name).where("port"),
                f"port '{mount.port}' is used by more than one sensor",
                f"sensors.{mount.name}",
            )
    motor_model = _read_model(top.child("motor_model"), MotorModel())
    ultrasonic_model = _read_model(top.child("ultrasonic_model"), UltrasonicModel())
    presets: dict[str, Preset] = {}
    for preset_name, _value, _mark in top.items("presets"):
        p = top.child("presets").child(preset_name)
        presets[preset_name] = Preset(
            name=preset_name,
            motor_model=_read_model(p.child("motor_model"), motor_model),
            ultrasonic_model=_read_model(p.child("ultrasonic_model"), ultrasonic_model),
        )
        p.done()
    top.done()
    problems.raise_if_any()
    return RobotProfile(
        name=name,
        file=str(path),
        wheel_diameter_cm=diameter,
        track_width_cm=track,
        max_wheel_speed_deg_s=max_speed,
        left_motor_port=left_port,
        right_motor_port=right_port,
        body=body,
        sensors=sensors,
        motor_model=motor_model,
        ultrasonic_model=ultrasonic_model,
        presets=presets,
    )
