"""Arguments shared by several subcommands."""
from __future__ import annotations

import os
from pathlib import Path

from quadsim.model.robot import DEFAULT_ROBOT_FILE


def add_robot_arg(p) -> None:
    p.add_argument("--robot", metavar="FILE", default=str(DEFAULT_ROBOT_FILE),
                   help="robot description YAML (default: urdf/robot.yaml)")


def add_contact_sampling_arg(p) -> None:
    """--contact-sampling (run, report, compare, robustness, tune); its choices are quadsim.sim.pybullet_engine.CONTACT_SAMPLING,
    spelled out so the command line does not import pybullet (a test keeps them equal)."""
    p.add_argument("--contact-sampling", choices=("instant", "interval"), default=None, dest="contact_sampling",
                   help="what slip and belly contact see of a control tick: the contacts of its last physics step "
                        "(instant) or of any step in it (interval); default: see quadsim.sim.pybullet_engine")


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
    p.add_argument("--gait", choices=("turn", "straight"), default="turn")
    p.add_argument("--amount", type=float, default=None, help="deg for turn (default 90), dm for straight (default 1)")
    p.add_argument("--out", metavar="DIR", required=True, help=out_help)
    p.add_argument("--workers", type=int, default=2, help="local worker processes (default 2)")
    p.add_argument("--scenarios", type=int, default=scenarios_default, help=scenarios_help)
    p.add_argument("--seed", type=seed_arg, default=0, help="seed of the scenario draw and the episodes")
    p.add_argument("--physics-hz", type=float, default=None)
    add_contact_sampling_arg(p)
    add_self_collision_arg(p)
    add_engine_arg(p)
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="send the episodes to a Dask distributed scheduler (extra quadsim[cluster])")
    p.add_argument("--thresholds", metavar="FILE", default=None,
                   help="pass criteria (YAML of analysis.thresholds names), e.g. gaits/turn_pass.yaml")
    p.add_argument("--scenario-ranges", metavar="FILE", default=None,
                   help="YAML of factor: [low, high] for the scenario draw (default: the default ranges, quadsim.model.scenarios.RANGES), "
                        "e.g. gaits/scenarios_calibrated.yaml")
    p.add_argument("--reuse", metavar="OTHER_DIR", action="append", default=[],
                   help="copy in the episodes of the same tasks (same key and hash) from another results folder "
                        "of this command instead of running them; repeatable")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--check", action="store_true",
                   help="run nothing; exit 1 if DIR's episodes or summaries are not what these inputs give")


def check_batch_inputs(args) -> None:
    """Refuse bad counts and bad input files before anything runs (InputError, exit 2)."""
    from quadsim.studies.batch import load_variants_file
    from quadsim.common.errors import InputError
    from quadsim.model.scenarios import load_ranges

    for name in ("scenarios", "workers"):
        if getattr(args, name) < 1:
            raise InputError(f"--{name}", name, f"must be >= 1, got {getattr(args, name)}")
    check_physics_hz(args.physics_hz)
    if not args.check:
        check_output_dir(args.out, "--out")
    load_variants_file(args.variants_file)
    load_ranges(args.scenario_ranges)
    if args.thresholds is not None:
        from analysis.thresholds import load_thresholds

        load_thresholds(args.thresholds)


def report_check(why: list[str], out, command: str) -> int:
    """Print a --check verdict: each stale reason on stderr, or "up to date"; returns the exit status."""
    import sys

    for line in why:
        print(f"{line}; regenerate with `quadsim {command}` and the same arguments", file=sys.stderr)
    if not why:
        print(f"{out}: up to date")
    return 1 if why else 0


def add_episode_source_args(p) -> None:
    """Which gait and which robot one episode runs: a compare's variants file and scenario (report, run)."""
    p.add_argument("--variants", metavar="FILE", default=None,
                   help="look --variant up in this variants file (a compare's VARIANTS.yaml: list, include or "
                        "grid) instead of the registry gaits/variants.yaml")
    p.add_argument("--scenario", type=int, default=None, metavar="K",
                   help="run on scenario K of the draw `quadsim compare` makes with the same --seed (0: nominal); "
                        "with compare's variants file, --amount, --seed and --thresholds this is its episode VARIANT#K")
    p.add_argument("--scenario-ranges", metavar="FILE", default=None, dest="scenario_ranges",
                   help="ranges of that draw, as compare's --scenario-ranges (default: the default ranges)")
    p.add_argument("--level-feet", metavar="MM", type=float, default=None, dest="level_feet",
                   help="level the robot's feet first, each foot's height read to +-MM, as compare's --level-feet "
                        "(with --scenario K, its episode VARIANT#K)")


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
