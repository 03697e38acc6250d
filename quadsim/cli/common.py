"""Arguments shared by several subcommands: each shared option is spelled once, here."""
from __future__ import annotations

import argparse
import os
from pathlib import Path

GAITS = ("turn", "straight")
# The engine's defaults, spelled out so the command line does not import pybullet (a test keeps them
# equal to quadsim.sim.pybullet_engine's DEFAULT_PHYSICS_HZ, CONTACT_SAMPLING and DEFAULT_CONTACT_SAMPLING).
DEFAULT_PHYSICS_HZ = 1000.0
CONTACT_SAMPLING = ("instant", "interval")
DEFAULT_CONTACT_SAMPLING = "interval"


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's help ends with its default, unless the help says it already or there is none to
    show (None, a flag's False, an empty list)."""

    def _get_help_string(self, action):
        text = action.help or ""
        d = action.default
        if "default" in text or d is None or d is False or d == [] or d == argparse.SUPPRESS or not action.option_strings:
            return text
        return f"{text} (default: %(default)s)"


def add_robot_arg(p) -> None:
    """--robot FILE on every command that reads or simulates the robot; None is the packaged robot file,
    so a study's task hashes do not depend on where the checkout is."""
    p.add_argument("--robot", metavar="FILE", default=None, help="robot description YAML (default: urdf/robot.yaml)")


def robot_path(args) -> str:
    """--robot, or the packaged robot file's path when it was not given (for the commands that write from it)."""
    from quadsim.model.robot import DEFAULT_ROBOT_FILE

    return args.robot or str(DEFAULT_ROBOT_FILE)


def add_gait_arg(p, *, old_positional: bool = False) -> None:
    """--gait turn|straight. ``old_positional``: also take it as the first positional argument, as
    `quadsim report turn` and `quadsim tune turn` once did (committed results still name them so);
    resolve the two with :func:`resolve_gait`."""
    p.add_argument("--gait", choices=GAITS, default=None if old_positional else "turn",
                   help="turn in place or walk straight (default: turn)")
    if old_positional:
        p.add_argument("old_gait", nargs="?", choices=GAITS, default=None, help=argparse.SUPPRESS)


def resolve_gait(args) -> str:
    """The gait of --gait or of the old positional form (InputError when they disagree); default turn."""
    from quadsim.common.errors import InputError

    old = getattr(args, "old_gait", None)
    if old is not None and args.gait is not None and old != args.gait:
        raise InputError("--gait", "gait", f"given twice, as {old} and as --gait {args.gait}")
    args.gait = args.gait or old or "turn"
    return args.gait


def add_amount_arg(p, turn_default_deg: float = 90.0) -> None:
    p.add_argument("--amount", type=float, default=None,
                   help=f"degrees for turn (positive = left; default {turn_default_deg:g}), decimetres for straight "
                        "(default 1)")


def add_variant_args(p, *, variants_file: bool = False, what: str = "gait variant") -> None:
    """--variant NAME and --params FILE (and, with ``variants_file``, --variants FILE): which gait."""
    p.add_argument("--variant", metavar="NAME", default="thesis",
                   help=f"{what}; a name registered in gaits/variants.yaml (`quadsim variants` lists them)")
    p.add_argument("--params", metavar="FILE", default=None,
                   help="gait parameter YAML the variant's overrides go over, or a tuned.yaml "
                        "(default: gaits/default.yaml)")
    if variants_file:
        p.add_argument("--variants", metavar="FILE", default=None,
                       help="look --variant up in this variants file (a compare's VARIANTS.yaml: list, include or "
                            "grid) instead of the registry gaits/variants.yaml")


def add_physics_hz_arg(p) -> None:
    p.add_argument("--physics-hz", type=float, default=None, metavar="HZ", dest="physics_hz",
                   help=f"physics steps per second (default: {DEFAULT_PHYSICS_HZ:g})")


def add_friction_arg(p) -> None:
    p.add_argument("--friction", type=float, default=None, metavar="MU",
                   help="floor lateral friction coefficient (default: the robot file's floor.friction)")


def add_seed_arg(p, what: str = "seed of the scenario draw and the episode") -> None:
    p.add_argument("--seed", type=seed_arg, default=0, help=what)


def add_log_arg(p, *, into_out: bool = False) -> None:
    """--log: where the episode log (.npz) goes. ``into_out``: a flag writing DIR/episode.npz beside a
    report (the old spelling --save-log still works)."""
    if into_out:
        p.add_argument("--log", action="store_true", dest="log", help="also write the episode log, --out/episode.npz")
        p.add_argument("--save-log", action="store_true", dest="log", help=argparse.SUPPRESS)
    else:
        p.add_argument("--log", metavar="FILE.npz", default=None, help="write the episode log to this file")


def add_gui_arg(p) -> None:
    p.add_argument("--gui", action="store_true", help="open the pybullet GUI (needs a display)")


def check_gui(args) -> None:
    """InputError when --gui is asked for and no display can be opened: pybullet would fail inside X
    (an X error, or a process that exits) instead of saying so."""
    if not getattr(args, "gui", False) or getattr(args, "engine", None) == "mujoco":
        return  # MuJoCo has no GUI here: its adapter refuses --gui in its own words
    from quadsim.common.errors import InputError

    display = os.environ.get("DISPLAY")
    if not display:
        raise InputError("--gui", "DISPLAY", "no display to open the pybullet GUI on (DISPLAY is not set); "
                                             "run without --gui, or with --record OUT.gif for a picture")
    if not _display_opens(display):
        raise InputError("--gui", "DISPLAY", f"cannot open display {display!r} for the pybullet GUI; "
                                             "run without --gui, or with --record OUT.gif for a picture")


def _display_opens(display: str) -> bool:
    """Whether libX11 can open ``display`` (True when there is no libX11 to ask: pybullet then decides)."""
    import ctypes
    import ctypes.util

    name = ctypes.util.find_library("X11")
    if name is None:
        return True
    try:
        x11 = ctypes.CDLL(name)
    except OSError:
        return True
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    handle = x11.XOpenDisplay(display.encode())
    if not handle:
        return False
    x11.XCloseDisplay(handle)
    return True


def add_contact_sampling_arg(p) -> None:
    """--contact-sampling (run, report, compare, robustness, tune)."""
    p.add_argument("--contact-sampling", choices=CONTACT_SAMPLING, default=None, dest="contact_sampling",
                   help="what slip and belly contact see of a control tick: the contacts of its last physics step "
                        f"(instant) or of any step in it (interval) (default: {DEFAULT_CONTACT_SAMPLING})")


def add_scenario_ranges_arg(p, help_text: str | None = None) -> None:
    p.add_argument("--scenario-ranges", metavar="FILE", default=None, dest="scenario_ranges",
                   help=help_text or "YAML of factor: [low, high] for the scenario draw, e.g. "
                                     "gaits/scenarios_calibrated.yaml (default: quadsim.model.scenarios.RANGES)")


def add_level_feet_arg(p, help_text: str) -> None:
    p.add_argument("--level-feet", metavar="MM", type=float, default=None, dest="level_feet", help=help_text)


def add_thresholds_arg(p) -> None:
    p.add_argument("--thresholds", metavar="FILE", default=None,
                   help="pass criteria, a YAML of analysis.thresholds names, e.g. gaits/turn_pass.yaml "
                        "(default: analysis.thresholds.Thresholds)")


def add_workers_arg(p) -> None:
    p.add_argument("--workers", type=int, default=2, help="local worker processes")


def add_progress_arg(p) -> None:
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def add_engine_arg(p) -> None:
    """--engine (run, report, compare, robustness, tune); its choices are quadsim.sim.engine.ENGINES."""
    from quadsim.sim.engine import ENGINES

    p.add_argument("--engine", choices=ENGINES, default=None,
                   help="physics engine (default pybullet); mujoco needs the extra: pip install 'quadsim[mujoco]'")


def on_off(text: str) -> bool:
    """An on|off command-line value as a bool."""
    import argparse

    if text not in ("on", "off"):
        raise argparse.ArgumentTypeError(f"must be on or off, got {text!r}")
    return text == "on"


def add_self_collision_arg(p) -> None:
    """--self-collision on|off (run, report, compare, robustness, tune); None when not given: the
    default of quadsim.sim.pybullet_engine.DEFAULT_SELF_COLLISION (on)."""
    p.add_argument("--self-collision", type=on_off, default=None, dest="self_collision", metavar="on|off",
                   help="simulate link-link contact (a leg against the body or another leg; default on); the "
                        "results committed before it existed were made with off")


def add_batch_args(p, out_help: str, scenarios_default: int, scenarios_help: str) -> None:
    """The arguments of a batch of (variant, scenario) episodes: compare and robustness."""
    p.add_argument("variants_file", metavar="VARIANTS.yaml", help="variants by list or grid (see gaits/variants.yaml)")
    add_gait_arg(p)
    add_amount_arg(p)
    add_robot_arg(p)
    p.add_argument("--out", metavar="DIR", required=True, help=out_help)
    add_workers_arg(p)
    p.add_argument("--scenarios", type=int, default=scenarios_default, help=scenarios_help)
    add_seed_arg(p, "seed of the scenario draw and the episodes")
    add_physics_hz_arg(p)
    add_contact_sampling_arg(p)
    add_self_collision_arg(p)
    add_engine_arg(p)
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="send the episodes to a Dask distributed scheduler (extra quadsim[cluster]; default: "
                        "local workers)")
    add_thresholds_arg(p)
    add_scenario_ranges_arg(p)
    p.add_argument("--reuse", metavar="OTHER_DIR", action="append", default=[],
                   help="copy in the episodes of the same tasks (same key and hash) from another results folder "
                        "of this command instead of running them; repeatable")
    add_progress_arg(p)
    p.add_argument("--check", action="store_true",
                   help="run nothing; exit 1 if DIR's episodes or summaries are not what these inputs give")


def check_batch_inputs(args) -> None:
    """Refuse bad counts and bad input files before anything runs (InputError, exit 2)."""
    from quadsim.studies.batch import load_variants_file
    from quadsim.common.errors import InputError
    from quadsim.model.scenarios import load_ranges

    resolve_gait(args)
    for name in ("scenarios", "workers"):
        if getattr(args, name) < 1:
            raise InputError(f"--{name}", name, f"must be >= 1, got {getattr(args, name)}")
    check_physics_hz(args.physics_hz)
    check_robot_file(args.robot)
    if not args.check:
        check_output_dir(args.out, "--out")
    load_variants_file(args.variants_file)
    load_ranges(args.scenario_ranges)
    if args.thresholds is not None:
        from analysis.thresholds import load_thresholds

        load_thresholds(args.thresholds)


def check_robot_file(robot_file) -> None:
    """Load --robot once before a batch starts, so a bad robot file is refused (InputError) up front."""
    if robot_file is not None:
        from quadsim.model.robot import load_robot

        load_robot(robot_file)


def report_check(why: list[str], out, command: str) -> int:
    """Print a --check verdict: each stale reason on stderr, or "up to date"; returns the exit status."""
    import sys

    for line in why:
        print(f"{line}; regenerate with `quadsim {command}` and the same arguments", file=sys.stderr)
    if not why:
        print(f"{out}: up to date")
    return 1 if why else 0


def add_episode_args(p) -> None:
    """What one simulated episode takes (report, run): the gait's amount and variant, the robot, the draw's
    scenario, the floor, the physics and the seed."""
    add_amount_arg(p)
    add_variant_args(p, variants_file=True)
    add_robot_arg(p)
    add_episode_source_args(p)
    add_friction_arg(p)
    add_physics_hz_arg(p)
    add_contact_sampling_arg(p)
    add_self_collision_arg(p)
    add_engine_arg(p)
    add_seed_arg(p)


def add_episode_source_args(p) -> None:
    """Which robot of a compare's draw one episode runs on (report, run); --variants comes with
    :func:`add_variant_args`."""
    p.add_argument("--scenario", type=int, default=None, metavar="K",
                   help="run on scenario K of the draw `quadsim compare` makes with the same --seed (0: nominal); "
                        "with compare's variants file, --amount, --seed and --thresholds this is its episode VARIANT#K "
                        "(default: the nominal robot, undrawn)")
    add_scenario_ranges_arg(p, "ranges of that draw, as compare's --scenario-ranges "
                               "(default: quadsim.model.scenarios.RANGES)")
    add_level_feet_arg(p, "level the robot's feet first, each foot's height read to +-MM, as compare's --level-feet "
                          "(with --scenario K, its episode VARIANT#K; default: no leveling)")


def refuse_params_with_variants(args) -> None:
    """InputError when both --variants and --params are given (report, run, trim-turn)."""
    from quadsim.common.errors import InputError

    if args.variants is not None and args.params is not None:
        raise InputError("--params", "params", "cannot be combined with --variants (its variants are over "
                                                "gaits/default.yaml, as in compare)")


def gait_params(args):
    """The GaitParams of --variant over --params, or of --variant in --variants (trim-turn, level); a bad
    combination, file or name is an InputError (exit 2)."""
    refuse_params_with_variants(args)
    if args.variants is not None:
        from quadsim.studies.batch import find_variant

        return find_variant(args.variants, args.variant).params
    from quadsim.gait.variants import resolve_params

    return resolve_params(args.variant, args.params)


def episode_source(args) -> dict:
    """run_episode keyword arguments (variant, params_file, params, scenario) for the arguments of
    :func:`add_episode_source_args`; a bad combination or file is an InputError (exit 2)."""
    from quadsim.common.errors import InputError
    from quadsim.model.scenarios import load_ranges, scenario_at

    refuse_params_with_variants(args)
    if args.scenario_ranges is not None and args.scenario is None:
        raise InputError("--scenario-ranges", "scenario_ranges", "needs --scenario K")
    out = {"variant": args.variant, "params_file": args.params, "params": None, "scenario": None}
    if args.variants is not None:
        from quadsim.studies.batch import find_variant

        out["params"] = find_variant(args.variants, args.variant).params
    if args.scenario is not None:
        if args.scenario < 0:
            raise InputError("--scenario", "scenario", f"must be >= 0 (0 is the nominal robot), got {args.scenario}")
        if args.scenario >= MAX_SCENARIO_INDEX:
            raise InputError("--scenario", "scenario", f"must be < {MAX_SCENARIO_INDEX}, got {args.scenario}")
        out["scenario"] = scenario_at(args.scenario, args.seed, load_ranges(args.scenario_ranges))
    if getattr(args, "level_feet", None) is not None:
        out["scenario"] = _leveled(args, out)
    return out


def _leveled(args, source: dict) -> dict:
    """The episode's scenario (the nominal robot without --scenario) with its feet leveled, as compare's
    --level-feet levels it."""
    from quadsim.gait.walk import rest_stance
    from quadsim.model.leveling import check_level_resolution, level_scenario
    from quadsim.model.robot import default_robot, load_robot
    from quadsim.gait.variants import resolve_params

    resolution = check_level_resolution(args.level_feet, "--level-feet")
    params = source["params"] or resolve_params(source["variant"], source["params_file"])
    robot = default_robot() if args.robot is None else load_robot(args.robot)
    return level_scenario(robot, rest_stance(params), source["scenario"] or {"index": 0}, args.seed, resolution)[0]


# Scenario K is drawn after the K before it: a larger index is a typo, and would take hours to reach.
MAX_SCENARIO_INDEX = 100_000


def check_physics_hz(physics_hz) -> None:
    """InputError unless --physics-hz is None or a rate the simulation takes (as run_episode checks it),
    so a batch refuses it instead of recording every episode as failed."""
    if physics_hz is None:
        return
    import math

    from quadsim.common.errors import InputError

    lo_hz, hi_hz = 50.0, 20000.0  # the control rate, and run_episode's ceiling
    if not (math.isfinite(physics_hz) and lo_hz <= physics_hz <= hi_hz):
        raise InputError("--physics-hz", "physics_hz", f"must be in [{lo_hz:g}, {hi_hz:g}], got {physics_hz}")


SEED_LIMIT = 2**63  # a seed is a non-negative 64-bit integer (numpy's generators take any such)


def seed_arg(text: str) -> int:
    """argparse type of every --seed: an integer in [0, 2**63)."""
    import argparse

    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text[:200]!r}") from None
    if not 0 <= value < SEED_LIMIT:
        raise argparse.ArgumentTypeError(f"must be an integer in [0, 2**63), got {text[:200]}")
    return value


def _nearest_existing(path: Path) -> Path:
    p = path
    while not os.path.lexists(p) and p.parent != p:
        p = p.parent
    return p


def _probe_folder(folder: Path, given, flag: str) -> None:
    """InputError unless a file can be created in ``folder`` (or, when it does not exist yet, in the
    nearest folder above it, where write_atomic would create it). Tried, since permission bits do not
    tell (root, read-only mounts, /proc): with an unnamed file (O_TMPFILE), which a kill cannot leave
    behind, or where the file system has none, with a named one removed at once."""
    import errno
    import tempfile

    from quadsim.common.errors import InputError

    existing = _nearest_existing(folder)
    if not existing.is_dir():
        raise InputError(str(given), flag, f"cannot write: {existing} is not a folder")
    try:
        try:
            os.close(os.open(existing, os.O_TMPFILE | os.O_WRONLY, 0o600))
        except (AttributeError, OSError) as exc:
            if isinstance(exc, OSError) and exc.errno not in (errno.EOPNOTSUPP, errno.EISDIR, errno.EINVAL):
                raise
            fd, probe = tempfile.mkstemp(prefix=".quadsim-probe.", dir=existing)
            os.close(fd)
            os.unlink(probe)
    except OSError as exc:
        raise InputError(str(given), flag, f"cannot write: cannot create a file in {existing}: "
                                           f"{exc.strerror or exc}") from None


def check_output_file(path, flag: str) -> None:
    """Refuse, before anything runs, an output file that could not be written (InputError naming the
    path as given): a folder, or a place where no file can be created."""
    if path is None:
        return
    from quadsim.common.errors import InputError

    p = Path(path)
    if p.is_dir():
        raise InputError(str(path), flag, "cannot write: is a folder; give a file name")
    _probe_folder(p.parent, path, flag)


def check_output_dir(path, flag: str) -> None:
    """Refuse, before anything runs, an output folder that could not be written (InputError naming the
    path as given): an existing file, or a place where no folder can be created."""
    from quadsim.common.errors import InputError

    p = Path(path)
    if os.path.lexists(p) and not p.is_dir():
        raise InputError(str(path), flag, "cannot write: is a file, not a folder")
    _probe_folder(p, path, flag)


STANCE_FIELDS = "leg_x_pos_mm, leg_z_retracted_mm, leg_stretch_half_mm, belly_y_mm"


def check_reachable_stance(params, robot_file, source: str, prefix: str = "") -> None:
    """InputError naming ``source`` and the stance fields when the robot cannot stand in the gait's rest
    stance (a foot out of reach or past a servo limit): nothing could run."""
    from quadsim.common.errors import InputError
    from quadsim.gait.walk import rest_stance
    from quadsim.model.kinematics import UnreachableError, servos_from_feet
    from quadsim.model.robot import default_robot, load_robot

    robot = default_robot() if robot_file is None else load_robot(robot_file)
    try:
        servos_from_feet(robot, rest_stance(params))
    except UnreachableError as exc:
        fields = ", ".join(f"{prefix}{f}" for f in STANCE_FIELDS.split(", "))
        raise InputError(source, fields, f"the robot cannot stand in this gait's rest stance: {exc}") from None


def check_gait_stance(args, params) -> None:
    """:func:`check_reachable_stance` for the gait of --variant over --params, or in --variants (level)."""
    from quadsim.gait.variants import VARIANTS_FILE

    if args.params is not None:
        where, prefix = args.params, ""
    else:
        where, prefix = args.variants or VARIANTS_FILE, f"variants.{args.variant}.params."
    check_reachable_stance(params, getattr(args, "robot", None), str(where), prefix)


def check_source_stance(args, source: dict) -> None:
    """:func:`check_reachable_stance` for an episode source of :func:`episode_source` (run, report)."""
    from quadsim.gait.variants import VARIANTS_FILE, resolve_params

    if source["params"] is not None:
        params, where, prefix = source["params"], args.variants, f"variants.{args.variant}.params."
    else:
        params = resolve_params(source["variant"], source["params_file"])
        if source["params_file"] is not None:
            where, prefix = source["params_file"], ""
        else:
            where, prefix = str(VARIANTS_FILE), f"variants.{source['variant']}.params."
    check_reachable_stance(params, getattr(args, "robot", None), str(where), prefix)
