"""A report folder survives a kill -9 while `quadsim report` writes it: the folder holds the old report
or the new one, never a mix, and the next run leaves no temporary file or folder behind.

Each test fills a folder with an old report and runs the real CLI writing a new one (from a saved log,
with another pass threshold, so report.json and report.md differ). An audit hook in that process counts
the file system operations that write beside or inside the folder (opening a file for writing, mkdir,
rename, remove, the renameat2 call) and the process sends itself SIGKILL just before the Nth: a real kill
at a chosen moment of the write, the same moment on every run.
"""
from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from .conftest import ROOT

pytestmark = pytest.mark.slow  # reports killed mid-write, episodes in pybullet

NEW = ("--threshold", "min_stability_margin_mm=20")  # the new report differs from the old in json and md

# argv: the folder's parent, the operation to die before (0: none), then the quadsim arguments.
KILL_AT = r"""
import os, signal, sys
parent, kill_at, n = sys.argv[1], int(sys.argv[2]), 0

def under(x):
    return isinstance(x, (str, bytes, os.PathLike)) and os.fsdecode(x).startswith(parent) \
        and ".quadsim-probe." not in os.fsdecode(x)  # the output folder check before the simulation

def hook(event, args):
    global n
    if event == "open":
        path, mode, flags = args
        tmpfile = getattr(os, "O_TMPFILE", 0)
        hit = under(path) and (any(c in mode for c in "wxa+") if isinstance(mode, str)
                               else bool(flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT))) \
            and not (tmpfile and flags & tmpfile == tmpfile)  # the unnamed probe file of that check
    elif event in ("os.rename", "os.mkdir", "os.remove", "os.rmdir", "shutil.rmtree"):
        hit = under(args[0])
    elif event == "ctypes.call_function":
        hit = any(under(a) for a in args[1] if isinstance(a, bytes))
    else:
        return
    if hit:
        n += 1
        if n == kill_at:
            os.kill(os.getpid(), signal.SIGKILL)

sys.addaudithook(hook)
import atexit
atexit.register(lambda: print(f"write operations: {n}", file=sys.stderr))
sys.argv = ["quadsim"] + sys.argv[3:]
from quadsim.cli.main import main
sys.exit(main())
"""


def _cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "quadsim", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=300, **kw)


def _new_report(log: Path, out: Path, kill_at: int):
    return subprocess.run([sys.executable, "-c", KILL_AT, str(out.parent), str(kill_at), "report", "--gait", "turn",
                           "--from-log", str(log), "--out", str(out), *NEW], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)


def _tree(d: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(d.iterdir())}


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """A saved episode log, the old and new reports of it (each written whole by an unkilled run), and
    how many write operations writing the new over the old takes."""
    d = tmp_path_factory.mktemp("reports")
    r = _cli("report", "--gait", "turn", "--amount", 15, "--log", "--out", d / "episode")
    assert r.returncode == 0, r.stderr
    log = d / "log.npz"
    shutil.copy(d / "episode" / "episode.npz", log)
    for name, extra in (("old", ()), ("new", NEW)):
        r = _cli("report", "--gait", "turn", "--from-log", log, "--out", d / name, *extra)
        assert r.returncode == 0, r.stderr
    old, new = _tree(d / "old"), _tree(d / "new")
    assert old["report.json"] != new["report.json"] and old["report.md"] != new["report.md"]
    count = d / "count"
    shutil.copytree(d / "old", count / "report")
    r = _new_report(log, count / "report", 0)
    assert r.returncode == 0, r.stderr
    ops = int(re.search(r"write operations: (\d+)", r.stderr).group(1))
    assert ops >= len(new) and _tree(count / "report") == new
    return log, old, new, ops


@pytest.mark.parametrize("moment", [0.1, 0.3, 0.5, 1.0])
def test_a_kill_during_the_write_leaves_the_old_report_or_the_new_one(moment, reports, tmp_path):
    """``moment``: how far through the write operations the kill lands (0: before the first, 1: before
    the last)."""
    log, old, new, ops = reports
    out = tmp_path / "report"
    out.mkdir()
    for name, data in old.items():
        (out / name).write_bytes(data)
    r = _new_report(log, out, 1 + round(moment * (ops - 1)))
    assert r.returncode == -signal.SIGKILL, r.stderr
    got = _tree(out)
    assert got == old or got == new, f"a mix: {sorted(n for n in got if got[n] != old.get(n))} new, the rest old"
    # the next run finishes the job and leaves nothing beside the report or inside it
    r = _cli("report", "--gait", "turn", "--from-log", log, "--out", out, *NEW)
    assert r.returncode == 0, r.stderr
    assert _tree(out) == new
    assert sorted(os.listdir(tmp_path)) == ["report"]


def test_a_folder_holding_other_files_is_refused_before_the_simulation_and_left_alone(tmp_path):
    out = tmp_path / "notes"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "report.md").write_text("an old report")
    t0 = time.monotonic()
    r = _cli("report", "--gait", "turn", "--amount", 90, "--out", out)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    line, = r.stderr.strip().splitlines()
    assert f"{out}: --out: holds 'notes.txt'" in line
    assert time.monotonic() - t0 < 30  # a 90 deg turn was not simulated first
    assert _tree(out) == {"notes.txt": b"mine", "report.md": b"an old report"}


def test_a_report_from_the_log_in_its_own_folder_keeps_that_log(reports, tmp_path):
    log, _, new, _ = reports
    out = tmp_path / "report"
    out.mkdir()
    shutil.copy(log, out / "episode.npz")
    r = _cli("report", "--gait", "turn", "--from-log", out / "episode.npz", "--out", out, *NEW)
    assert r.returncode == 0, r.stderr
    assert _tree(out) == {**new, "episode.npz": log.read_bytes()}


def test_a_symbolic_link_as_the_report_folder_is_refused_and_left_alone(tmp_path):
    """The folder is replaced whole, so a link to one would be replaced by a folder: refused instead."""
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real)
    r = _cli("report", "--gait", "turn", "--amount", 90, "--out", link)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    line, = r.stderr.strip().splitlines()
    assert f"{link}: --out: is a symbolic link" in line
    assert link.is_symlink() and list(real.iterdir()) == []
