"""``quadsim run``: simulate one walk or turn and print a one-screen summary."""
from __future__ import annotations

import sys

from quadsim.cli.common import (add_episode_args, add_gait_arg, add_gui_arg, add_log_arg, check_gui,
                                check_output_file, check_source_stance, episode_source, resolve_gait)


# What the one-screen summary says of the episode's contact rule (quadsim.sim.pybullet_engine.CONTACT_SAMPLING).
CONTACT_WORDS = {"interval": ", contacts over each control interval", "instant": ", contacts at each tick's end"}


def register(sub) -> None:
    p = sub.add_parser("run", help="simulate one walk or turn (pybullet or mujoco) and print what it achieved")
    add_gait_arg(p)
    add_episode_args(p)
    p.add_argument("--controller", choices=("python", "firmware", "image", "image_pwm"), default="python",
                   help="python: the WalkScript port; firmware: the C firmware (host build); image: the ARM "
                        "image on the emulated STM32L476, built with the gait parameters; image_pwm: the same, "
                        "the servos commanded from its 1 us PWM pulses instead of its float angles")
    add_gui_arg(p)
    p.add_argument("--record", metavar="OUT.gif", default=None, help="write a GIF (TinyRenderer, headless)")
    add_log_arg(p)
    p.set_defaults(func=run)


def run(args) -> int:
    # Imported here: pybullet loads only when a simulation runs, not for every quadsim command.
    from quadsim.sim.episode import EpisodeDiverged, run_episode, summarize_episode
    from quadsim.gait.walk import check_amount

    try:
        from stm32emu import EmulationError
    except ImportError:  # without the `image` extra no image runs, so none can fault
        EmulationError = ()

    resolve_gait(args)
    check_gui(args)
    if args.amount is not None:
        check_amount(args.gait, args.amount)
    check_output_file(args.log, "--log")
    check_output_file(args.record, "--record")
    source = episode_source(args)
    check_source_stance(args, source)
    try:
        log = run_episode(robot_file=args.robot, gait=args.gait, amount=args.amount, friction=args.friction,
                          seed=args.seed, physics_hz=args.physics_hz, controller=args.controller, gui=args.gui,
                          record=args.record, contact_sampling=args.contact_sampling, engine=args.engine, self_collision=args.self_collision, **source)
    except EpisodeDiverged as exc:
        print(f"quadsim: episode diverged: {exc}")
        if args.log and exc.log is not None:
            exc.log.save(args.log)
        return 1
    except EmulationError as exc:  # an image that faults on the emulated board: its one-line message
        print(f"quadsim: run: {exc}", file=sys.stderr)
        return 1
    if args.log:
        log.save(args.log)
    s = summarize_episode(log)
    m = log.meta
    print(f"{s['gait']} {m['amount']:g} {'deg' if s['gait'] == 'turn' else 'dm'}, variant {m['variant']}, "
          f"controller {m['controller']}, friction {s['friction']:g}, {m.get('engine', 'pybullet')} at {s['physics_hz']:g} Hz"
          f"{CONTACT_WORDS.get(m.get('contact_sampling'), '')}, "
          f"mass {s['total_mass_kg'] * 1000:.1f} g")
    if m.get("scenario") and "index" in m["scenario"]:
        from quadsim.model.scenarios import describe

        print(f"scenario {m['scenario']['index']}: {describe(m['scenario'])}")
    if s["gait"] == "turn":
        print(f"yaw: commanded {s['commanded']:.1f} deg, achieved {s['achieved']:.1f} deg "
              f"(error {s['heading_drift_deg']:+.1f} deg)")
        print(f"body centre drift: {s['lateral_drift_mm']:.1f} mm "
              f"(forward {s['forward_mm']:+.1f}, left {s['lateral_mm']:+.1f})")
    else:
        print(f"distance: commanded {s['commanded']:.1f} mm, achieved {s['achieved']:.1f} mm forward")
        print(f"lateral drift: {s['lateral_drift_mm']:+.1f} mm (left positive), "
              f"heading drift {s['heading_drift_deg']:+.1f} deg")
    print(f"falls: {'YES' if s['fell'] else 'no'} (max tilt {s['max_tilt_deg']:.1f} deg), "
          f"body contact: {s['body_contact_ticks']} ticks")
    print(f"duration: {s['duration_s']:.2f} s simulated ({s['ticks']} control ticks, incl. settling)")
    if m.get("unreachable_ticks"):
        print(f"warning: {m['unreachable_ticks']} ticks with an unreachable foot target (last command held)")
    if args.record:
        print(f"wrote {args.record}")
    if args.log:
        print(f"wrote {args.log}")
    return 0
