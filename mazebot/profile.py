"""Robot profiles: geometry, ports and device models, read from `robots/*.yaml`.

Coordinates on the robot: origin at the midpoint of the wheel axle, x forward, y to the
left, in centimetres; headings in degrees, counter-clockwise from straight ahead.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, TypeVar

from mazebot.errors import Mark, MazebotError, Problems, did_you_mean, unknown
from mazebot.schema import Fields, Range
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


def _bounds(low: float, high: float, positive: bool = False) -> dict[str, Range]:
    """A field's range, read by the loader and listed in docs/simulator.md."""
    return {"range": Range(low, high, positive)}


@dataclass(frozen=True)
class MotorModel:
    """How the simulator's wheels follow their commands (the EV3 backend ignores it)."""

    time_constant_s: float = field(default=0.05, metadata=_bounds(0, 10, positive=True))
    tyre_friction: float = field(default=0.8, metadata=_bounds(0, 10, positive=True))
    turn_slip_probability: float = field(default=0.0, metadata=_bounds(0, 1))
    turn_slip_fraction: float = field(default=0.3, metadata=_bounds(0, 1))


@dataclass(frozen=True)
class UltrasonicModel:
    """How the simulator's ultrasonic sensors measure (the EV3 backend ignores it)."""

    update_period_s: float = field(default=0.1, metadata=_bounds(0, 10, positive=True))
    cone_deg: float = field(default=20.0, metadata=_bounds(0, 90))
    rays: int = field(default=7, metadata=_bounds(1, 100))
    min_range_cm: float = field(default=3.0, metadata=_bounds(0, 255))
    max_range_cm: float = field(default=250.0, metadata=_bounds(1, 255))
    resolution_cm: float = field(default=0.1, metadata=_bounds(0.001, 10, positive=True))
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

    def with_model(self, overrides: dict[str, float]) -> RobotProfile:
        """This profile with single model numbers changed, keyed `section.field`
        (`motor_model.turn_slip_probability`; see MODEL_SECTIONS); checked as a file's are."""
        models: dict[str, MotorModel | UltrasonicModel] = {
            "motor_model": self.motor_model,
            "ultrasonic_model": self.ultrasonic_model,
        }
        for key, value in overrides.items():
            section, name = model_key(key)
            model: Any = models[section]  # either model: mypy cannot tell the fields apart
            models[section] = replace(model, **{name: check_model_value(key, value)})
        ultrasonic = models["ultrasonic_model"]
        assert isinstance(ultrasonic, UltrasonicModel)
        if ultrasonic.min_range_cm >= ultrasonic.max_range_cm:
            raise MazebotError(
                f"--model: 'ultrasonic_model.min_range_cm' ({ultrasonic.min_range_cm:g}) must be "
                f"less than 'ultrasonic_model.max_range_cm' ({ultrasonic.max_range_cm:g})"
            )
        return replace(self, **models)  # type: ignore[arg-type]


MODEL_SECTIONS: dict[str, type[MotorModel] | type[UltrasonicModel]] = {
    "motor_model": MotorModel,
    "ultrasonic_model": UltrasonicModel,
}
"""The model sections of a robot file, as `--model` names them; `motor` and `ultrasonic`
are short for them."""


def model_keys() -> list[str]:
    """Every key `--model` takes, `section.field` (motor_model.time_constant_s, ...)."""
    return [f"{s}.{f.name}" for s, m in MODEL_SECTIONS.items() for f in dataclasses.fields(m)]


def model_key(key: str) -> tuple[str, str]:
    """(section, field) of a `--model` key; `motor.` and `ultrasonic.` are short for
    `motor_model.` and `ultrasonic_model.`. MazebotError names the valid keys."""
    section, _, name = key.partition(".")
    section = section if section.endswith("_model") else section + "_model"
    model = MODEL_SECTIONS.get(section)
    if model is None or name not in {f.name for f in dataclasses.fields(model)}:
        full = f"{section}.{name}"
        raise MazebotError(
            f"--model {key}: unknown key '{key}' (the keys are {', '.join(model_keys())}; "
            f"motor. and ultrasonic. are short for motor_model. and ultrasonic_model.)"
            + did_you_mean(full, model_keys())
        )
    return section, name


def check_model_value(key: str, value: float, given: str | None = None) -> float:
    """`value` for `--model` key `key`, within the field's range (a whole number where the
    field is one); MazebotError quotes the flag as `given` (KEY=VALUE) and says the range."""
    given = given or f"{key}={value:g}"
    section, name = model_key(key)
    (f,) = [f for f in dataclasses.fields(MODEL_SECTIONS[section]) if f.name == name]
    whole = isinstance(f.default, int)
    bounds: Range = f.metadata["range"]
    if whole and not float(value).is_integer():
        raise MazebotError(f"--model {given}: '{section}.{name}' takes a whole number {bounds}")
    if problem := bounds.problem(f"{section}.{name}", value, whole):
        shown = problem if str(bounds) in problem else f"{problem} ({bounds})"
        raise MazebotError(f"--model {given}: {shown}")
    return int(value) if whole else float(value)


def parse_model_overrides(assignments: list[str]) -> dict[str, float]:
    """--model KEY=VALUE ...: {section.field: number}, each checked (the later of two
    assignments to one key wins)."""
    overrides: dict[str, float] = {}
    for text in assignments:
        key, sep, raw = text.partition("=")
        key = key.strip()
        if not sep:
            raise MazebotError(
                f"--model {text}: expected KEY=VALUE, e.g. --model motor.turn_slip_probability=0"
            )
        try:
            value = float(raw)
        except ValueError:
            raise MazebotError(f"--model {text}: expected a number, got {raw.strip()!r}") from None
        section, name = model_key(key)
        overrides[f"{section}.{name}"] = check_model_value(key, value, text.strip())
    return overrides


Model = TypeVar("Model", MotorModel, UltrasonicModel)


def _read_model(fields: Fields, base: Model) -> Model:
    """A model section: every field optional (defaults from `base`), within its bounds."""
    values: dict[str, Any] = {}
    for f in dataclasses.fields(base):
        default = getattr(base, f.name)
        if isinstance(default, int):
            values[f.name] = fields.integer(f.name, default, within=f.metadata["range"])
        else:
            values[f.name] = fields.number(f.name, default, within=f.metadata["range"])
    fields.done()
    model = type(base)(**values)
    if isinstance(model, UltrasonicModel) and model.min_range_cm >= model.max_range_cm:
        fields.problems.add(
            fields.mark, "'min_range_cm' must be less than 'max_range_cm'", fields.path
        )
    return model


# The ranges of the profile's own numbers (the models' are in their fields' metadata); a
# profile outside them is rejected before anything moves. docs/simulator.md lists them.
WHEEL_DIAMETER_CM = Range(1, 50, positive=True)
TRACK_WIDTH_CM = Range(1, 100, positive=True)
MAX_SPEED_DEG_S = Range(0, 10_000, positive=True)
BODY_SIZE_CM = Range(1, 200, positive=True)  # length_cm and width_cm
FRONT_CM = Range(0, 200, positive=True)
MASS_KG = Range(0.01, 100, positive=True)
SENSOR_PLACE_CM = Range(-200, 200)  # x_cm and y_cm, from the axle's midpoint
SENSOR_HEADING_DEG = Range(-180, 180)

MOTOR_PORTS = re.compile(r"out[A-P]")
SENSOR_PORTS = re.compile(r"in(?:[1-9]|1[0-6])")
_PORT_WORDS = (
    "motors go on outA to outP, sensors on in1 to in16, or give an ev3dev2 address "
    "with a ':' (ev3-ports:outB)"
)


def _check_port(port: str, motor: bool) -> str:
    """What is wrong with a device's port name, or ''. A port is a LEGO name (outA..outP
    for motors, in1..in16 for sensors) or an ev3dev2 address, which has a ':'."""
    if not port or port != port.strip() or any(c.isspace() for c in port):
        return f"'{port}' is not a port: {_PORT_WORDS}"
    name = port.rpartition(":")[2]  # ev3-ports:outB is outB
    right, wrong = (MOTOR_PORTS, SENSOR_PORTS) if motor else (SENSOR_PORTS, MOTOR_PORTS)
    if wrong.fullmatch(name):
        kind = "a sensor (input) port" if motor else "a motor (output) port"
        where = "an output port, outA to outP" if motor else "an input port, in1 to in16"
        return f"'{port}' is {kind}: a {'motor' if motor else 'sensor'} goes on {where}"
    if ":" not in port and not right.fullmatch(port):
        return f"unknown port '{port}': {_PORT_WORDS}"
    return ""


def _same_port(port: str) -> str:
    """The port as compared with the others: ev3-ports:outB is outB."""
    return port.removeprefix("ev3-ports:")


def _check_ports(
    top: Fields,
    left_port: str,
    right_port: str,
    sensors: dict[str, SensorMount],
    problems: Problems,
) -> None:
    """Each device on a port of its kind, and no two devices on one port."""
    motors = top.child("motors")
    devices = [
        ("the left motor", left_port, True, motors.where("left_port"), "motors"),
        ("the right motor", right_port, True, motors.where("right_port"), "motors"),
    ]
    for mount in sensors.values():
        fields = top.child("sensors").child(mount.name)
        if not isinstance(fields.raw("port"), str):
            continue  # missing, or not a name: reported where the sensor was read
        device = f"sensor '{mount.name}'"
        devices.append((device, mount.port, False, fields.where("port"), "sensors." + mount.name))
    for _, port, motor, where, path in devices:
        if wrong := _check_port(port, motor):
            problems.add(where, wrong, path)
    ports = [_same_port(port) for _, port, _, _, _ in devices]
    if ports[0] == ports[1]:
        problems.add(devices[1][3], f"both motors are on port '{right_port}'", "motors")
    sensor_ports = ports[2:]
    for (device, port, _, where, path), same in zip(devices[2:], sensor_ports, strict=True):
        if sensor_ports.count(same) > 1:
            problems.add(where, f"port '{port}' is used by more than one sensor", path)
        elif same in ports[:2]:
            wheel = devices[ports.index(same)][0]
            problems.add(where, f"port '{port}' is used by {wheel} and by {device}", path)


def _read_body(fields: Fields) -> Body:
    body = Body(
        length_cm=fields.number("length_cm", within=BODY_SIZE_CM),
        width_cm=fields.number("width_cm", within=BODY_SIZE_CM),
        front_cm=fields.number("front_cm", within=FRONT_CM),
        mass_kg=fields.number("mass_kg", Body.mass_kg, within=MASS_KG),
    )
    fields.done()
    return body


def _read_sensors(top: Fields) -> dict[str, SensorMount]:
    sensors: dict[str, SensorMount] = {}
    for sensor_name, _value, _mark in top.items("sensors"):
        s = top.child("sensors").child(sensor_name)
        sensors[sensor_name] = SensorMount(
            name=sensor_name,
            port=s.text("port"),
            x_cm=s.number("x_cm", within=SENSOR_PLACE_CM),
            y_cm=s.number("y_cm", within=SENSOR_PLACE_CM),
            heading_deg=s.number("heading_deg", within=SENSOR_HEADING_DEG),
        )
        s.done()
    return sensors


def _read_presets(
    top: Fields, motor_model: MotorModel, ultrasonic_model: UltrasonicModel
) -> dict[str, Preset]:
    """Each preset's models: the profile's, with the preset's numbers over them."""
    presets: dict[str, Preset] = {}
    for preset_name, _value, _mark in top.items("presets"):
        p = top.child("presets").child(preset_name)
        presets[preset_name] = Preset(
            name=preset_name,
            motor_model=_read_model(p.child("motor_model"), motor_model),
            ultrasonic_model=_read_model(p.child("ultrasonic_model"), ultrasonic_model),
        )
        p.done()
    return presets


def load_profile(path: str | Path) -> RobotProfile:
    """Read and check a robot profile; every mistake is reported at once."""
    data = load_file(path, "robot profile")
    problems = Problems()
    top = Fields(data, problems, "", Mark(str(path), 1, 1))
    name = top.text("name", Path(path).stem)
    wheels = top.child("wheels")
    diameter = wheels.number("diameter_cm", within=WHEEL_DIAMETER_CM)
    track = wheels.number("track_width_cm", within=TRACK_WIDTH_CM)
    wheels.done()
    motors = top.child("motors")
    left_port = motors.text("left_port", "outB")
    right_port = motors.text("right_port", "outC")
    max_speed = motors.number("max_speed_deg_s", 1050.0, within=MAX_SPEED_DEG_S)
    motors.done()
    body = _read_body(top.child("body"))
    sensors = _read_sensors(top)
    if not sensors:
        problems.add(top.mark, "a robot needs at least one sensor under 'sensors'")
    _check_ports(top, left_port, right_port, sensors, problems)
    motor_model = _read_model(top.child("motor_model"), MotorModel())
    ultrasonic_model = _read_model(top.child("ultrasonic_model"), UltrasonicModel())
    presets = _read_presets(top, motor_model, ultrasonic_model)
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
