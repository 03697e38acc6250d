"""Tune the turn gait: search gait parameters with scipy.optimize until the report passes.

Each candidate is first checked with the kinematics alone (every foot target of the whole command
must have a valid IK solution inside the servo limits: the bounds keep every foot reachable), then
simulated on the scenarios and scored by the report's figures (lower is better, 0 = passes with
room). The search is scipy's differential evolution, seeded, with deferred updating so that a
population is evaluated in parallel and the result does not depend on the number of workers.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

from quadsim.model import kinematics
from quadsim.studies.batch import Variant, make_tasks, report_command, run_task, task_robot_file
from quadsim.studies.seeds import load_seed_registry
from quadsim.common.errors import InputError
from quadsim.common.fileio import repo_relative, write_atomic
from quadsim.model.leveling import check_level_resolution
from quadsim.gait.walk import PARAM_BOUNDS, GaitParams, check_amount, load_gait_params, params_from_mapping, plan_command
from quadsim.common.resources import data_path
from quadsim.model.robot import default_robot, load_robot
from quadsim.model.scenarios import describe, describe_ranges, draw_scenarios, load_ranges
from quadsim.gait.variants import resolve_params, variant_label
from quadsim.common.yamlio import shown

GENERATOR = "quadsim tune"
# Search space: YAML key -> (lower, upper). Kept inside gait.PARAM_BOUNDS; reachability is checked
# per candidate, so the box may hold unreachable corners.
SEARCH_BOUNDS = {
    "body_shift_mm": (10.0, 30.0),
    "max_turn_at_once_deg": (20.0, 45.0),
    "belly_y_mm": (45.0, 60.0),
    "leg_lift_mm": (8.0, 20.0),
    "leg_x_pos_mm": (70.0, 90.0),
    "speed_steps_per_s": (0.5, 1.25),
    "sag_compensation": (0.6, 1.2),
}
# Where the search starts: a hand-found gait that passes on the nominal robot (body shift, slow,
# sag-compensated); the defaults fill the rest.
SEARCH_START = {"body_shift_mm": 22.0, "max_turn_at_once_deg": 30.0, "belly_y_mm": 55.0, "leg_lift_mm": 12.0,
                "leg_x_pos_mm": 80.0, "speed_steps_per_s": 0.75, "sag_compensation": 1.0}
# What the tuned turn must achieve (the project's bar for a turn), in one file shared with the committed comparison.
TURN_PASS_FILE = data_path("gaits/turn_pass.yaml")
UNREACHABLE_COST = 100.0


def lexicographic_score(costs: list[float], nominal_passes: bool) -> float:
    """Lower is better. A gait that passes on the nominal robot (scenario 0) always beats one that
    does not; among those that do, the drawn scenarios decide; among those that do not, the nominal
    robot's shortfall does. Scores: [0, 0.5) when the nominal passes, > 1 when it does not."""
    m = float(np.mean(costs[1:])) if len(costs) > 1 else 0.0
    if nominal_passes:
        return 0.5 * m / (1.0 + m)
    return 1.0 + costs[0] + 0.1 * m / (1.0 + m)


def tune_thresholds():
    from analysis.thresholds import load_thresholds

    return load_thresholds(TURN_PASS_FILE)


def parse_search(specs, source: str = "--search") -> dict[str, tuple[float, float]]:
    """``KEY=LO:HI`` strings -> a search box {key: (lo, hi)}, in the order given.

    KEY is a numeric gait parameter (gait.PARAM_BOUNDS, YAML units), LO < HI inside its bounds; anything
    else is an InputError naming ``source`` and the key."""
    box: dict[str, tuple[float, float]] = {}
    for spec in specs:
        key, eq, rng = str(spec).partition("=")
        key = key.strip()
        if not eq:
            raise InputError(source, str(spec), "expected KEY=LO:HI, e.g. swing_lift_exponent=2:6")
        if key not in PARAM_BOUNDS:
            raise InputError(source, key, "not a numeric gait parameter; one of " + ", ".join(PARAM_BOUNDS))
        if key in box:
            raise InputError(source, key, "given twice")
        lo_s, colon, hi_s = rng.partition(":")
        try:
            lo, hi = float(lo_s), float(hi_s)
        except ValueError:
            lo = hi = math.nan
        if not colon or not (math.isfinite(lo) and math.isfinite(hi)):
            raise InputError(source, key, f"expected LO:HI (two numbers), got {shown(rng)}")
        blo, bhi = PARAM_BOUNDS[key]
        if not lo < hi:
            raise InputError(source, key, f"LO must be below HI, got {lo:g}:{hi:g}")
        if lo < blo or hi > bhi:
            raise InputError(source, key, f"{lo:g}:{hi:g} leaves the parameter's bounds [{blo:g}, {bhi:g}]")
        box[key] = (lo, hi)
    if not box:
        raise InputError(source, "KEY=LO:HI", "give at least one parameter to search")
    return box


def params_from_vector(x, base: GaitParams, search: dict | None = None) -> GaitParams:
    """Candidate vector (in the order of ``search``, default SEARCH_BOUNDS) -> GaitParams.

    When the search moves leg_x_pos_mm but not leg_z_retracted_mm, the stance stays square
    (leg_z_retracted = leg_x_pos - leg_stretch_half), as the thesis' turn has."""
    search = SEARCH_BOUNDS if search is None else search
    d = base.to_dict()
    for k, v in zip(search, x):
        d[k] = round(float(v), 3)
    if "leg_x_pos_mm" in search and "leg_z_retracted_mm" not in search:
        d["leg_z_retracted_mm"] = round(d["leg_x_pos_mm"] - d["leg_stretch_half_mm"], 3)
    return params_from_mapping(d, "quadsim.studies.tune")


def inert_search_keys(base: GaitParams, search: dict, gait: str, amount: float) -> list[str]:
    """Keys of ``search`` whose box does not change what ``base`` commands for this gait and amount
    (its plan digest at LO equals the one at HI): a parameter of another kind of gait, searched for nothing."""
    from quadsim.sim.episode import commands_digest

    inert = []
    for k, (lo, hi) in search.items():
        one = {k: (lo, hi)}
        ends = {commands_digest(None, params_from_vector([v], base, one), gait, amount) for v in (lo, hi)}
        if len(ends) == 1:
            inert.append(k)
    return inert


def unreachable_ticks(params: GaitParams, gait: str, amount: float, robot=None) -> int:
    """Control ticks at which some foot target has no valid IK solution (kinematics only)."""
    robot = robot or default_robot()
    feet = plan_command(params, gait, amount)[0][1:]  # the targets the updates set, not the home stance
    bad = np.zeros(len(feet), dtype=bool)
    for i, n in enumerate(("rf", "rb", "lf", "lb")):
        _, valid = kinematics.inverse(robot.leg(n), feet[:, i, :])
        bad |= ~valid.any(axis=-1)
    return int(bad.sum())


def episode_cost(summary: dict) -> float:
    """0 when an episode passes the tuning thresholds with room; grows with each shortfall."""
    relu = lambda v: max(0.0, float(v))  # noqa: E731
    margin = summary["min_stability_margin_mm"]
    c = relu(17.0 - margin) / 15.0  # 2 mm of room over the 15 mm criterion
    c += relu(summary["max_slip_mm_per_stance_phase"] - 0.8) / 1.0
    c += relu(abs(summary["yaw_error_deg"]) - 4.0) / 5.0
    c += 2.0 * bool(summary["belly_contact"]) + 2.0 * bool(summary["tipped"])
    c += 0.5 * (summary["verdict"] != "pass")
    return c


def evaluate(params: GaitParams, scenarios: list[dict], gait: str, amount: float, seed: int,
             physics_hz=None, contact_sampling=None, level_feet_mm=None, engine=None, robot_file=None, self_collision=None) -> dict:
    """Run ``params`` on every scenario (each robot's feet leveled first when ``level_feet_mm``, the
    heights' reading error, is given) in ``engine`` (None: pybullet); returns score, per-scenario summaries and pass count."""
    unreachable = unreachable_ticks(params, gait, amount, None if robot_file is None else load_robot(robot_file))
    if unreachable:
        return {"score": UNREACHABLE_COST + unreachable / 100.0, "unreachable_ticks": unreachable,
                "results": [], "passed": 0}
    th = tune_thresholds()
    candidate = Variant("candidate", "", params, {})
    results = [run_task(t, th) for t in make_tasks([candidate], scenarios, gait, amount, seed, physics_hz,
                                                   robot_file=robot_file, contact_sampling=contact_sampling,
                                                   level_feet_mm=level_feet_mm, engine=engine,
                                                   self_collision=self_collision)]
    costs = [episode_cost(r["summary"]) if r["status"] == "ok" else 10.0 for r in results]
    passed = sum(1 for r in results if r["status"] == "ok" and r["summary"]["verdict"] == "pass")
    score = lexicographic_score(costs, results[0]["status"] == "ok" and results[0]["summary"]["verdict"] == "pass")
    return {"score": float(score), "unreachable_ticks": 0, "results": results, "passed": passed}


class _Objective:
    """Picklable objective for differential evolution's parallel map."""

    def __init__(self, base, search, scenarios, gait, amount, seed, physics_hz, contact_sampling=None,
                 level_feet_mm=None, engine=None, robot_file=None, self_collision=None):
        self.args = (base, search, scenarios, gait, amount, seed, physics_hz, contact_sampling, level_feet_mm, engine,
                     robot_file, self_collision)

    def __call__(self, x):
        (base, search, scenarios, gait, amount, seed, physics_hz, contact_sampling, level_feet_mm, engine,
         robot_file, self_collision) = self.args
        return evaluate(params_from_vector(x, base, search), scenarios, gait, amount, seed, physics_hz,
                        contact_sampling, level_feet_mm, engine, robot_file, self_collision)["score"]


def generation_size(pop: int, dims: int) -> int:
    """Candidates per generation of scipy's differential evolution: ``pop`` per parameter, at least 5."""
    return max(5, pop * dims)


def search_plan(budget: int, dims: int = len(SEARCH_BOUNDS)) -> tuple[int, int, int]:
    """How a ``--budget`` of candidates is spent over ``dims`` searched parameters: (population per
    parameter, generations after the first, candidates simulated). Differential evolution's smallest
    generation is 2 individuals per parameter and never fewer than 5, so a smaller budget still
    simulates that many; above it, whole generations up to the budget."""
    pop = max(2, math.ceil(max(budget // 3, dims) / dims))
    gen = generation_size(pop, dims)
    maxiter = max(0, budget // gen - 1)
    return pop, maxiter, (maxiter + 1) * gen


def budget_notice(budget: int, dims: int = len(SEARCH_BOUNDS)) -> str | None:
    """What a ``--budget`` will cost when it is not the budget itself (None when it is), said up front."""
    pop, generations, candidates = search_plan(budget, dims)
    if candidates == budget:
        return None
    why = ("differential evolution needs at least 2 per parameter and 5 in all" if candidates > budget
           else "whole generations only")
    return (f"--budget {budget} runs {candidates} candidates ({generations + 1} generation(s) of "
            f"{generation_size(pop, dims)} over {dims} parameter(s); {why})")


def tune(out_dir: str | Path, *, gait: str = "turn", amount: float = 360.0, budget: int = 60, scenarios: int = 3,
         seed: int = 0, workers: int = 2, physics_hz=None, params_file=None, progress: bool = True,
         ranges_file=None, variant: str = "thesis", search: dict | None = None, contact_sampling=None,
         level_feet_mm: float | None = None, engine: str | None = None, robot_file=None, self_collision=None) -> dict:
    """Search, then write ``tuned.yaml`` and ``report.md`` to ``out_dir``; returns the tuned record.
    ``ranges_file``: scenario ranges (see :func:`quadsim.model.scenarios.load_ranges`), None for the default ranges.
    The search starts from ``variant`` over ``params_file`` (default: thesis over gaits/default.yaml)
    and moves the parameters of ``search`` ({key: (lo, hi)}, see :func:`parse_search`; default
    SEARCH_BOUNDS) inside their boxes. ``contact_sampling``: see :func:`quadsim.sim.episode.run_episode`.
    ``level_feet_mm``: level each robot's feet first, their heights read to +-that many mm, as
    ``quadsim compare --level-feet`` does. ``engine``: the physics engine (None: pybullet). ``robot_file``:
    the robot the scenarios perturb (None: the packaged robot file).
    ``self_collision``: see :func:`quadsim.studies.batch.make_tasks` (a record made without it has no key, as
    every record made before there was link-link contact)."""
    from scipy.optimize import differential_evolution

    from quadsim.sim.engine import DEFAULT_ENGINE, check_engine
    from quadsim.studies.batch import normal_contact_sampling
    from quadsim.sim.episode import self_collision_rule

    engine = check_engine(engine, "--engine")
    engine = None if engine == DEFAULT_ENGINE else engine

    amount = check_amount(gait, amount)
    contact_sampling = normal_contact_sampling(contact_sampling)
    self_collision = self_collision_rule(self_collision, "--self-collision")
    if level_feet_mm is not None:
        level_feet_mm = check_level_resolution(level_feet_mm, "--level-feet")
    base = resolve_params(variant, params_file)
    ranges = load_ranges(ranges_file)
    scns = draw_scenarios(scenarios, seed, ranges)
    search = dict(SEARCH_BOUNDS if search is None else search)
    keys = list(search)
    bounds = [search[k] for k in keys]
    pop, maxiter, candidates = search_plan(budget, len(keys))
    # The thesis fails, so a search from it starts at SEARCH_START; any other start is its own values.
    own = base.to_dict(complete=True)
    start = {**own, **SEARCH_START} if variant == "thesis" and params_file is None else own
    x0 = [min(max(float(start[k]), lo), hi) for k, (lo, hi) in zip(keys, bounds)]
    robot_file = task_robot_file(robot_file)
    objective = _Objective(base, search, scns, gait, amount, seed, physics_hz, contact_sampling, level_feet_mm,
                           engine, robot_file, self_collision)
    pool = None
    if workers > 1:
        import multiprocessing as mp

        pool = mp.get_context("spawn").Pool(workers)
    evals = {"n": 0}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=candidates, unit="candidate", desc="tune", dynamic_ncols=True)

    def mapper(f, xs):
        out = []
        # In order, one candidate at a time, so the bar moves within a generation too.
        for score in (pool.imap(f, list(xs)) if pool is not None else map(f, xs)):
            out.append(score)
            evals["n"] += 1
            if bar is not None:
                bar.update(1)
        return out

    try:
        res = differential_evolution(objective, bounds, seed=seed, popsize=pop, maxiter=maxiter, polish=False,
                                     init="latinhypercube", x0=x0, updating="deferred", workers=mapper, tol=0.0)
        tuned = params_from_vector(res.x, base, search)
        thesis = base
        # The tuned gait and its start, side by side on the pool: the same figures as one after the other.
        jobs = [(g, scns, gait, amount, seed, physics_hz, contact_sampling, level_feet_mm, engine, robot_file, self_collision)
                for g in (tuned, thesis)]
        after, before = pool.starmap(evaluate, jobs) if pool is not None else [evaluate(*j) for j in jobs]
    finally:
        if bar is not None:
            bar.close()
        if pool is not None:
            pool.close()
            pool.join()
    record = {
        "generator": GENERATOR,
        "gait": gait,
        "amount": amount,
        "seed": seed,
        "budget": budget,
        "evaluations": evals["n"],
        "scenarios": scenarios,
        **({"scenario_ranges": {k: list(v) for k, v in ranges.items()}} if ranges_file is not None else {}),
        # Where the search started, the physics rate and the contact rule, for the rerun commands
        # (omitted when default).
        **({"start_variant": variant} if variant != "thesis" else {}),
        **({"start_params_file": repo_relative(params_file)} if params_file is not None else {}),
        **({"physics_hz": physics_hz} if physics_hz is not None else {}),
        **({"contact_sampling": contact_sampling} if contact_sampling is not None else {}),
        **({"level_feet_mm": level_feet_mm} if level_feet_mm is not None else {}),
        **({"engine": engine} if engine is not None else {}),
        **({"robot_file": repo_relative(robot_file)} if robot_file is not None else {}),
        **({"self_collision": True} if self_collision else {}),
        "thresholds": tune_thresholds().as_dict(),
        "bounds": {k: list(v) for k, v in search.items()},
        "score": round(float(after["score"]), 4),
        "params": tuned.to_dict(),
        "before_params": thesis.to_dict(),
        "before": _figures(before, variant_label(variant, params_file)),
        "after": _figures(after, "tuned"),
    }
    out = Path(out_dir)
    plain = _plain(record)
    for name, text in tuned_files(plain, out).items():
        write_atomic(out / name, text)
    return plain


def tuned_files(record: dict, out_dir: str | Path | None = None) -> dict:
    """tuned.yaml and report.md of a (plain, rounded) tuned record, to be written to ``out_dir`` (the
    report's rerun commands name the tuned.yaml there; None leaves them out)."""
    yml = (f"# DO NOT EDIT: generated by `{GENERATOR}`; a complete gait parameter file in `params`.\n"
           f"# Use it with `quadsim report turn --params FILE` or `quadsim firmware regen --params FILE`.\n"
           + yaml.safe_dump(record, sort_keys=False))
    scns = draw_scenarios(record["scenarios"], record["seed"], _ranges_of(record))
    tuned_file = None if out_dir is None else Path(out_dir) / "tuned.yaml"
    return {"tuned.yaml": yml, "report.md": tune_report_md(record, scns, tuned_file)}


def _ranges_of(record: dict) -> dict | None:
    r = record.get("scenario_ranges")
    return {k: tuple(v) for k, v in r.items()} if r else None


def stale_tuned_files(out_dir: str | Path) -> list[Path]:
    """Files of a tune folder that a fresh rendering of its tuned.yaml would change (no simulation)."""
    from quadsim.common.fileio import is_stale, read_yaml

    out = Path(out_dir)
    if not (out / "tuned.yaml").exists():
        return [out / "tuned.yaml"]
    record = read_yaml(out / "tuned.yaml")
    try:
        files = tuned_files(record, out)
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001  any failure to render it means the file is no record of ours
        raise InputError(str(out / "tuned.yaml"), "(file)", f"not a record of `{GENERATOR}`: "
                         f"{type(exc).__name__} {shown(str(exc))}") from None
    return [out / n for n, text in files.items() if is_stale(out / n, text)]


def _plain(x):
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, (np.floating,)):
        return float(x)
    if isinstance(x, float):
        return round(x, 4)
    return x


def _figures(ev: dict, label: str) -> dict:
    rows = []
    for r in ev["results"]:
        if r["status"] != "ok":
            rows.append({"scenario": r["scenario"], "verdict": "error", "reason": r["reason"]})
            continue
        s = r["summary"]
        rows.append({"scenario": r["scenario"], "verdict": s["verdict"],
                     "min_stability_margin_mm": s["min_stability_margin_mm"],
                     "max_slip_mm_per_step": s["max_slip_mm_per_step"],
                     "max_slip_mm_per_stance_phase": s["max_slip_mm_per_stance_phase"], "total_slip_mm": s["total_slip_mm"],
                     "belly_contact": s["belly_contact"], "tipped": s["tipped"],
                     "achieved_deg": s["achieved"], "yaw_error_deg": s["yaw_error_deg"]})
    return {"label": label, "score": round(float(ev["score"]), 4), "passed": ev["passed"],
            "unreachable_ticks": ev["unreachable_ticks"], "episodes": rows}


def rerun_commands(record: dict, tuned_file) -> list[str]:
    """``quadsim report`` commands that rerun one episode of the record (scenario K) with its full
    report, for the tuned gait and for its starting point: the same task as the tune's, so the same
    figures. The search keeps 3 decimals, so tuned.yaml holds exactly the gait it evaluated."""
    start = f"--variant {record.get('start_variant', 'thesis')}"
    if record.get("start_params_file"):
        start += f" --params {record['start_params_file']}"
    ranges = "RANGES" if record.get("scenario_ranges") else None
    return [report_command(record["gait"], record["amount"], record["seed"], gait_args, TURN_PASS_FILE, ranges,
                           record.get("physics_hz"), record.get("contact_sampling"), record.get("level_feet_mm"),
                           record.get("engine"), record.get("robot_file"), bool(record.get("self_collision", False)))
            for gait_args in (f"--params {repo_relative(tuned_file)}", start)]


def tune_report_md(record: dict, scenarios: list[dict], tuned_file=None) -> str:
    """report.md of a tuned record (as written to tuned.yaml): the tuned gait against its starting point
    (``thesis``, or the ``--params`` file); ``tuned_file``: where tuned.yaml is, for the rerun commands."""
    th = record["thresholds"]
    before, after = record["before"], record["after"]
    start = before["label"]
    lines = [f"<!-- DO NOT EDIT: generated by `{GENERATOR}`. -->", "",
             f"# Tuned {record['gait']} gait vs `{start}` ({record['amount']:g} deg)", "",
             f"Search: differential evolution over {len(record['bounds'])} parameters, "
             f"{record['evaluations']} candidates x {record['scenarios']} scenarios, seed {record['seed']}; "
             "a candidate that passes on the nominal robot always scores better than one that does not "
             "(below 0.5 against above 1), the other scenarios rank the rest. "
             f"Pass (gaits/turn_pass.yaml) = min margin >= {th['min_stability_margin_mm']:g} mm, slip per stance phase <= "
             f"{th['max_slip_mm_per_stance_phase']:g} mm, yaw within {th['max_yaw_error_deg']:g} deg, "
             "no body contact, no tipping.", "",
             load_seed_registry().development_note(record["seed"], record["scenarios"], chooses=True), "",
             *([f"Scenarios drawn within {describe_ranges(_ranges_of(record))}.", ""]
               if record.get("scenario_ranges") else []),
             *([f"Each robot's feet leveled first, their heights read to +-{record['level_feet_mm']:g} mm "
                "(`quadsim compare --level-feet`).", ""] if record.get("level_feet_mm") is not None else []),
             f"- `{start}`: passes {before['passed']}/{len(scenarios)} scenarios, score {before['score']:.3f}",
             f"- tuned: passes {after['passed']}/{len(scenarios)} scenarios, score {after['score']:.3f}", "",
             "## Parameters", "", f"| parameter | {start} | tuned | search bounds |", "|---|---:|---:|---|"]
    base = record["before_params"]
    for k, v in record["params"].items():
        b = record["bounds"].get(k)
        lines.append(f"| {k} | {base.get(k, '')} | {v} | {'' if b is None else f'[{b[0]:g}, {b[1]:g}]'} |")
    lines += ["", "## Per scenario", "",
              "| scenario | gait | verdict | min margin mm | max slip/stance phase mm | total slip mm | yaw achieved deg | belly | tipped |",
              "|---|---|---|---:|---:|---:|---:|---|---|"]
    for label, ev in ((start, record["before"]), ("tuned", record["after"])):
        for e in ev["episodes"]:
            s = scenarios[e["scenario"]]
            if e["verdict"] == "error":
                lines.append(f"| {e['scenario']} ({describe(s)}) | {label} | error: {e['reason']} | | | | | | |")
                continue
            lines.append(f"| {e['scenario']} ({describe(s)}) | {label} | {e['verdict']} | "
                         f"{e['min_stability_margin_mm']:.1f} | {e['max_slip_mm_per_stance_phase']:.2f} | "
                         f"{e['total_slip_mm']:.1f} | {e['achieved_deg']:.1f} | {e['belly_contact']} | {e['tipped']} |")
    if tuned_file is not None:
        tuned_cmd, start_cmd = rerun_commands(record, tuned_file)
        lines += ["", f"One episode's full report (steps, events, explanations, plots): `{tuned_cmd}`; for "
                      f"`{start}`: `{start_cmd}`"
                  + (" (RANGES: the file given to `quadsim tune --scenario-ranges`; its ranges are in tuned.yaml)."
                     if record.get("scenario_ranges") else ".")]
    return "\n".join(lines) + "\n"


def load_tuned(path: str | Path) -> GaitParams:
    """The parameters of a tuned.yaml (equivalently: load_gait_params, which accepts it)."""
    return load_gait_params(path)

