"""One command-line convention: every command spells a shared option the same way, shows its defaults
in --help, lists the registered variants, and refuses --gui without a display."""
import argparse
import os
import re

import pytest
import yaml

from quadsim.cli.common import GAITS, resolve_gait
from quadsim.cli.main import DESCRIPTION, build_parser

from .conftest import ROOT, run_cli
from .refusals import ROBOT_TEXT, assert_refused, edited, write

SIMULATING = ("run", "report", "compare", "robustness", "tune", "serve", "validate")
ROBOT_ONLY = ("crosscheck",)  # both engines at their defaults, so no --physics-hz
# The arguments each command needs before the shared ones parse.
REQUIRED = {
    "run": [], "report": ["--out", "d"], "compare": ["v.yaml", "--out", "d"], "robustness": ["v.yaml", "--out", "d"],
    "tune": ["--out", "d"], "serve": ["--pty"], "validate": ["--seeds", "1", "--out", "d"],
    "crosscheck": ["--out", "d"], "level": ["--heights", "0", "0", "0", "0", "--out", "r.yaml"],
    "trim-turn": ["--commanded-deg", "360", "--measured-deg", "350", "--out", "t.yaml"], "panel": [],
}
GAIT_COMMANDS = ("run", "report", "compare", "robustness", "tune")
ROBOT_COMMANDS = SIMULATING + ROBOT_ONLY + ("level", "panel")
VARIANT_COMMANDS = ("run", "report", "tune", "serve", "trim-turn", "level", "panel")


def parse(*argv):
    return build_parser().parse_args([str(a) for a in argv])


def subparsers() -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


@pytest.mark.parametrize("command", GAIT_COMMANDS)
@pytest.mark.parametrize("gait", GAITS)
def test_every_gait_command_takes_the_same_gait_option(command, gait):
    args = parse(command, *REQUIRED[command], "--gait", gait)
    assert resolve_gait(args) == gait
    assert resolve_gait(parse(command, *REQUIRED[command])) == "turn"


@pytest.mark.parametrize("command", ROBOT_COMMANDS)
def test_every_command_that_simulates_takes_the_robot_file(command):
    assert parse(command, *REQUIRED[command], "--robot", "mine.yaml").robot == "mine.yaml"
    assert parse(command, *REQUIRED[command]).robot is None  # the packaged urdf/robot.yaml


@pytest.mark.parametrize("command", SIMULATING)
def test_every_simulating_command_takes_the_physics_rate(command):
    assert parse(command, *REQUIRED[command], "--physics-hz", 2000).physics_hz == 2000.0
    assert parse(command, *REQUIRED[command]).physics_hz is None


@pytest.mark.parametrize("command", VARIANT_COMMANDS)
def test_every_gait_choosing_command_takes_variant_and_params(command):
    args = parse(command, *REQUIRED[command], "--variant", "sweep_hold", "--params", "g.yaml")
    assert (args.variant, args.params) == ("sweep_hold", "g.yaml")
    assert parse(command, *REQUIRED[command]).variant == "thesis"


def test_the_log_has_one_name():
    assert parse("run", "--log", "ep.npz").log == "ep.npz"
    assert parse("report", "--out", "d", "--log").log is True
    assert parse("report", "--out", "d").log is False


def test_the_earlier_spellings_still_parse_as_the_new():
    """Committed results name `quadsim report turn ...`, `quadsim tune turn ...` and `--save-log`."""
    for command in ("report", "tune"):
        old, new = parse(command, "straight", "--out", "d"), parse(command, "--gait", "straight", "--out", "d")
        resolve_gait(old), resolve_gait(new)
        assert {**vars(old), "old_gait": None} == vars(new)
    assert parse("report", "--out", "d", "--save-log").log is True
    for command in ("report", "tune"):
        assert "old_gait" not in subparsers()[command].format_usage()
        assert "--save-log" not in subparsers()[command].format_help()


def test_a_gait_given_twice_two_ways_is_refused(cli, tmp_path):
    r = cli("report", "turn", "--gait", "straight", "--out", tmp_path / "rep")
    assert_refused(r, "--gait", "turn", "straight")
    assert not any(tmp_path.iterdir())


def _shown(default) -> str:
    return str(default)


@pytest.mark.parametrize("command", sorted(REQUIRED) + ["robot", "urdf", "firmware", "client", "variants", "validate"])
def test_help_shows_every_default(command):
    p = subparsers()[command]
    text = " ".join(p.format_help().split())
    assert "see quadsim" not in text
    for a in p._actions:
        if not a.option_strings or a.help == argparse.SUPPRESS or a.default in (None, False, [], argparse.SUPPRESS):
            continue
        if isinstance(a, argparse._HelpAction):
            continue
        help_text = " ".join((a.help or "").split())
        assert "default" in help_text or f"(default: {_shown(a.default)})" in text, (command, a.dest)
    # and the options whose default is 'not given' say what that means, where it means something
    for flag in ("--robot", "--physics-hz", "--params", "--amount", "--contact-sampling", "--friction"):
        for a in p._actions:
            if flag in a.option_strings:
                assert "default" in (a.help or ""), (command, flag)


def test_help_says_the_defaults_in_the_words_of_the_shared_helpers():
    text = " ".join(subparsers()["run"].format_help().split())
    for piece in ("--gait {turn,straight} turn in place or walk straight (default: turn)",
                  "physics steps per second (default: 1000)", "(default: interval)",
                  "robot description YAML (default: urdf/robot.yaml)", "(default: thesis)", "(default: 0)"):
        assert piece in text, piece


def test_the_top_level_description_is_one_plain_sentence():
    r = run_cli("--help")
    assert r.returncode == 0
    assert DESCRIPTION in " ".join(r.stdout.split())
    assert DESCRIPTION.count(". ") == 0 and DESCRIPTION.endswith(".") and "`" not in DESCRIPTION


def test_the_spelled_out_engine_defaults_are_the_engines():
    from quadsim.cli import common
    from quadsim.sim import pybullet_engine

    assert common.DEFAULT_PHYSICS_HZ == pybullet_engine.DEFAULT_PHYSICS_HZ
    assert common.CONTACT_SAMPLING == pybullet_engine.CONTACT_SAMPLING
    assert common.DEFAULT_CONTACT_SAMPLING == pybullet_engine.DEFAULT_CONTACT_SAMPLING


# --- quadsim variants


def test_variants_lists_a_registry_exactly(tmp_path):
    from quadsim.cli.variants_cmd import listing

    f = write(tmp_path, "variants.yaml", yaml.safe_dump({
        "recommended_turn": "slow",
        "variants": {
            "thesis": {"description": "as written", "params": {}},
            "slow": {"description": "slower steps. Found by hand; see the docs.", "params": {"speed_steps_per_s": 0.5}},
            "long": {"description": " ".join(["word"] * 40), "params": {}},
        }}, sort_keys=False))
    assert listing(f) == [
        "  thesis  as written",
        "* slow    slower steps",
        "  long    " + " ".join(["word"] * 15) + " ...",
        "* the recommended turn (slow); run, report, tune, serve and panel take `--variant NAME`",
    ]


def test_variants_command_lists_every_registered_variant_and_marks_the_recommended_turn():
    from quadsim.gait.variants import load_variants, recommended_turn

    r = run_cli("variants")
    assert r.returncode == 0 and r.stderr == ""
    lines = r.stdout.splitlines()
    registered = list(load_variants())
    assert [line[2:].split()[0] for line in lines[:-1]] == registered
    assert [line.split()[1] for line in lines[:-1] if line.startswith("*")] == [recommended_turn()] == ["sweep_wide"]
    assert lines[-1].startswith("* the recommended turn (sweep_wide)")
    assert all(len(line) <= 100 for line in lines)


def test_the_readme_names_the_registrys_recommended_turn():
    from quadsim.gait.variants import recommended_turn

    readme = (ROOT / "README.md").read_text()
    assert f"`{recommended_turn()}`, the recommended turn" in " ".join(readme.split())


def test_the_recommended_turn_is_stored_once_and_checked(tmp_path):
    from quadsim.common.errors import InputError
    from quadsim.gait.variants import load_variants, load_variants_file

    text = (ROOT / "gaits" / "variants.yaml").read_text()
    assert len(re.findall(r"^recommended_turn: ", text, re.M)) == 1
    assert load_variants_file(ROOT / "gaits" / "variants.yaml")  # a compare reads the registry too
    f = write(tmp_path, "v.yaml", edited(text, "recommended_turn: sweep_wide", "recommended_turn: nosuch"))
    with pytest.raises(InputError, match="recommended_turn.*nosuch"):
        load_variants(f)


# --- --robot reaches the studies


def test_a_study_task_hashes_the_robot_file_by_content_not_by_its_default_path(tmp_path):
    from quadsim.gait.variants import load_variants_file
    from quadsim.model.robot import DEFAULT_ROBOT_FILE
    from quadsim.studies.batch import make_tasks

    variants = load_variants_file(ROOT / "gaits" / "robustness.yaml")[:1]
    scenario = [{"index": 0}]

    def task(robot_file):
        return make_tasks(variants, scenario, "turn", 10.0, 0, robot_file=robot_file)[0]

    assert task(str(DEFAULT_ROBOT_FILE)) == task(None) and task(None)["robot_file"] is None
    mine = write(tmp_path, "robot.yaml", ROBOT_TEXT)
    other = write(tmp_path, "heavier.yaml", edited(ROBOT_TEXT, "floor:", "# edited\nfloor:"))
    assert task(mine)["hash"] != task(None)["hash"]
    assert task(mine)["hash"] != task(other)["hash"]  # a comment only, but the file is not the same


@pytest.mark.parametrize("argv", [
    ["compare", "gaits/robustness.yaml", "--amount", 10, "--out", "{tmp}/c", "--no-progress"],
    ["robustness", "gaits/robustness.yaml", "--amount", 10, "--scenarios", 1, "--out", "{tmp}/r", "--no-progress"],
    ["tune", "--out", "{tmp}/t", "--budget", 1, "--no-progress"],
], ids=["compare", "robustness", "tune"])
def test_a_bad_robot_file_is_refused_before_a_study_runs(cli, tmp_path, argv):
    bad = write(tmp_path, "robot.yaml", "robot: [")
    args = [str(a).format(tmp=tmp_path) for a in argv]
    assert_refused(cli(*args, "--robot", bad, timeout=120), bad)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robot.yaml"]


# --- --gui without a display


@pytest.mark.parametrize("argv", [["run", "--amount", 5, "--gui"], ["serve", "--tcp", 0, "--gui", "--no-realtime"]],
                         ids=["run", "serve"])
@pytest.mark.parametrize("display", [None, ":97"], ids=["unset", "no_such_display"])
def test_gui_without_a_display_is_one_line_and_exit_2(tmp_path, argv, display):
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    if display is not None:
        env["DISPLAY"] = display
    r = subprocess.run([sys.executable, "-m", "quadsim", *map(str, argv)], cwd=ROOT, env=env, capture_output=True,
                       text=True, timeout=60)
    line = assert_refused(r, "--gui", "DISPLAY")
    assert display is None or display in line
    assert r.stdout == ""  # serve: refused before it announced a port
