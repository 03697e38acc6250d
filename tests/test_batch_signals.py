"""A batch survives its signals: SIGINT, SIGTERM and SIGKILL of the main process, a second run into the
same folder, a worker count above the episodes, and a grid too large to start by accident.

Real processes and real signals: each test starts `quadsim compare` (or robustness), waits for its first
recorded episode, signals it and checks what is left: the exit status and its one line, the episodes
kept, and no worker process alive.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from quadsim.studies import batch
from quadsim.studies.batch import EPISODES_FILE, read_results
from quadsim.common.errors import InputError

from .conftest import ROOT

pytestmark = pytest.mark.slow  # real batches, killed and resumed

SMALL = {"variants": {"thesis": {"params": {}}, "shifted": {"base": "body_shift", "params": {}}}}
AMOUNT = 15.0  # one short turn cycle: about a second an episode
SCENARIOS = 3  # 6 episodes: a signal after the first leaves some to cancel
STOP_WITHIN_S = 5.0  # "within a second", with room for a loaded machine


@pytest.fixture
def small_file(tmp_path):
    f = tmp_path / "small.yaml"
    f.write_text(yaml.safe_dump(SMALL))
    return f


def _start(*args, stdout=subprocess.DEVNULL):
    """The real CLI in its own session (a group signal reaches it and its workers, not pytest)."""
    env = dict(os.environ, PYTHONHASHSEED="0")
    return subprocess.Popen([sys.executable, "-m", "quadsim", *map(str, args)], cwd=ROOT, env=env,
                            stdout=stdout, stderr=subprocess.PIPE, text=True, start_new_session=True)


def _compare(small_file, out, *extra, workers=2, stdout=subprocess.DEVNULL):
    return _start("compare", small_file, "--gait", "turn", "--amount", AMOUNT, "--scenarios", SCENARIOS,
                  "--out", out, "--workers", workers, "--no-progress", *extra, stdout=stdout)


def _children(pid: int) -> list[int]:
    try:
        return [int(x) for x in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except FileNotFoundError:
        return []


def _cmdline(pid: int) -> bytes:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except FileNotFoundError:
        return b""


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat[stat.rindex(")") + 2] != "Z"  # a zombie has exited


def _wait_for_episodes(jsonl: Path, n: int, proc, timeout_s: float = 240.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if jsonl.exists() and jsonl.read_bytes().count(b"\n") >= n:
            return
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.02)
    raise AssertionError(f"no {n} episodes in {jsonl} after {timeout_s} s")


def _wait_for_workers(pid: int, n: int, timeout_s: float = 60.0) -> list[int]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        kids = _children(pid)
        if len(kids) >= n:
            return kids
        time.sleep(0.02)
    raise AssertionError(f"process {pid} has not {n} workers")


def _stopped(proc, sig, group=False, workers=2, jsonl=None):
    """Signal the running batch once it has recorded an episode; returns (status, stderr lines, seconds
    to stop, its worker pids, episodes recorded when signalled)."""
    _wait_for_episodes(jsonl, 1, proc)
    kids = _wait_for_workers(proc.pid, workers) if workers > 1 else []
    _ORPHANS.extend(kids)
    before = len(read_results(jsonl))
    t0 = time.monotonic()
    (os.killpg if group else os.kill)(proc.pid, sig)
    try:
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    return proc.returncode, err.strip().splitlines(), time.monotonic() - t0, kids, before


@pytest.fixture(autouse=True)
def _no_orphans():
    """Whatever a failing test leaves running (workers that outlived their batch) is killed after it."""
    yield
    for pid in _ORPHANS:
        if _alive(pid) and b"quadsim" in Path(f"/proc/{pid}/cmdline").read_bytes():  # not a reused pid
            os.kill(pid, signal.SIGKILL)
    _ORPHANS.clear()


_ORPHANS: list[int] = []


def _check_stopped(status, lines, took_s, kids, before, jsonl, want_status, signame):
    assert status == want_status, lines
    assert took_s < STOP_WITHIN_S
    assert len(lines) == 1 and "Traceback" not in lines[0], lines
    kept = read_results(jsonl)
    assert lines[0].startswith(f"quadsim: interrupted by {signame}: {len(kept)} of 6 episodes kept in ")
    assert before <= len(kept) < 6, "the signal must land mid-batch"
    time.sleep(0.5)
    assert not [k for k in kids if _alive(k)], "a worker outlived the batch"
    assert len(read_results(jsonl)) == len(kept)  # the cancelled episodes never arrive
    lines = jsonl.read_text().splitlines()
    assert all(json.loads(line)["status"] == "ok" for line in lines)  # whole lines, whole episodes


def test_sigterm_to_the_main_process_stops_keeps_the_finished_and_kills_the_workers(small_file, tmp_path):
    out = tmp_path / "out"
    proc = _compare(small_file, out)
    got = _stopped(proc, signal.SIGTERM, jsonl=out / EPISODES_FILE)
    _check_stopped(*got, out / EPISODES_FILE, 143, "SIGTERM")


def test_sigint_to_the_main_process_stops_at_once_instead_of_running_the_rest(small_file, tmp_path):
    out = tmp_path / "out"
    proc = _compare(small_file, out)
    got = _stopped(proc, signal.SIGINT, jsonl=out / EPISODES_FILE)
    _check_stopped(*got, out / EPISODES_FILE, 130, "SIGINT")


def test_ctrl_c_to_the_whole_process_group_stops_once_with_one_line(small_file, tmp_path):
    """A terminal's Ctrl-C reaches the workers too: they leave it to the main process, so there is one
    line and no worker traceback."""
    out = tmp_path / "out"
    proc = _compare(small_file, out)
    got = _stopped(proc, signal.SIGINT, group=True, jsonl=out / EPISODES_FILE)
    _check_stopped(*got, out / EPISODES_FILE, 130, "SIGINT")


def test_sigterm_of_a_serial_batch_stops_the_running_episode(small_file, tmp_path):
    out = tmp_path / "out"
    proc = _compare(small_file, out, workers=1)
    got = _stopped(proc, signal.SIGTERM, workers=1, jsonl=out / EPISODES_FILE)
    _check_stopped(*got, out / EPISODES_FILE, 143, "SIGTERM")


def test_sigkill_of_the_main_process_takes_its_workers_and_closes_the_pipe(small_file, tmp_path):
    """SIGKILL runs no handler: the workers die with their parent (the kernel's parent-death signal), so
    the output pipe they inherited closes and a caller reading it is not left hanging."""
    out = tmp_path / "out"
    proc = _compare(small_file, out, stdout=subprocess.PIPE)
    _wait_for_episodes(out / EPISODES_FILE, 1, proc)
    kids = _wait_for_workers(proc.pid, 2)
    _ORPHANS.extend(kids)
    os.kill(proc.pid, signal.SIGKILL)  # the main process alone, not its group
    proc.communicate(timeout=15)  # returns only once every holder of the pipes is gone
    time.sleep(0.2)
    assert not [k for k in kids if _alive(k)]
    assert 1 <= len(read_results(out / EPISODES_FILE)) < 6


def test_an_interrupted_batch_resumes_where_it_stopped(small_file, tmp_path):
    out = tmp_path / "out"
    proc = _compare(small_file, out)
    status, *_ = _stopped(proc, signal.SIGTERM, jsonl=out / EPISODES_FILE)
    assert status == 143
    kept = read_results(out / EPISODES_FILE)
    again = _compare(small_file, out)
    _, err = again.communicate(timeout=600)
    assert again.returncode == 0, err
    keys = [json.loads(line)["key"] for line in (out / EPISODES_FILE).read_text().splitlines()]
    assert len(keys) == 6 and len(set(keys)) == 6  # none lost, none run twice
    after = read_results(out / EPISODES_FILE)
    assert all(after[k] == v for k, v in kept.items())
    assert (out / "summary.md").exists()


def test_a_second_compare_into_the_same_folder_is_refused_with_one_line(small_file, tmp_path):
    out = tmp_path / "out"
    first = _compare(small_file, out, workers=1)  # one episode at a time: it is still running when the second asks
    _wait_for_episodes(out / EPISODES_FILE, 1, first)
    _ORPHANS.extend(_children(first.pid))
    second = _compare(small_file, out)
    _, err2 = second.communicate(timeout=120)
    _, err1 = first.communicate(timeout=600)
    assert second.returncode == 2 and first.returncode == 0, (err1, err2)
    lines = err2.strip().splitlines()
    assert len(lines) == 1 and f"{out}: --out: another quadsim compare or robustness" in lines[0]
    keys = [json.loads(line)["key"] for line in (out / EPISODES_FILE).read_text().splitlines()]
    assert sorted(keys) == sorted(set(keys)) and len(keys) == 6  # every episode once
    assert sorted(p.name for p in out.iterdir()) == [EPISODES_FILE, "summary.csv", "summary.md"]  # no lock file


HOLD = ("import sys, time; from quadsim.studies.batch import folder_lock\n"
        "with folder_lock(sys.argv[1]):\n    print('locked', flush=True); time.sleep(60)\n")


@pytest.fixture
def held_folder(tmp_path):
    """A results folder another process holds locked, as a running compare does."""
    out = tmp_path / "busy"
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(out)], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "locked"
    yield out
    holder.kill()
    holder.wait()


@pytest.mark.parametrize("command", ["compare", "robustness"])
def test_a_locked_folder_is_refused_before_any_episode_runs(command, small_file, held_folder):
    r = subprocess.run([sys.executable, "-m", "quadsim", command, str(small_file), "--gait", "turn", "--amount",
                        str(AMOUNT), "--scenarios", "1", "--out", str(held_folder), "--no-progress"],
                       cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "another quadsim compare or robustness" in r.stderr
    assert not any(held_folder.rglob(EPISODES_FILE))


def test_the_folder_lock_is_released_when_the_run_ends(tmp_path):
    out = tmp_path / "out"
    with batch.folder_lock(out):
        with batch.folder_lock(out):  # the same process again (run_batch inside compare): no deadlock
            pass
    r = subprocess.run([sys.executable, "-c", HOLD.replace("time.sleep(60)", "pass"), str(out)], cwd=ROOT,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == "locked", r.stderr
    assert list(out.iterdir()) == []


def _probe(task):
    """A runner that reports how many processes its batch forked (its parent's children)."""
    ppid = os.getppid()
    # Its forks only: the test process may still have children of earlier tests (a server being reaped).
    cmdline = Path(f"/proc/{ppid}/cmdline").read_bytes()
    forks = [c for c in _children(ppid) if _alive(c) and _cmdline(c) == cmdline]
    return {"key": task["key"], "hash": task["hash"], "status": "ok", "forked": len(forks),
            "worker": os.getpid() != task["parent"]}


def test_workers_are_capped_at_the_number_of_episodes(tmp_path):
    """--workers 64 for two episodes forks two workers, not 64; for one it runs in the main process."""
    parent = os.getpid()
    tasks = [{"key": f"v#{i}", "hash": "h", "parent": parent} for i in range(2)]
    results = batch.run_batch(tasks, tmp_path / "two", workers=64, progress=False, runner=_probe)
    assert all(r["worker"] for r in results) and max(r["forked"] for r in results) <= 2
    one = batch.run_batch(tasks[:1], tmp_path / "one", workers=64, progress=False, runner=_probe)
    assert not one[0]["worker"]


def _grid(tmp_path, sizes):
    f = tmp_path / "grid.yaml"
    params = {k: [round(0.1 * i, 1) for i in range(n)] for k, n in zip(("body_shift_mm", "leg_lift_mm",
                                                                         "turn_scale"), sizes)}
    f.write_text(yaml.safe_dump({"grids": [{"name": "g", "params": params}]}))
    return f


def test_a_200000_combination_grid_is_refused_at_once_without_yes(tmp_path):
    f = _grid(tmp_path, (100, 100, 20))
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "quadsim", "compare", str(f), "--out", str(tmp_path / "o")],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert time.monotonic() - t0 < 60
    assert r.returncode == 2 and "Traceback" not in r.stderr
    line, = r.stderr.strip().splitlines()
    assert f"{f}: grids: 200000 variants x 1 scenarios = 200000 episodes, more than 5000; pass --yes" in line
    assert not (tmp_path / "o").exists()


def test_robustness_counts_every_factor_group_against_the_limit(tmp_path):
    f = _grid(tmp_path, (10, 10, 10))  # 1000 variants: a compare may, six groups of it may not
    assert batch.check_batch_size(f, 5) == 5000
    with pytest.raises(InputError, match=r"1000 variants x 1 scenarios x 6 factor groups = 6000 episodes"):
        batch.check_batch_size(f, 1, groups=6)
    assert batch.check_batch_size(f, 1, groups=6, yes=True) == 6000
    r = subprocess.run([sys.executable, "-m", "quadsim", "robustness", str(f), "--scenarios", "1", "--out",
                        str(tmp_path / "o")], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "--yes" in r.stderr


@pytest.mark.parametrize("command", ["compare", "robustness"])
def test_help_states_the_batch_size_limit(command, cli):
    r = cli(command, "--help")
    assert r.returncode == 0 and "--yes" in r.stdout and "more than 5000 episodes" in " ".join(r.stdout.split())


def test_sigterm_to_robustness_stops_it_with_one_line_and_keeps_the_group_done(tmp_path):
    """robustness runs one comparison per factor group; a SIGTERM in the second group stops the study,
    keeps the first group's episode, and the group folder's lock goes with it."""
    f = tmp_path / "one.yaml"
    f.write_text(yaml.safe_dump({"variants": {"thesis": {"params": {}}}}))
    out = tmp_path / "study"
    proc = _start("robustness", f, "--gait", "turn", "--amount", AMOUNT, "--scenarios", 1, "--out", out,
                  "--no-progress")
    first = out / "friction" / EPISODES_FILE
    _wait_for_episodes(first, 1, proc)
    os.kill(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143
    line, = err.strip().splitlines()
    assert line.startswith("quadsim: interrupted by SIGTERM: ") and "the same command runs the rest" in line
    assert len(read_results(first)) == 1 and not (out / "summary.md").exists()
    with batch.folder_lock(out), batch.folder_lock(out / "mass"):  # nothing holds them any more
        pass
