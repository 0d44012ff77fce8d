"""The brick agent: serves an EV3's motors and sensors to mazebot over one TCP connection.

Copy this one file to the brick and start it there (docs/ev3.md):

    python3 agent.py [--host 0.0.0.0] [--port 18813]

It runs on the stock ev3dev image (ev3dev-stretch: Python 3.5 and its python-ev3dev2) and
imports nothing else, so it is written for Python 3.5: no f-strings, no variable
annotations. The protocol is one JSON object per line each way (PROTOCOL):

- the PC says hello: protocol, watchdog limit, which ports it wants as which role;
  the agent answers with what it found on each port, every device plugged in, the
  battery voltage and its clock;
- then one request per tick, carrying the motor command ({"speeds": [l, r]} in tacho
  counts per second, {"stop": "brake"} or nothing) and how long to wait before reading
  (the rest of the PC's tick, so the command acts at once and the readings are fresh
  when the next tick starts), and one reply carrying every sensor reading, both tacho
  positions and the brick's clock.

It runs nothing else: no code comes over the link. It brakes every motor when the client
disconnects, when the client is silent longer than the watchdog limit it gave at hello,
and when the agent exits for any reason. The PC runs the same `Brick` in-process (local
mode) and on an RPyC server (`--link rpyc`), so there is one device code for all three.
"""

import argparse
import json
import os
import signal
import socket
import sys
import threading
import time
from contextlib import suppress
from typing import Any, Callable, List, Optional, Tuple

PROTOCOL = 1
DEFAULT_PORT = 18813
US_DIST_CM = "US-DIST-CM"
BRAKE = "brake"  # the stop action: the motor terminals shorted, the wheels stop at once
WHEELS = ("left", "right")
MAX_WAIT_S = 1.0  # the longest wait a tick may ask for before its readings


class DeviceError(Exception):
    """A device failed: the message says what was being done, on which port."""


class Brick:
    """The motors and sensors of one hello, and one tick after another."""

    def __init__(
        self,
        ev3dev2_modules: Optional[Tuple[Any, Any, Any]] = None,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.modules = ev3dev2_modules or _import_ev3dev2()
        self.sleep = sleep
        self.motors = {}  # type: dict[str, Any]  # role -> LargeMotor
        self.ports = {}  # type: dict[str, str]  # role -> the port as the PC named it
        self.sensors = []  # type: list[tuple[str, str, Any]]  # in the hello's order

    def handle(self, request: dict) -> dict:
        """One request, one reply; a device failure is a reply with its `error`."""
        try:
            if "hello" in request:
                return self.hello(request)
            return self.tick(request)
        except DeviceError as exc:
            return {"error": str(exc)}

    def handle_json(self, line: str) -> str:
        """`handle` on JSON text: how the PC calls it over RPyC, one round trip."""
        return json.dumps(self.handle(json.loads(line)))

    def hello(self, request: dict) -> dict:
        """Find the devices the PC asks for, and say what is plugged in where."""
        if request.get("protocol") != PROTOCOL:
            return {
                "error": "the agent on the brick speaks protocol {}, mazebot asked for {}: "
                "copy this mazebot's backends/ev3/agent.py to the brick (docs/ev3.md)".format(
                    PROTOCOL, request.get("protocol")
                )
            }
        self.motors, self.ports, self.sensors = {}, {}, []
        found = {"motors": {}, "sensors": {}}  # type: dict[str, dict[str, Any]]
        problems = []  # type: list[dict]
        for role, port in sorted(request.get("motors", {}).items()):
            found["motors"][role] = self._find_motor(role, port, problems)
        for name, port in request.get("sensors", []):
            found["sensors"][name] = self._find_sensor(name, port, problems)
        return {
            "agent": "mazebot",
            "protocol": PROTOCOL,
            "python": sys.version.split()[0],
            "found": found,
            "problems": problems,
            "devices": self.devices(),
            "battery_v": self.battery_v(),
            "t": time.monotonic(),
        }

    def tick(self, request: dict) -> dict:
        """Apply the command at once, wait `wait_s` (the rest of the PC's tick), then read
        everything: the tick's one exchange, with fresh readings for the next tick."""
        speeds, stop = request.get("speeds"), request.get("stop")
        if stop is not None:
            self._stop(stop)
        elif speeds is not None:
            for role, speed in zip(WHEELS, speeds):
                if role in self.motors:
                    self._do(
                        "driving the motors", self.motors[role].run_forever, speed_sp=int(speed)
                    )
        wait_s = min(float(request.get("wait_s", 0.0)), MAX_WAIT_S)
        if wait_s > 0:
            self.sleep(wait_s)
        reply = {"t": time.monotonic(), "waited_s": max(wait_s, 0.0)}  # type: dict[str, Any]
        reply["tachos"] = [
            self._read("reading the wheel positions", self.motors[role], "position")
            for role in WHEELS
            if role in self.motors
        ]
        reply["cm"] = [
            self._read(
                "reading sensor '{}' on {}".format(name, port), sensor, "distance_centimeters"
            )
            for name, port, sensor in self.sensors
        ]
        if request.get("battery"):
            reply["battery_v"] = self.battery_v()
        return reply

    def _stop(self, action: str) -> None:
        """Stop both wheels; one that fails does not keep the other running."""
        failed = []  # type: list[DeviceError]
        for role in WHEELS:
            if role in self.motors:
                what = "stopping the {} motor on {}".format(role, self.ports[role])
                try:
                    self._do(what, self.motors[role].stop, stop_action=action)
                except DeviceError as exc:
                    failed.append(exc)
        if failed:
            raise failed[0]

    def brake_all(self) -> None:
        """Brake every tacho motor on the brick; one that fails does not spare the others
        (there is no one left to tell: this runs when the PC is gone or the agent ends)."""
        motors = []  # type: list[Any]
        with suppress(Exception):  # the motor class itself gone: nothing to brake
            motors = list(self.modules[0].list_motors())
        for motor in motors:
            with suppress(Exception):  # unplugged meanwhile: the others still stop
                motor.stop(stop_action=BRAKE)

    def devices(self) -> List[List[str]]:
        """Every motor and sensor plugged in: [address, driver name]."""
        motor, sensor, _ = self.modules
        listed = []  # type: list[list[str]]
        for kind in (motor.list_motors, sensor.list_sensors):
            with suppress(Exception):  # a device that vanished while listed
                listed.extend([d.address, d.driver_name] for d in kind())
        return sorted(listed)

    def battery_v(self) -> Optional[float]:
        """The battery's voltage, or None where the platform has no power supply."""
        try:
            from ev3dev2.power import PowerSupply

            return round(PowerSupply().measured_volts, 2)
        except Exception:
            return None

    # -- finding devices

    def _find_motor(self, role: str, port: str, problems: List[dict]) -> Optional[dict]:
        motor = self.modules[0]
        address = _address(motor, "OUTPUT", port)
        if address is None:
            problems.append({"kind": "motor", "port": port, "role": role, "missing": "port"})
            return None
        try:
            device = motor.LargeMotor(address)
            counts, top = device.count_per_rot, device.max_speed
        except Exception:
            problems.append(self._missing("motor", port, role, motor.Motor, address))
            return None
        self.motors[role], self.ports[role] = device, port
        return {"address": address, "count_per_rot": counts, "max_speed": top}

    def _find_sensor(self, name: str, port: str, problems: List[dict]) -> Optional[dict]:
        sensor_module, lego = self.modules[1], self.modules[2]
        address = _address(sensor_module, "INPUT", port)
        if address is None:
            problems.append({"kind": "sensor", "port": port, "role": name, "missing": "port"})
            return None
        try:
            device = lego.UltrasonicSensor(address)
        except Exception:
            problems.append(self._missing("sensor", port, name, sensor_module.Sensor, address))
            return None
        self._do(
            "setting sensor '{}' on {} to {}".format(name, port, US_DIST_CM),
            setattr,
            device,
            "mode",
            US_DIST_CM,
        )
        self.sensors.append((name, port, device))
        return {"address": address}

    @staticmethod
    def _missing(kind: str, port: str, role: str, generic: Any, address: str) -> dict:
        """What is at a port in place of the device asked for: a driver, or nothing."""
        try:
            driver = generic(address).driver_name
        except Exception:
            driver = None
        return {"kind": kind, "port": port, "role": role, "missing": "device", "found": driver}

    @staticmethod
    def _do(what: str, action: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        try:
            return action(*args, **kwargs)
        except Exception as exc:
            raise DeviceError("{}: {}".format(what, _first_line(exc))) from None

    @staticmethod
    def _read(what: str, device: Any, attribute: str) -> Any:
        try:
            value = getattr(device, attribute)
        except Exception as exc:
            raise DeviceError("{}: {}".format(what, _first_line(exc))) from None
        # ev3dev2 keeps its attribute files open; an unplugged device's directory goes, and
        # a file opened before may still read (always so in an emulated sysfs)
        path = getattr(device, "_path", None)
        if path and not os.path.isdir(path):
            raise DeviceError("{}: {} is no longer connected".format(what, device))
        return value


def _import_ev3dev2() -> Tuple[Any, Any, Any]:
    """This machine's python-ev3dev2: (motor, sensor, sensor.lego)."""
    import ev3dev2.motor
    import ev3dev2.sensor
    import ev3dev2.sensor.lego

    return ev3dev2.motor, ev3dev2.sensor, ev3dev2.sensor.lego


def _address(module: Any, prefix: str, port: str) -> Optional[str]:
    """ev3dev2's address of a LEGO port name ('outB' -> OUTPUT_B), or the name itself."""
    short = "out" if prefix == "OUTPUT" else "in"
    rest = port[len(short) :]
    if short == "in":
        valid = rest.isdigit() and len(rest) <= 2 and rest[0] != "0"
    else:
        valid = len(rest) == 1 and "A" <= rest <= "P"
    if not port.startswith(short) or not valid:
        return port  # already an address, e.g. 'ev3-ports:outB'
    address = getattr(module, "{}_{}".format(prefix, rest), None)
    return None if address is None else str(address)


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


# -- the server

HELLO_WITHIN_S = 10.0  # a client that connects and says nothing is dropped after this


class Lines:
    """JSON lines from a socket whose timeout is the watchdog (makefile() cannot go on
    reading after a timeout, so the lines are split here)."""

    def __init__(self, connection: socket.socket) -> None:
        self.connection = connection
        self.buffer = b""

    def next(self) -> Optional[dict]:
        """The next request, or None when the client has gone; socket.timeout on silence."""
        while b"\n" not in self.buffer:
            chunk = self.connection.recv(65536)
            if not chunk:
                return None
            self.buffer += chunk
        line, self.buffer = self.buffer.split(b"\n", 1)
        return json.loads(line.decode("utf-8"))

    def send(self, reply: dict) -> None:
        self.connection.sendall((json.dumps(reply) + "\n").encode("utf-8"))


class Agent:
    """The brick's one driver: the latest client to connect. A new connection (the PC ran
    mazebot again, perhaps after a crash left the old one half open) ends the old one."""

    def __init__(self, brick: Brick, log: Callable[[str], None]) -> None:
        self.brick = brick
        self.log = log
        self.lock = threading.Lock()  # one request at a time reaches the devices
        self.current = None  # type: Optional[socket.socket]

    def take(self, connection: socket.socket) -> None:
        """Serve a new client in a thread of its own, ending the old one's connection."""
        with self.lock:
            old, self.current = self.current, connection
        if old is not None:
            with suppress(OSError):
                old.shutdown(socket.SHUT_RDWR)
        worker = threading.Thread(target=self.serve, args=(connection,))
        worker.daemon = True
        worker.start()

    def serve(self, connection: socket.socket) -> None:
        """One client, request after request, braking when it falls silent or goes away."""
        with connection:
            try:
                self._requests(connection, Lines(connection))
            except (OSError, ValueError) as exc:  # reset, cut, or not this protocol
                self.log("client lost: {}".format(_first_line(exc)))
            finally:
                self._brake_if_mine(connection, "client gone")

    def _requests(self, connection: socket.socket, lines: "Lines") -> None:
        connection.settimeout(HELLO_WITHIN_S)
        braked = greeted = False
        while True:
            try:
                request = lines.next()
            except socket.timeout:  # the watchdog: the PC said nothing for too long
                if not greeted:
                    self.log("client said no hello: dropped")
                    return
                if not braked:
                    braked = self._brake_if_mine(connection, "client silent")
                continue
            if request is None or self.current is not connection:
                return
            with self.lock:
                reply = self.brick.handle(request)
            braked = braked and "speeds" not in request
            if "hello" in request and "error" not in reply:
                greeted = True
                connection.settimeout(float(request.get("watchdog_s", 1.0)))
            lines.send(reply)

    def _brake_if_mine(self, connection: socket.socket, why: str) -> bool:
        """Brake every motor, unless a newer client drives them now."""
        with self.lock:
            if self.current is not connection:
                return False
            self.brick.brake_all()
        self.log("{}: motors braked".format(why))
        return True


def main(argv: Optional[List[str]] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--host", default="0.0.0.0", help="address to listen on")
    parser.add_argument("--port", type=int, default=DEFAULT_PORT, help="TCP port (0: any free)")
    parser.add_argument(
        "--sys-class",
        metavar="DIR",
        help="where the devices are, for an emulated brick "
        "(default: python-ev3dev2's own, /sys/class)",
    )
    args = parser.parse_args(argv)
    if args.sys_class:
        import ev3dev2

        ev3dev2.Device.DEVICE_ROOT_PATH = args.sys_class
    brick = Brick()

    def log(text: str) -> None:
        print(text, file=sys.stderr)
        sys.stderr.flush()

    def terminate(signum: int, frame: Any) -> None:
        raise SystemExit(0)

    signal.signal(signal.SIGTERM, terminate)
    listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    listener.bind((args.host, args.port))
    listener.listen(4)
    host, port = listener.getsockname()[:2]
    print("mazebot agent (protocol {}) on {}:{}".format(PROTOCOL, host, port))
    sys.stdout.flush()
    agent = Agent(brick, log)
    try:
        while True:
            connection, peer = listener.accept()
            log("client {}:{}".format(*peer[:2]))
            agent.take(connection)
    except KeyboardInterrupt:
        pass
    finally:
        with agent.lock:  # not while a client's thread is braking or driving
            brick.brake_all()
        listener.close()


if __name__ == "__main__":
    main()
