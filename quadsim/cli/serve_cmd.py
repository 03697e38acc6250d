"""``quadsim serve``: the simulated robot on a pty or TCP port, answered by the C firmware."""
from __future__ import annotations

import argparse
import signal
import sys

from quadsim.common.errors import InputError

from quadsim.cli.common import (add_engine_arg, add_friction_arg, add_gui_arg, add_physics_hz_arg, add_robot_arg, add_variant_args,
                                check_gui, check_physics_hz, check_reachable_stance)


def register(sub) -> None:
    p = sub.add_parser("serve", help="serve the simulated robot on a serial pty or TCP port (C firmware in the loop)")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--pty", action="store_true", help="open a pseudo-terminal; its device path is printed first")
    where.add_argument("--tcp", type=int, metavar="PORT",
                       help="listen on a TCP port (0: any free one); prints the socket:// URL first")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on with --tcp (default 127.0.0.1 only)")
    add_robot_arg(p)
    add_variant_args(p, what="gait variant the firmware runs")
    add_friction_arg(p)
    add_physics_hz_arg(p)
    add_gui_arg(p)
    add_engine_arg(p)
    p.add_argument("--realtime", action=argparse.BooleanOptionalAction, default=True,
                   help="pace the 50 Hz ticks to the wall clock; --no-realtime runs them back to back (default: realtime)")
    p.add_argument("--image", metavar="ELF", default=None,
                   help="run this ARM firmware image (e.g. firmware/build-arm/quadsim.elf) on the emulated "
                        "STM32L476 instead of the host build; its own compiled-in gait, so no --variant/--params")
    p.add_argument("--status-file", metavar="FILE", default=None,
                   help="debug: JSON snapshot of the simulated robot (base pose, joints) after every tick")
    p.set_defaults(func=run)


def run(args) -> int:
    from quadsim.gait.variants import VARIANTS_FILE, resolve_params

    check_gui(args)
    check_physics_hz(args.physics_hz)
    # A gait the robot cannot stand in is bad input, refused before the link opens.
    check_reachable_stance(resolve_params(args.variant, args.params), args.robot,
                           str(args.params or VARIANTS_FILE), "" if args.params else f"variants.{args.variant}.params.")
    # Imported here: pybullet loads only when a simulation runs.
    from quadsim.link.server import PtyLink, Server, TcpLink

    try:
        from stm32emu import EmulationError
    except ImportError:  # without the `image` extra no image runs, so none can fault
        EmulationError = ()

    if args.image is not None and (args.variant != "thesis" or args.params is not None):
        raise InputError("serve", "--image", "an image has its gait compiled in: build it with `make -C "
                         "firmware/arm OUT=... PARAMS_DIR=...` instead of passing --variant or --params")
    from quadsim.sim.engine import check_engine

    check_engine(args.engine, "--engine")  # mujoco missing: refused before the link opens
    link = PtyLink() if args.pty else TcpLink(args.tcp, args.host)
    try:
        server = Server(link, robot_file=args.robot, variant=args.variant, params_file=args.params,
                        friction=args.friction, gui=args.gui, physics_hz=args.physics_hz,
                        status_file=args.status_file, image=args.image, engine=args.engine)
    except EmulationError as exc:
        link.close()
        print(f"quadsim: serve: {exc}", file=sys.stderr)
        return 1
    except BaseException:
        link.close()
        raise
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    print(link.url, flush=True)
    try:
        server.serve(lambda: bool(stop), realtime=args.realtime)
    except EmulationError as exc:  # the image faulted: the fault, its function and the registers
        print(f"quadsim: serve: {exc}", file=sys.stderr)
        status = 1
    else:
        status = 0
    finally:
        summary = server.summary()
        server.close()
    print(summary, flush=True)
    return status
