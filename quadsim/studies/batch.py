"""Compare gait variants in batch: every (variant, scenario) episode, resumable, in parallel.

Results go to ``DIR/episodes.jsonl`` one line per finished episode (append-only and fsynced, so a
crash loses nothing); a rerun with the same DIR skips the episodes already there. ``summary.csv`` and
``summary.md`` rank the variants by pass rate over the scenarios, then by worst stability margin.
"""
from __future__ import annotations

import contextlib
import csv
import fcntl
import hashlib
import io
import json
import math
import os
import signal
import statistics
import sys
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Callable, Iterable

import yaml

from quadsim.common.errors import InputError
from quadsim.common.fileio import is_stale, repo_relative, write_atomic
from quadsim.gait.walk import check_amount, params_from_mapping, rest_stance, trimmed_turn_scale
from quadsim.common.interrupt import Interrupted, signals_deferred, stop_on_signals
from quadsim.model.leveling import check_level_resolution, level_scenario
from quadsim.model.robot import DEFAULT_ROBOT_FILE, default_robot, load_robot
from quadsim.model.scenarios import describe, describe_ranges, draw_scenarios, load_ranges
from quadsim.studies.seeds import load_seed_registry
from analysis.passrate import CONFIDENCE, overlap, percent_range, wilson_interval
# One variants loader, in variants.py; imported here where the batch code and its callers find it.
from quadsim.gait.variants import VARIANTS_FILE, Variant, find_variant, load_variants_file  # noqa: F401

EPISODES_FILE = "episodes.jsonl"
# Part of every task's hash. Bump it when a change to the simulation or the analysis changes what an
# episode reports: committed comparisons then fail their --check until rerun (the inputs alone
# cannot tell; a change to the controller's plans needs no bump: the hash covers each plan's digest).
# 2: the analysis starts when three feet support the robot.
# 3: a contact point above the floor with no force is not contact; the analysis starts once the
#    spawn drop is over (three feet in contact, |vz| < 5 mm/s).
# 4: a foot pybullet reports within the contact gap above the floor supports, on bumpy floors too.
RESULTS_VERSION = 4
# The contact rule of every episode made before there was a choice: a task with it carries no rule, so
# those episodes keep their hashes; a task under any other rule names it (and so hashes apart).
UNNAMED_CONTACT_SAMPLING = "instant"
GENERATOR = "quadsim compare"


def make_tasks(variants: Iterable[Variant], scenarios: list[dict], gait: str, amount: float, seed: int,
               physics_hz: float | None = None, robot_file: str | None = None,
               thresholds: dict | None = None, contact_sampling: str | None = None,
               trim_turn_deg: float | None = None, level_feet_mm: float | None = None,
               seed_in_key: bool = False, engine: str | None = None,
               self_collision: bool | None = None) -> list[dict]:
    """One task per (variant, scenario), each with a key and a hash of everything that shapes it
    (``thresholds``: Thresholds fields as a dict, None for the report's defaults), the controller's
    whole plan included, so a code change that alters a plan makes its episodes stale.
    ``contact_sampling``: see :func:`quadsim.sim.episode.run_episode`; None is the default. A task names
    its rule unless it is :data:`UNNAMED_CONTACT_SAMPLING`, so changing the default changes the hashes
    of the tasks that follow it, and no others. ``trim_turn_deg``: each robot's turn is first trimmed
    by a calibration turn of that many degrees (see :func:`run_task`); None: no trim, and no key.
    ``level_feet_mm``: each robot's feet are first leveled, their heights read to +-that many mm (see
    :func:`run_task`); None: no leveling, and no key. ``seed_in_key``: keys ``VARIANT@SEED#K`` instead of
    ``VARIANT#K``, for one folder of several draws (``quadsim validate``). ``engine``: the physics engine (None: pybullet); a
    task names it only when it is not pybullet, so every PyBullet task keeps its hash. ``self_collision``
    (None: the default, on): a task that simulates link-link contact says ``"self_collision": true``; one
    that does not carries no key, as every episode made before there was link-link contact, so those keep
    their hashes."""
    from quadsim.sim.engine import DEFAULT_ENGINE, check_engine
    from quadsim.sim.episode import commands_digest, contact_rule, self_collision_rule

    rule = contact_rule(contact_sampling, "--contact-sampling")
    engine = check_engine(engine, "--engine")
    robot_file = task_robot_file(robot_file)
    self_collision = self_collision_rule(self_collision, "--self-collision")
    if thresholds is not None and not thresholds.get("allow_self_collision", False):
        # The threshold at its default is left out, so thresholds made before it existed hash as they did.
        thresholds = {k: v for k, v in thresholds.items() if k != "allow_self_collision"}
    tasks = []
    for v in variants:
        commands = commands_digest(robot_file, v.params, gait, amount)
        for s in scenarios:
            t = {"variant": v.name, "params": v.params.to_dict(), "scenario": s, "gait": gait,
                 "amount": amount, "seed": seed, "physics_hz": physics_hz, "robot_file": robot_file,
                 "thresholds": thresholds, "commands": commands, "results_version": RESULTS_VERSION}
            if robot_file is not None:  # the file's content shapes the episode, not only its name
                t["robot_sha256"] = hashlib.sha256(Path(robot_file).read_bytes()).hexdigest()
            if rule != UNNAMED_CONTACT_SAMPLING:
                t["contact_sampling"] = rule
            if self_collision:
                t["self_collision"] = True
            if trim_turn_deg is not None:
                t["trim_turn_deg"] = float(trim_turn_deg)
            if level_feet_mm is not None:
                t["level_feet_mm"] = float(level_feet_mm)
            if engine != DEFAULT_ENGINE:
                t["engine"] = engine
            t["key"] = f"{v.name}@{seed}#{s['index']}" if seed_in_key else f"{v.name}#{s['index']}"
            t["hash"] = hashlib.sha256(json.dumps(t, sort_keys=True).encode()).hexdigest()[:16]
            tasks.append(t)
    return tasks


def task_robot_file(robot_file) -> str | None:
    """The robot file a task names: None for the packaged robot file (given or not), so a task's hash
    does not depend on where the checkout is; another file as the command line gave it."""
    if robot_file is None or Path(robot_file).resolve() == Path(DEFAULT_ROBOT_FILE).resolve():
        return None
    return str(robot_file)


def normal_contact_sampling(contact_sampling: str | None) -> str | None:
    """None for the default rule (given or not), else the rule; an unknown one is an InputError."""
    from quadsim.sim.episode import contact_rule
    from quadsim.sim.pybullet_engine import DEFAULT_CONTACT_SAMPLING

    rule = contact_rule(contact_sampling, "--contact-sampling")
    return None if rule == DEFAULT_CONTACT_SAMPLING else rule


def run_task(task: dict, thresholds=None) -> dict:
    """Run one episode and analyse it. Never raises: a failure is a result with its reason.

    ``thresholds`` (a Thresholds) wins over the task's own ``thresholds`` dict. With the task's
    ``trim_turn_deg``, the same robot first makes a calibration turn of that many degrees, and the
    episode runs with the ``turn_scale`` its measured yaw asks for (:func:`quadsim.gait.walk.trimmed_turn_scale`),
    as a builder trims a real robot; the result's ``trim`` records both. With the task's
    ``level_feet_mm``, the robot's feet are leveled before anything runs (:func:`quadsim.model.leveling.level_scenario`:
    their heights measured to +-that many mm, the servo offsets corrected), as a builder levels a real
    robot; the result's ``level`` records the heights and the correction.
    """
    from analysis.report import build_report
    from analysis.thresholds import Thresholds

    if thresholds is None and task.get("thresholds"):
        thresholds = Thresholds(**task["thresholds"])
    head = {"key": task["key"], "hash": task["hash"], "variant": task["variant"],
            "scenario": task["scenario"]["index"]}
    try:
        params = params_from_mapping(task["params"], f"task {task['key']}")
        extra = {}
        scenario = task["scenario"]
        if task.get("level_feet_mm") is not None:
            robot = default_robot() if task["robot_file"] is None else load_robot(task["robot_file"])
            scenario, extra["level"] = level_scenario(robot, rest_stance(params), scenario, task["seed"],
                                                      task["level_feet_mm"])
        scenario = {k: v for k, v in scenario.items() if k != "index"}
        if task.get("trim_turn_deg") is not None:
            calibration = build_report(_episode(task, params, task["trim_turn_deg"], scenario),
                                       Thresholds())["summary"]
            scale = trimmed_turn_scale(params.turn_scale, task["trim_turn_deg"], calibration["achieved"],
                                       f"task {task['key']} calibration turn")
            params = replace(params, turn_scale=scale)
            extra["trim"] = {"calibration_deg": task["trim_turn_deg"], "achieved_deg": calibration["achieved"],
                             "turn_scale": scale}
        log = _episode(task, params, task["amount"], scenario)
        log.meta["variant"] = task["variant"]
        report = build_report(log, thresholds or Thresholds())
        return {**head, "status": "ok", "summary": report["summary"], **extra}
    except Exception as exc:  # noqa: BLE001 - one bad episode must not stop the batch
        return {**head, "status": "failed", "reason": f"{type(exc).__name__}: {exc}"[:500]}


def _episode(task: dict, params, amount: float, scenario: dict):
    """The task's robot on ``scenario`` (its own, or that leveled) running ``params`` for ``amount``
    (deg or dm)."""
    from quadsim.sim.episode import run_episode

    with tempfile.TemporaryDirectory(prefix="quadsim-task-") as tmp:
        # The runner takes a complete gait file; this one holds exactly these parameters.
        gait_file = Path(tmp) / "gait.yaml"
        gait_file.write_text(yaml.safe_dump(params.to_dict(), sort_keys=True))
        return run_episode(robot_file=task["robot_file"], gait=task["gait"], amount=amount,
                           variant="thesis", params_file=gait_file, seed=task["seed"],
                           physics_hz=task["physics_hz"], scenario=scenario,
                           contact_sampling=task.get("contact_sampling", UNNAMED_CONTACT_SAMPLING),
                           engine=task.get("engine"),
                           self_collision=bool(task.get("self_collision", False)))


def read_results(path: Path) -> dict[str, dict]:
    """Finished results by key; a torn last line (crash mid-write) is cut off the file."""
    if not path.exists():
        return {}
    raw = path.read_bytes()
    if raw and not raw.endswith(b"\n"):
        raw = raw[: raw.rfind(b"\n") + 1]
        with open(path, "r+b") as f:
            f.truncate(len(raw))
    return _results_by_key(raw.decode())


def _results_by_key(text: str) -> dict[str, dict]:
    """The results of an episodes file's text by key, the last line of each key winning."""
    out: dict[str, dict] = {}
    for line in text.splitlines():
        try:
            r = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(r, dict) and "key" in r:
            out[r["key"]] = r
    return out


def reusable_results(dirs: Iterable[str | Path]) -> dict[tuple[str, str], dict]:
    """Results by (key, hash) from other runs' folders (``--reuse``), each read as a resume reads it
    but read only (a torn last line there is skipped, not cut off); the first folder's win. A folder
    without episodes is an InputError."""
    found: dict[tuple[str, str], dict] = {}
    for d in dirs:
        path = Path(d) / EPISODES_FILE
        if not path.is_file():
            raise InputError(str(path), "--reuse", f"no {EPISODES_FILE} in {d}")
        for key, r in _results_by_key(path.read_text()).items():
            found.setdefault((key, r.get("hash")), r)
    return found


def _append(path: Path, result: dict) -> None:
    line = (json.dumps(result, sort_keys=True) + "\n").encode()
    with signals_deferred():  # a stop signal waits for the whole line: no torn result
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, line)
            os.fsync(fd)
        finally:
            os.close(fd)


# Without --yes, a batch of more episodes than this is refused before its variants are expanded: at about
# a second per episode and worker that is an hour or more on two workers (every committed study is smaller).
MAX_EPISODES_WITHOUT_YES = 5000
# Folders this process has locked (resolved path -> (fd, holders)): a compare inside a locked robustness
# folder, or run_batch inside compare, takes its own lock only once.
_LOCKS: dict[Path, list] = {}


@contextlib.contextmanager
def folder_lock(out_dir: str | Path, command: str = "compare"):
    """Hold an exclusive lock (flock) on the results folder ``out_dir`` (made if missing) for the block;
    another process' run into the same folder is refused with an InputError (exit 2) instead of running
    every episode twice. The lock is on the folder itself: no lock file is left behind, and it goes
    with the process however it ends."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
        key = out.resolve()
    except OSError as exc:
        raise InputError(str(out_dir), "--out", f"cannot make the results folder: {exc.strerror or exc}") from None
    held = _LOCKS.get(key)
    if held is not None:
        held[1] += 1
    else:
        fd = os.open(key, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise InputError(str(out_dir), "--out", f"another quadsim compare or robustness is writing into this "
                                                    f"folder; wait for it to end or choose another --out") from None
        held = _LOCKS[key] = [fd, 1]
    try:
        yield out
    finally:
        held[1] -= 1
        if held[1] == 0:
            del _LOCKS[key]
            os.close(held[0])


def count_episodes(variants_file: str | Path, scenarios: int) -> tuple[int, int]:
    """(variants, episodes) a variants file asks for with ``scenarios`` scenarios each, counted without
    expanding its grids (0 variants for a file of the wrong shape: loading it says what is wrong)."""
    from quadsim.common.fileio import read_yaml

    data = read_yaml(variants_file)
    if not isinstance(data, dict):
        return 0, 0
    n = 0
    for section in ("include", "variants"):
        if isinstance(data.get(section), (list, dict)):
            n += len(data[section])
    grids = data.get("grids")
    for grid in grids if isinstance(grids, list) else []:  # a malformed file: the loader says what is wrong
        if isinstance(grid, dict) and isinstance(grid.get("params"), dict):
            n += math.prod(len(v) if isinstance(v, list) else 1 for v in grid["params"].values())
    return n, n * max(int(scenarios), 0)


def check_batch_size(variants_file: str | Path, scenarios: int, groups: int = 1, yes: bool = False) -> int:
    """The number of episodes of a batch (variants x scenarios x ``groups``); more than
    :data:`MAX_EPISODES_WITHOUT_YES` is an InputError unless ``yes``. Counted before anything is expanded."""
    variants, episodes = count_episodes(variants_file, scenarios)
    episodes *= groups
    if episodes > MAX_EPISODES_WITHOUT_YES and not yes:
        per = f" x {groups} factor groups" if groups > 1 else ""
        raise InputError(str(variants_file), "grids", f"{variants} variants x {scenarios} scenarios{per} = {episodes} "
                                                      f"episodes, more than {MAX_EPISODES_WITHOUT_YES}; pass --yes "
                                                      "to run them all")
    if episodes > MAX_EPISODES_WITHOUT_YES:
        print(f"{variants_file}: {episodes} episodes (--yes); expanding {variants} variants first", file=sys.stderr)
    return episodes


def run_batch(tasks: list[dict], out_dir: str | Path, *, workers: int = 2, scheduler: str | None = None,
              progress: bool = True, runner: Callable[[dict], dict] = run_task,
              reuse: dict[tuple[str, str], dict] | None = None, label: str = "compare") -> list[dict]:
    """Run every task not yet in ``out_dir``; returns all results in task order. ``reuse``: results by
    (key, hash) (:func:`reusable_results`); a pending task's is copied into ``out_dir`` instead of run,
    as a resume would keep it. ``label``: the progress bar's name (the command).

    The folder is locked for the run (:func:`folder_lock`). SIGINT or SIGTERM stops the run at once:
    every finished episode is already recorded, the running ones are cancelled (their workers killed),
    and :class:`quadsim.common.interrupt.Interrupted` says how many were kept; the same call resumes."""
    with folder_lock(out_dir) as out, stop_on_signals():
        jsonl = out / EPISODES_FILE
        done = read_results(jsonl)
        # A result counts only if it was made from the same inputs (same hash).
        pending = [t for t in tasks if done.get(t["key"], {}).get("hash") != t["hash"]]
        reuse = reuse or {}
        copied = [reuse[t["key"], t["hash"]] for t in pending if (t["key"], t["hash"]) in reuse]
        for result in copied:
            _append(jsonl, result)
            done[result["key"]] = result
        if copied:
            pending = [t for t in pending if (t["key"], t["hash"]) not in reuse]
            print(f"{out}: {len(copied)} episode{'s' if len(copied) != 1 else ''} reused", file=sys.stderr)
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(tasks), initial=len(tasks) - len(pending), unit="episode", desc=label,
                       dynamic_ncols=True)
        keys = {t["key"] for t in tasks}
        try:
            with contextlib.closing(_execute(pending, workers, scheduler, runner)) as results:
                for result in results:
                    _append(jsonl, result)
                    done[result["key"]] = result
                    if bar is not None:
                        bar.set_postfix_str(f"{result['key']} {result.get('status')}", refresh=False)
                        bar.update(1)
        except Interrupted as exc:
            on_file = read_results(jsonl)  # the file, not ``done``: the signal may land between the two
            kept = sum(1 for t in tasks if on_file.get(t["key"], {}).get("hash") == t["hash"])
            raise Interrupted(exc.signum, f"{kept} of {len(keys)} episodes kept in {jsonl}; the same command "
                                          "runs the rest") from None
        finally:
            if bar is not None:
                bar.close()
        return [done[t["key"]] for t in tasks]


def planned_duration_s(task: dict) -> float:
    """Simulated seconds of a task's gait (every WalkScript action lasts one step time), from the
    plan alone; inf when the task cannot be planned, so it is run early and fails early."""
    from quadsim.gait.walk import command_script

    try:
        params = params_from_mapping(task["params"], f"task {task['key']}")
        ws = command_script(params, task["gait"], task["amount"])
        return len(ws.script) * params.step_time_s * float(task.get("physics_hz") or 1.0)
    except Exception:  # noqa: BLE001 - only an ordering key; run_task reports the real error
        return math.inf


def longest_first(tasks: list[dict]) -> list[dict]:
    """Tasks by decreasing planned duration (stable), so no worker is left with a long episode at the
    end while the others idle (the longest-processing-time rule). Results are keyed, not ordered."""
    return sorted(tasks, key=planned_duration_s, reverse=True)


def _execute(tasks: list[dict], workers: int, scheduler: str | None, runner):
    if not tasks:
        return
    workers = min(workers, len(tasks))  # a worker more than there are episodes would only idle
    if scheduler or workers > 1:
        tasks = longest_first(tasks)
    if scheduler:
        try:
            from distributed import Client, as_completed
        except ImportError:
            raise InputError("--scheduler", "scheduler", "needs the optional extra: pip install 'quadsim[cluster]'") from None
        with Client(scheduler) as client:
            futures = client.map(runner, tasks, pure=False)
            for fut in as_completed(futures):
                yield fut.result()
        return
    if workers <= 1:
        for t in tasks:
            yield runner(t)
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed as fut_completed

    # fork on Linux: a worker starts in milliseconds with this process' imports (each episode opens
    # its own pybullet client, none is shared); spawn elsewhere, where fork is unsafe or missing.
    if sys.platform == "linux":
        from quadsim.sim import episode  # noqa: F401 - imported once here, inherited by every worker
        import analysis.report  # noqa: F401
    ctx = mp.get_context("fork" if sys.platform == "linux" else "spawn")
    lock_fds = [held[0] for held in _LOCKS.values()]
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init,
                               initargs=(os.getpid(), lock_fds))
    try:
        futs = [pool.submit(runner, t) for t in tasks]
        for f in fut_completed(futs):
            yield f.result()
    except BaseException:  # a stop signal, or the consumer gone: the running episodes are abandoned
        _kill_workers(pool)
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


# prctl(2) option: the signal the kernel sends a process when its parent dies.
_PR_SET_PDEATHSIG = 1


def _worker_init(parent_pid: int, lock_fds: list[int]) -> None:
    """A pool worker's start: it dies with its parent (even by SIGKILL, which no handler sees), leaves
    SIGINT to the parent (a Ctrl-C reaches the whole process group; the parent stops the batch), and
    does not hold the parent's folder locks. Workers stay in the parent's process group, so killing
    that group kills them too."""
    if sys.platform == "linux":
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        if os.getppid() != parent_pid:  # the parent died before the line above took effect
            os._exit(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    for fd in lock_fds:
        try:
            os.close(fd)  # closing a copy leaves the parent's lock held
        except OSError:
            pass


def _kill_workers(pool) -> None:
    """SIGKILL every worker process of a ProcessPoolExecutor and reap it."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for p in procs:
        try:
            p.kill()
        except (OSError, ValueError):
            pass
    for p in procs:
        try:
            p.join(1.0)
        except (OSError, ValueError, AssertionError):
            pass


# ---- summary -----------------------------------------------------------------------------------
# (summary key, column name, which end is worst, decimals)
FIGURES = (
    ("min_stability_margin_mm", "margin_mm", "min", 2),
    ("max_slip_mm_per_step", "slip_per_step_mm", "max", 2),
    ("max_slip_mm_per_stance_phase", "slip_per_phase_mm", "max", 2),
    ("total_slip_mm", "total_slip_mm", "max", 2),
    ("max_friction_use", "friction_use", "max", 3),
    ("goal_error", "goal_error", "max", 2),
)


def _goal_error(summary: dict) -> float:
    return abs(float(summary["achieved"]) - float(summary["commanded"]))


def summarise(results: list[dict], variants: list[Variant]) -> list[dict]:
    """One row per variant: pass rate and its 95 % Wilson interval (``pass_rate_low``, ``pass_rate_high``),
    worst and median of each figure; ranked best first."""
    rows = []
    for v in variants:
        mine = [r for r in results if r["variant"] == v.name]
        ok = [r for r in mine if r["status"] == "ok"]
        passed = sum(1 for r in ok if r["summary"]["verdict"] == "pass")
        low, high = wilson_interval(passed, len(mine))
        row = {"variant": v.name, "episodes": len(mine), "passed": passed,
               "pass_rate": passed / len(mine) if mine else 0.0, "pass_rate_low": low, "pass_rate_high": high,
               "errors": len(mine) - len(ok),
               "belly_contact": sum(1 for r in ok if r["summary"]["belly_contact"]),
               "tipped": sum(1 for r in ok if r["summary"]["tipped"])}
        for key, col, worst, _ in FIGURES:
            vals = [(_goal_error(r["summary"]) if key == "goal_error" else float(r["summary"][key])) for r in ok]
            vals = [x for x in vals if math.isfinite(x)]
            if vals:
                row[f"worst_{col}"] = min(vals) if worst == "min" else max(vals)
                row[f"median_{col}"] = statistics.median(vals)
            else:
                row[f"worst_{col}"] = row[f"median_{col}"] = float("nan")
        rows.append(row)

    def rank_key(r):
        m = r["worst_margin_mm"]
        return (-r["pass_rate"], -(m if math.isfinite(m) else -1e9), r["median_total_slip_mm"], r["variant"])

    rows.sort(key=rank_key)
    for i, r in enumerate(rows, 1):
        r["rank"] = i
    return rows


def _interval(row: dict) -> tuple[float, float]:
    return row["pass_rate_low"], row["pass_rate_high"]


def _versus(row: dict, after: dict | None) -> str:
    """``overlaps`` or ``apart``: the row's pass-rate interval against the next-ranked row's ("-" for the last)."""
    if after is None:
        return "-"
    return "overlaps" if overlap(_interval(row), _interval(after)) else "apart"


def _not_told_apart(rows: list[dict]) -> list[str]:
    """A line naming the variants whose pass-rate intervals overlap the first-ranked one's (none: no line)."""
    if len(rows) < 2:
        return []
    tied = [f"`{r['variant']}`" for r in rows[1:] if overlap(_interval(r), _interval(rows[0]))]
    if not tied:
        return ["", f"`{rows[0]['variant']}`'s interval overlaps no other variant's."]
    return ["", f"The draw does not tell `{rows[0]['variant']}` apart from {', '.join(tied)} (their intervals overlap)."]


def _fmt(v, nd):
    if isinstance(v, float):
        return "nan" if not math.isfinite(v) else f"{v:.{nd}f}"
    return str(v)


def summary_csv(rows: list[dict]) -> str:
    cols = ["rank", "variant", "episodes", "passed", "pass_rate", "pass_rate_low", "pass_rate_high", "errors",
            "belly_contact", "tipped"]
    for _, col, _, _ in FIGURES:
        cols += [f"worst_{col}", f"median_{col}"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_fmt(r[c], 3) for c in cols])
    return buf.getvalue()


def report_command(gait: str, amount: float, seed: int, gait_args: str, thresholds_file=None, ranges: str | None = None,
                   physics_hz=None, contact_sampling=None, level_feet_mm=None, engine=None, robot_file=None, self_collision=None) -> str:
    """The ``quadsim report`` command that reruns one episode (scenario K) of a comparison or a tune with
    its full report: the same task, so the same summary, bit for bit. ``gait_args`` picks the gait
    (``--variants F --variant VARIANT``, ``--params F``); ``ranges`` is what follows --scenario-ranges;
    ``level_feet_mm`` the resolution of a foot leveling made first; ``self_collision`` False adds
    ``--self-collision off`` (None or True: the default, on)."""
    parts = ["quadsim report", gait, gait_args, "--scenario K", f"--amount {amount:g}", f"--seed {seed}"]
    if thresholds_file is not None:
        parts.append(f"--thresholds {repo_relative(thresholds_file)}")
    if ranges is not None:
        parts.append(f"--scenario-ranges {ranges}")
    if physics_hz is not None:
        parts.append(f"--physics-hz {physics_hz:g}")
    if contact_sampling is not None:
        parts.append(f"--contact-sampling {contact_sampling}")
    if level_feet_mm is not None:
        parts.append(f"--level-feet {level_feet_mm:g}")
    if engine is not None and engine != "pybullet":
        parts.append(f"--engine {engine}")
    if task_robot_file(robot_file) is not None:
        parts.append(f"--robot {repo_relative(robot_file)}")
    if self_collision is not None and not self_collision:
        parts.append("--self-collision off")
    return " ".join(parts + ["--out DIR"])


def _failed_on(summary: dict) -> list[str]:
    """The criteria an episode failed, each with its figure, in a few words (the report's failure lines
    end with the threshold's name in parentheses)."""
    keys = [f[f.rindex("(") + 1:].split()[0].rstrip(")") for f in summary["failures"] if "(" in f]
    m = summary["min_stability_margin_mm"]
    words = {
        "min_stability_margin_mm": "margin none" if m is None else f"margin {m:.2f}",
        "max_slip_mm_per_stance_phase": f"slip {summary['max_slip_mm_per_stance_phase']:.2f}",
        "max_slip_mm_per_step": f"slip/step {summary['max_slip_mm_per_step']:.2f}",
        "max_total_slip_mm": f"total slip {summary['total_slip_mm']:.0f}",
        "max_friction_use": f"friction {100 * summary['max_friction_use']:.0f}%",
        "allow_body_contact": "belly",
        "allow_self_collision": f"self-collision {summary.get('self_collision_max_depth_mm') or 0:.2f}",
        "fall_height_mm": "fell",
        "max_tilt_deg": f"tilt {summary['max_tilt_deg']:.0f}",
        "max_yaw_error_deg": f"yaw {summary['yaw_error_deg']:+.2f}",
        "max_position_error_mm": f"position {summary['position_error_mm']:.0f}",
        "unreachable_ticks": f"unreachable {summary.get('unreachable_ticks', 0)}",
    }
    if "max_slip_mm_per_stance_phase" in keys:  # a step's slip is part of its stance phases'
        keys = [k for k in keys if k != "max_slip_mm_per_step"]
    return [words.get(k, k) for k in dict.fromkeys(keys)]


def _scenario_table(rows: list[dict], scenarios: list[dict], results: list[dict]) -> list[str]:
    """Scenario x variant: pass, or what failed with its figure (mm, deg), or error."""
    by = {(r["variant"], r["scenario"]): r for r in results}
    lines = ["| scenario | " + " | ".join(f"`{r['variant']}`" for r in rows) + " |",
             "|---:|" + "---|" * len(rows)]
    for s in scenarios:
        cells = []
        for row in rows:
            r = by.get((row["variant"], s["index"]))
            if r is None:
                cells.append("-")
            elif r["status"] != "ok":
                cells.append("error")
            else:
                cells.append("pass" if r["summary"]["verdict"] == "pass" else ", ".join(_failed_on(r["summary"])))
        lines.append(f"| {s['index']} | " + " | ".join(cells) + " |")
    return lines


def _per_robot_table(rows: list[dict], scenarios: list[dict], results: list[dict], title: str, intro: str,
                     field: str, cell: Callable[[dict], str]) -> list[str]:
    """Scenario x variant: ``cell`` of what each episode recorded under ``field`` ("-" if nothing)."""
    by = {(r["variant"], r["scenario"]): r for r in results}
    lines = ["", f"## {title}", "", intro, "",
             "| scenario | " + " | ".join(f"`{r['variant']}`" for r in rows) + " |", "|---:|" + "---|" * len(rows)]
    for s in scenarios:
        got = [by.get((row["variant"], s["index"]), {}).get(field) for row in rows]
        lines.append(f"| {s['index']} | " + " | ".join(cell(g) if g else "-" for g in got) + " |")
    return lines


def _trim_table(rows: list[dict], scenarios: list[dict], results: list[dict], trim_turn_deg: float) -> list[str]:
    """Scenario x variant: the calibration turn's yaw (deg) and the turn_scale it trimmed the robot to."""
    intro = (f"Each robot first turned {trim_turn_deg:g} deg as a calibration; its episode then ran with "
             f"turn_scale x {trim_turn_deg:g} / (the yaw it made), as `quadsim trim-turn` trims a real robot. "
             "Each cell: the calibration turn's yaw (deg) -> the trimmed turn_scale.")
    return _per_robot_table(rows, scenarios, results, "Per-robot turn trim", intro, "trim",
                            lambda t: f"{t['achieved_deg']:.2f} -> {t['turn_scale']:.4f}")


def _level_table(rows: list[dict], scenarios: list[dict], results: list[dict], level_feet_mm: float) -> list[str]:
    """Scenario x variant: the four foot heights the leveling measured (mm, RF RB LF LB)."""
    intro = (f"Each robot's feet were first leveled: with the body on a block and the legs in the rest stance "
             f"it powers up in, each foot's height above the table was read to +-{level_feet_mm:g} mm and the "
             "servo offsets corrected to lower each foot by it, as `quadsim level` does for a real robot. Each "
             "cell: the heights of RF, RB, LF and LB, mm.")
    return _per_robot_table(rows, scenarios, results, "Per-robot foot leveling", intro, "level",
                            lambda lv: " ".join(f"{h:+.2f}" for h in lv["heights_mm"]))


def summary_md(rows: list[dict], variants: list[Variant], scenarios: list[dict], gait: str, amount: float,
               results: list[dict], source: str, thresholds_file=None, ranges_file=None,
               reproduce: str | None = None, trim_turn_deg: float | None = None,
               level_feet_mm: float | None = None, seed: int = 0) -> str:
    unit = "deg" if gait == "turn" else "dm"
    crit = (f"pass criteria from `{Path(thresholds_file).name}`" if thresholds_file is not None
            else "the report's default pass criteria")
    lines = [f"<!-- DO NOT EDIT: generated by `{GENERATOR}` from {source}. -->", "",
             f"# {gait} gait: {len(variants)} variants x {len(scenarios)} scenarios ({amount:g} {unit})", "",
             f"Verdicts use {crit}. {load_seed_registry().development_note(seed, len(scenarios))}", "",
             f"Pass rate: passed/episodes and its {100 * CONFIDENCE:g} % Wilson interval. Ranked by pass rate, then worst "
             "margin, then median total slip; *vs next*: `overlaps` when the variant's interval overlaps the next "
             "one's (the draw does not tell the two apart: their order is the tie-break's), `apart` when not.", "",
             "| rank | variant | pass rate | 95 % interval | vs next | worst margin mm | median margin mm | worst slip/step mm | "
             "worst slip/stance phase mm | median slip/stance phase mm | worst total slip mm | worst friction use | "
             "worst goal error | belly | tipped | errors |",
             "|---:|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r, after in zip(rows, [*rows[1:], None]):
        lines.append(f"| {r['rank']} | `{r['variant']}` | {r['passed']}/{r['episodes']} | "
                     f"{percent_range(_interval(r))} | {_versus(r, after)} | "
                     f"{_fmt(r['worst_margin_mm'], 1)} | {_fmt(r['median_margin_mm'], 1)} | "
                     f"{_fmt(r['worst_slip_per_step_mm'], 2)} | {_fmt(r['worst_slip_per_phase_mm'], 2)} | "
                     f"{_fmt(r['median_slip_per_phase_mm'], 2)} | {_fmt(r['worst_total_slip_mm'], 1)} | "
                     f"{_fmt(r['worst_friction_use'], 2)} | {_fmt(r['worst_goal_error'], 1)} | "
                     f"{r['belly_contact']} | {r['tipped']} | {r['errors']} |")
    lines += [*_not_told_apart(rows), "", "Goal error: |achieved - commanded| (deg for a turn, mm for a straight walk).", "",
              "## Variants", ""]
    for v in variants:
        ov = ", ".join(f"{k}={v.overrides[k]}" for k in sorted(v.overrides)) or "defaults"
        lines.append(f"- `{v.name}`: {v.description or '-'} ({ov})")
    origin = f"`{Path(ranges_file).name}`" if ranges_file is not None else "the default ranges"
    lines += ["", "## Scenarios", "", f"Drawn within {describe_ranges(load_ranges(ranges_file))} ({origin}).", ""]
    for s in scenarios:
        lines.append(f"- {s['index']}: {describe(s)}")
    lines += ["", "## Per scenario", "", "Each episode: `pass`, or the criteria it failed with its figure: "
              "margin (min, mm), slip (worst per stance phase, mm), yaw (error, deg), belly (body on the floor), "
              "fell, tilt (deg), friction (cone use), position (mm).", ""]
    lines += _scenario_table(rows, scenarios, results)
    if level_feet_mm is not None:
        lines += _level_table(rows, scenarios, results, level_feet_mm)
    if trim_turn_deg is not None:
        lines += _trim_table(rows, scenarios, results, trim_turn_deg)
    if reproduce:
        lines += ["", f"One episode's full report (steps, events, explanations, plots): `{reproduce}`."]
    failed = [r for r in results if r["status"] != "ok"]
    if failed:
        lines += ["", "## Episodes that failed to run", ""]
        lines += [f"- `{r['key']}`: {r['reason']}" for r in failed]
    return "\n".join(lines) + "\n"


def check_preparation(gait: str, trim_turn_deg, level_feet_mm, trim_source: str = "--trim-turn",
                      level_source: str = "--level-feet") -> tuple[float | None, float | None]:
    """The calibration turn (deg) and the leveling resolution (mm) a robot is prepared with, checked (None:
    not done); a bad one is an InputError naming ``trim_source`` or ``level_source``."""
    if trim_turn_deg is not None:
        if gait != "turn":
            raise InputError(trim_source, "trim_turn", "trims a turn; it needs --gait turn")
        trim_turn_deg = check_amount("turn", trim_turn_deg, trim_source)
        if trim_turn_deg == 0.0:
            raise InputError(trim_source, "trim_turn", "a calibration turn of 0 deg measures nothing")
    if level_feet_mm is not None:
        level_feet_mm = check_level_resolution(level_feet_mm, level_source)
    return trim_turn_deg, level_feet_mm


def _prepare(variants_file, gait, amount, scenarios, seed, physics_hz, thresholds_file, ranges_file=None,
             contact_sampling=None, trim_turn_deg=None, level_feet_mm=None, engine=None, robot_file=None, self_collision=None):
    variants = load_variants_file(variants_file)
    th = None
    if thresholds_file is not None:
        from analysis.thresholds import load_thresholds

        th = load_thresholds(thresholds_file).as_dict()
    amount = check_amount(gait, (90.0 if gait == "turn" else 1.0) if amount is None else amount)
    scns = draw_scenarios(scenarios, seed, load_ranges(ranges_file))
    trim_turn_deg, level_feet_mm = check_preparation(gait, trim_turn_deg, level_feet_mm)
    tasks = make_tasks(variants, scns, gait, float(amount), seed, physics_hz, robot_file=robot_file, thresholds=th,
                       contact_sampling=contact_sampling, trim_turn_deg=trim_turn_deg, level_feet_mm=level_feet_mm,
                       engine=engine, self_collision=self_collision)
    return variants, float(amount), scns, tasks


def _summary_files(rows, variants, scns, gait, amount, results, variants_file, thresholds_file,
                   ranges_file=None, seed=0, physics_hz=None, contact_sampling=None, trim_turn_deg=None,
                   level_feet_mm=None, engine=None, robot_file=None, self_collision=None) -> dict:
    gait_args = f"--variants {repo_relative(variants_file)} --variant VARIANT"
    if trim_turn_deg is not None:
        gait_args = "--params TRIMMED.yaml"
    again = report_command(gait, amount, seed, gait_args, thresholds_file,
                           None if ranges_file is None else repo_relative(ranges_file), physics_hz,
                           normal_contact_sampling(contact_sampling), level_feet_mm, engine, robot_file, self_collision)
    if trim_turn_deg is not None:
        again = (f"quadsim trim-turn --variants {repo_relative(variants_file)} --variant VARIANT --commanded-deg "
                 f"{trim_turn_deg:g} --measured-deg YAW --out TRIMMED.yaml` (YAW from the trim table), then `{again}")
    return {"summary.csv": summary_csv(rows),
            "summary.md": summary_md(rows, variants, scns, gait, amount, results, Path(variants_file).name,
                                     thresholds_file, ranges_file, again, trim_turn_deg, level_feet_mm, seed)}


def compare(variants_file: str | Path, gait: str, out_dir: str | Path, *, amount: float | None = None,
            scenarios: int = 1, seed: int = 0, workers: int = 2, scheduler: str | None = None,
            physics_hz: float | None = None, progress: bool = True, runner=run_task,
            thresholds_file: str | Path | None = None, ranges_file: str | Path | None = None,
            contact_sampling: str | None = None, reuse: Iterable[str | Path] = (),
            trim_turn_deg: float | None = None, level_feet_mm: float | None = None,
            engine: str | None = None, robot_file: str | Path | None = None, self_collision: bool | None = None) -> list[dict]:
    """The whole ``quadsim compare`` job; returns the ranked summary rows. ``ranges_file``: scenario
    ranges (see :func:`quadsim.model.scenarios.load_ranges`), None for the default ranges. ``contact_sampling``: see
    :func:`quadsim.sim.episode.run_episode`. ``reuse``: other results folders whose episodes of the same
    task (key and hash) are copied in instead of run. ``trim_turn_deg``: trim each robot's turn by a
    calibration turn of that many degrees first; ``level_feet_mm``: level each robot's feet first, their
    heights read to +-that many mm (:func:`run_task`). ``engine``: the physics engine (None: pybullet).
    ``robot_file``: the robot every scenario perturbs (None: the packaged robot file)."""
    try:
        return _compare(variants_file, gait, out_dir, amount, scenarios, seed, workers, scheduler, physics_hz,
                        progress, runner, thresholds_file, ranges_file, contact_sampling, reuse, trim_turn_deg,
                        level_feet_mm, engine, robot_file, self_collision)
    except Interrupted as exc:
        if exc.detail:
            raise
        # Stopped while planning or writing the summaries: every finished episode is on file all the same.
        raise Interrupted(exc.signum, f"no finished episode lost ({Path(out_dir) / EPISODES_FILE}); the same "
                                      "command runs the rest") from None


def _compare(variants_file, gait, out_dir, amount, scenarios, seed, workers, scheduler, physics_hz, progress,
             runner, thresholds_file, ranges_file, contact_sampling, reuse, trim_turn_deg, level_feet_mm,
             engine=None, robot_file=None, self_collision=None):
    variants, amount, scns, tasks = _prepare(variants_file, gait, amount, scenarios, seed, physics_hz,
                                             thresholds_file, ranges_file, contact_sampling, trim_turn_deg,
                                             level_feet_mm, engine, robot_file, self_collision)
    reused = reusable_results(reuse)
    # Locked from the first episode to the last summary: a second compare into DIR is refused.
    with folder_lock(out_dir) as out:
        results = run_batch(tasks, out, workers=workers, scheduler=scheduler, progress=progress, runner=runner,
                            reuse=reused)
        rows = summarise(results, variants)
        for name, text in _summary_files(rows, variants, scns, gait, amount, results, variants_file,
                                         thresholds_file, ranges_file, seed, physics_hz, contact_sampling,
                                         trim_turn_deg, level_feet_mm, engine, robot_file, self_collision).items():
            write_atomic(out / name, text)
    return rows


def stale_compare(variants_file: str | Path, gait: str, out_dir: str | Path, *, amount: float | None = None,
                  scenarios: int = 1, seed: int = 0, physics_hz: float | None = None,
                  thresholds_file: str | Path | None = None, ranges_file: str | Path | None = None,
                  contact_sampling: str | None = None, trim_turn_deg: float | None = None,
                  level_feet_mm: float | None = None, engine: str | None = None,
                  robot_file: str | Path | None = None, self_collision: bool | None = None) -> list[str]:
    """Why a committed comparison is stale, without running anything: episodes missing or made from
    other inputs (a variant, scenario, threshold or the code's task hash changed), or summaries that
    differ from the episodes'. Empty when current."""
    return check_compare(variants_file, gait, out_dir, amount=amount, scenarios=scenarios, seed=seed,
                         physics_hz=physics_hz, thresholds_file=thresholds_file, ranges_file=ranges_file,
                         contact_sampling=contact_sampling, trim_turn_deg=trim_turn_deg,
                         level_feet_mm=level_feet_mm, engine=engine, robot_file=robot_file, self_collision=self_collision)[0]


def check_compare(variants_file, gait, out_dir, *, amount=None, scenarios=1, seed=0, physics_hz=None,
                  thresholds_file=None, ranges_file=None, contact_sampling=None,
                  trim_turn_deg=None, level_feet_mm=None, engine=None,
                  robot_file=None, self_collision=None) -> tuple[list[str], list[dict] | None]:
    """:func:`stale_compare`'s reasons, and the ranked summary rows of the committed episodes (None
    when some are missing or stale)."""
    variants, amount, scns, tasks = _prepare(variants_file, gait, amount, scenarios, seed, physics_hz,
                                             thresholds_file, ranges_file, contact_sampling, trim_turn_deg,
                                             level_feet_mm, engine, robot_file, self_collision)
    out = Path(out_dir)
    done = read_results(out / EPISODES_FILE) if (out / EPISODES_FILE).exists() else {}
    why = [f"{out / EPISODES_FILE}: episode {t['key']} missing or made from other inputs"
           for t in tasks if done.get(t["key"], {}).get("hash") != t["hash"]]
    if why:
        return why, None
    results = [done[t["key"]] for t in tasks]
    rows = summarise(results, variants)
    files = _summary_files(rows, variants, scns, gait, amount, results, variants_file, thresholds_file, ranges_file,
                           seed, physics_hz, contact_sampling, trim_turn_deg, level_feet_mm, engine, robot_file, self_collision)
    return [f"{out / n}: differs from its episodes" for n, text in files.items() if is_stale(out / n, text)], rows
