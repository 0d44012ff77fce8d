"""An RPyC server for the brick that brakes the motors when the PC goes quiet or away.

Copy this file to the brick and run it there in place of rpyc_classic.py:

    python3 brick_server.py [--host 0.0.0.0] [--port 18812] [--quiet-s 1.0]

It speaks the classic protocol, so `mazebot run ... --backend ev3 --link rpyc --address
HOST` works unchanged, and it brakes every tacho motor when a client disconnects (mazebot
killed, the PC crashed) or sends nothing for --quiet-s seconds (Wi-Fi gone). mazebot talks
to the brick every tick, 0.05 s by default, so keep --quiet-s well above --tick-s. Like
rpyc_classic.py it lets anyone who reaches the port run any code on the brick. On the
stock image (Python 3.5, no rpyc 6), run the brick agent, agent.py, instead.

It needs what the brick needs for mazebot anyway: Python 3.7 (ev3dev-buster), rpyc 6 and
python-ev3dev2; it imports nothing from mazebot.
"""

from __future__ import annotations

import argparse
import socket
import sys
import threading

from ev3dev2.motor import list_motors
from rpyc.core.service import SlaveService
from rpyc.core.stream import SocketStream
from rpyc.utils.factory import connect_stream


def brake_all_motors() -> None:
    """Brake every tacho motor on the brick; one that fails does not spare the others."""
    for motor in list_motors():
        try:
            motor.stop(stop_action="brake")
        except Exception as exc:  # unplugged meanwhile: the others still stop
            print(f"cannot stop {motor}: {exc}", file=sys.stderr)


def serve(sock: socket.socket, quiet_s: float) -> None:
    """One client: serve its requests, brake when it is quiet, and when it leaves."""
    connection = connect_stream(SocketStream(sock), SlaveService, {})
    braked = False
    try:
        while True:
            if connection.poll(quiet_s):
                braked = False
            elif not braked:
                brake_all_motors()
                braked = True
    except Exception:  # EOFError when the client leaves, an OSError when the link breaks
        pass
    finally:
        brake_all_motors()
        connection.close()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--host", default="0.0.0.0", help="address to listen on")
    parser.add_argument("--port", type=int, default=18812, help="TCP port (0: any free one)")
    parser.add_argument(
        "--quiet-s", type=float, default=1.0, help="brake after this long without a request"
    )
    args = parser.parse_args(argv)
    listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    listener.bind((args.host, args.port))
    listener.listen(4)
    host, port = listener.getsockname()[:2]
    print(f"brick server on {host}:{port}; motors brake after {args.quiet_s:g} s of silence")
    sys.stdout.flush()
    try:
        while True:
            sock, _ = listener.accept()
            threading.Thread(target=serve, args=(sock, args.quiet_s), daemon=True).start()
    except KeyboardInterrupt:
        pass
    finally:
        brake_all_motors()


if __name__ == "__main__":
    main()
