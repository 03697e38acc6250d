"""``quadsim panel``: the robot's control panel in the browser (extra ``quadsim[panel]``)."""
from __future__ import annotations

import signal
import threading

from quadsim.cli.common import add_robot_arg, add_variant_args


def register(sub) -> None:
    p = sub.add_parser("panel", help="a control panel in the browser: the robot live, calibration, episode replay")
    p.add_argument("--port", metavar="URL", default=None,
                   help="the robot's pyserial URL (/dev/ttyUSB0, the pty of `quadsim serve --pty`, "
                        "socket://127.0.0.1:PORT of `quadsim serve --tcp`) (default: a simulated robot in this process)")
    add_robot_arg(p)
    add_variant_args(p, what="gait variant the robot runs")
    p.add_argument("--host", default="127.0.0.1", help="address the web page is served on (default 127.0.0.1 only)")
    p.add_argument("--http-port", type=int, default=8080, dest="http_port",
                   help="TCP port of the web page, the next free one if taken (default: 8080)")
    p.add_argument("--replay", metavar="LOG_OR_DIR", default=None,
                   help="open this episode log (.npz of `quadsim run --log`) or report folder at start")
    p.add_argument("--tick", type=int, default=0, help="with --replay: the tick shown first")
    p.add_argument("--screenshot", metavar="FILE.png", default=None,
                   help="write a picture of the panel (headless Chromium) and exit, e.g. docs/panel.png")
    p.add_argument("--check", action="store_true",
                   help="with --screenshot: write nothing; exit 1 unless FILE looks like a fresh picture (by structure)")
    p.set_defaults(func=run)


def run(args) -> int:
    from quadsim.common.errors import InputError

    if not 0 <= args.http_port <= 65535:
        raise InputError("panel", "--http-port", f"must be in 0-65535, got {args.http_port}")
    try:
        from quadsim.panel.app import Panel
    except ImportError as exc:
        raise InputError("panel", "(extra)", f"needs viser: pip install 'quadsim[panel]' ({exc})") from None
    if args.check and not args.screenshot:
        raise InputError("panel", "--check", "needs --screenshot FILE")
    replay = None
    if args.replay is not None:
        from quadsim.panel.replay import load_replay

        replay = load_replay(args.replay)  # bad input stops here, before any server starts
    panel = Panel(args.robot, args.variant, args.params, port=args.port, host=args.host, http_port=args.http_port)
    try:
        url = panel.start()
        if replay is not None:
            panel.show_replay(replay)
            panel.replay_tick.value = max(0, min(args.tick, replay.n - 1))
        if args.screenshot:
            return _screenshot(args, url)
        print(url, flush=True)
        stop = threading.Event()
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: stop.set())
        stop.wait()
    finally:
        panel.stop()
    return 0


def _screenshot(args, url: str) -> int:
    import sys
    from pathlib import Path

    from quadsim.common.fileio import write_atomic
    from quadsim.panel.screenshot import MIN_SIMILARITY, capture, structure_similarity, with_banner

    png = capture(url, tab="Replay" if args.replay else None)
    if args.check:
        try:
            old = Path(args.screenshot).read_bytes()
        except FileNotFoundError:
            old = None
        score = 0.0 if old is None else structure_similarity(png, old)
        if score < MIN_SIMILARITY:
            print(f"{args.screenshot}: differs from a fresh picture in structure (similarity {score:.3f} < "
                  f"{MIN_SIMILARITY}); regenerate it with the same command without --check", file=sys.stderr)
            return 1
        print(f"{args.screenshot}: up to date (structure similarity {score:.3f})")
        return 0
    command = " ".join(["quadsim panel"] + (["--replay", args.replay, "--tick", str(args.tick)] if args.replay else [])
                       + ["--screenshot", args.screenshot])
    write_atomic(args.screenshot, with_banner(png, command))
    print(f"wrote {args.screenshot}")
    return 0
