"""``quadsim client``: talk to the robot (or ``quadsim serve``) over its serial protocol.

Exit status: 0 done; 1 the robot refused the request (NAK: unknown, non-finite, out of range or
unreachable; its state is unchanged); 2 bad arguments, or the link failed (cannot open, no reply,
a short or wrong reply). Every failure is one line on stderr.
"""
from __future__ import annotations

import math
import sys

from quadsim.common.errors import InputError

KINDS = ("joints", "offsets", "positions")
UNITS = {"joints": "rad", "offsets": "rad", "positions": "mm"}


def register(sub) -> None:
    p = sub.add_parser("client", help="get/set joints, offsets, positions; walk, turn, stop over the serial protocol")
    p.add_argument("--port", required=True, metavar="URL",
                   help="pyserial URL: a device (/dev/ttyUSB0, the pty of `quadsim serve --pty`), socket://HOST:PORT")
    p.add_argument("--timeout", type=float, default=1.0, metavar="S", help="reply timeout, seconds (default 1)")
    p.add_argument("--baud", type=int, default=115200, help="baud rate of a real UART (default 115200)")
    act = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    g = act.add_parser("get", help="print joints (rad), offsets (rad) or positions (mm), one leg a line")
    g.add_argument("kind", choices=KINDS)
    s = act.add_parser("set", help="set joints (rad), offsets (rad) or positions (mm): 12 numbers, RF RB LF LB")
    s.add_argument("kind", choices=KINDS)
    s.add_argument("values", nargs="*", metavar="V")
    w = act.add_parser("walk", help="walk straight DM decimetres (negative = backwards)")
    w.add_argument("value", metavar="DM")
    t = act.add_parser("turn", help="turn in place by RAD radians (positive = left)")
    t.add_argument("value", metavar="RAD")
    act.add_parser("stop", help="stop and clear the walk script")
    p.set_defaults(func=run)


FLOAT32_MAX = 3.4028234663852886e38


def _number(text: str, what: str, limit: float = FLOAT32_MAX, unit: str = "") -> float:
    """A value of the command line, as the wire carries it: a float32 within ``limit`` (non-finite ones
    are sent: the robot refuses them itself)."""
    try:
        value = float(text)
    except ValueError:
        raise InputError("client", what, f"not a number: {text[:200]!r}") from None
    if math.isfinite(value) and abs(value) > FLOAT32_MAX:
        raise InputError("client", what, f"{text[:200]} does not fit a float32 (|value| <= 3.4e38); nothing sent")
    if math.isfinite(value) and abs(value) > limit:
        raise InputError("client", what, f"{text[:200]} is beyond the protocol's limit of {limit:g}{unit}; nothing sent")
    return value


def run(args) -> int:
    from quadsim.model.robot import LEG_NAMES
    from quadsim.link.client import Client, LinkError, Nak

    if not (math.isfinite(args.timeout) and args.timeout > 0):
        raise InputError("client", "--timeout", f"must be > 0, got {args.timeout}")
    values = None
    if args.action == "set":
        if len(args.values) != 12:
            raise InputError("client", "set", f"needs 12 values (4 legs x 3, RF RB LF LB), got {len(args.values)}")
        values = [_number(v, f"set {args.kind}") for v in args.values]
    elif args.action in ("walk", "turn"):
        from quadsim.firmware.vectors import TURN_MAX_RAD, WALK_MAX_DM

        limit, unit = (WALK_MAX_DM, " dm") if args.action == "walk" else (TURN_MAX_RAD, " rad")
        values = _number(args.value, args.action, limit, unit)
    try:
        with Client(args.port, timeout_s=args.timeout, baudrate=args.baud) as c:
            if args.action == "get":
                out = c.get(args.kind)
                print(f"# {args.kind} ({UNITS[args.kind]}), one leg a line")
                for name, row in zip(LEG_NAMES, out):
                    print(f"{name} " + " ".join(f"{v:.6f}" for v in row))
                return 0
            if args.action == "set":
                c.set(args.kind, values)
            elif args.action == "walk":
                c.walk(values)
            elif args.action == "turn":
                c.turn(values)
            else:
                c.stop()
    except Nak as exc:
        print(f"quadsim: refused: {exc}", file=sys.stderr)
        return 1
    except LinkError as exc:
        raise InputError("client", "--port", str(exc)) from None
    print("ok")
    return 0
