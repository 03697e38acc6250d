"""The cross-engine study: every registered turn variant, and the recipe, in PyBullet and in MuJoCo.

One folder per (part, engine) holds that part's episodes as a comparison does (``episodes.jsonl``,
resumable, hashed); ``summary.md`` and ``summary.json`` beside them compare the engines:

- each variant's pass rate in each engine, with its Wilson 95 % interval;
- per-episode verdict agreement (the same robot, the same gait, both engines);
- the rank correlation of the variants' pass rates (Spearman);
- the thesis turn side by side: yaw achieved, total slip, worst slip per stance phase, min margin;
- the recipe (the recommended turn, leveled and trimmed as a builder does it) in each engine.

Angles in degrees, lengths in millimetres, as the reports give them.
"""
from __future__ import annotations

import json
import statistics
from dataclasses import dataclass
from pathlib import Path

from analysis.passrate import percent_range, wilson_interval
from quadsim.common.fileio import is_stale, repo_relative, write_atomic
from quadsim.common.interrupt import Interrupted
from quadsim.gait.variants import VARIANTS_FILE, find_variant, load_variants_file
from quadsim.model.scenarios import draw_scenarios, load_ranges
from quadsim.sim.engine import ENGINES
from quadsim.studies.batch import EPISODES_FILE, make_tasks, read_results, run_batch
from quadsim.studies.validate import RECIPE_FILE, load_recipe

GENERATOR = "quadsim crosscheck"
# A 90 deg turn: the thesis report's turn, a quarter of the comparisons' 360 deg, so that every registered
# variant on 20 robots in two engines fits in about half an hour on two cores; the recipe runs its own turn.
DEFAULT_AMOUNT_DEG = 90.0
DEFAULT_SCENARIOS = 20
DEFAULT_SEED = 0
THESIS = "thesis"
# The thesis turn's figures set side by side (summary field, label, unit, digits).
SIDE_BY_SIDE = (("achieved", "yaw achieved", "deg", 1), ("total_slip_mm", "total slip", "mm", 1),
                ("max_slip_mm_per_stance_phase", "worst slip per stance phase", "mm", 2),
                ("min_stability_margin_mm", "min stability margin", "mm", 1))


@dataclass(frozen=True)
class Plan:
    """What the study runs: a task list per part (``turns-ENGINE``, ``recipe-ENGINE``)."""

    variants_file: str
    amount_deg: float
    scenarios: int
    seed: int
    recipe_file: str
    recipe_variant: str
    jobs: dict  # part -> list of batch tasks


def plan(variants_file=None, amount_deg: float = DEFAULT_AMOUNT_DEG, scenarios: int = DEFAULT_SCENARIOS,
         seed: int = DEFAULT_SEED, recipe_file=None, robot_file=None) -> Plan:
    """The study's tasks, on the robots drawn around ``robot_file`` (None: the packaged robot file); bad
    inputs raise InputError before anything runs."""
    from analysis.thresholds import load_thresholds
    from quadsim.gait.walk import check_amount

    variants_file = variants_file or VARIANTS_FILE
    recipe = load_recipe(recipe_file)
    variants = load_variants_file(variants_file)
    amount_deg = check_amount("turn", amount_deg, "--amount")
    th = None if recipe.thresholds_file is None else load_thresholds(recipe.thresholds_file).as_dict()
    scns = draw_scenarios(scenarios, seed, load_ranges(None))
    chosen = [find_variant(VARIANTS_FILE, recipe.variant)]
    jobs = {}
    for engine in ENGINES:
        jobs[f"turns-{engine}"] = make_tasks(variants, scns, "turn", amount_deg, seed, robot_file=robot_file,
                                             thresholds=th, engine=engine)
        jobs[f"recipe-{engine}"] = make_tasks(chosen, scns, "turn", recipe.turn_deg, seed, robot_file=robot_file,
                                              thresholds=th, trim_turn_deg=recipe.trim_turn_deg,
                                              level_feet_mm=recipe.level_feet_mm, engine=engine)
    return Plan(repo_relative(variants_file), float(amount_deg), int(scenarios), int(seed),
                repo_relative(recipe_file or RECIPE_FILE), recipe.variant, jobs)


def run(p: Plan, out_dir, *, workers: int = 2, progress: bool = True) -> dict:
    """Run (or resume) every part into ``out_dir/PART`` and write the summaries; returns summary.json's content."""
    out = Path(out_dir)
    results = {}
    try:
        for part, tasks in p.jobs.items():
            results[part] = run_batch(tasks, out / part, workers=workers, progress=progress, label=part)
    except Interrupted as exc:
        if exc.detail:
            raise
        raise Interrupted(exc.signum, "no finished episode lost; the same command runs the rest") from None
    files = summary_files(p, results, repo_relative(out))
    for name, text in files.items():
        write_atomic(out / name, text)
    return json.loads(files["summary.json"])


def stale(p: Plan, out_dir) -> list[str]:
    """Why ``out_dir`` is not what the plan gives, without running anything (empty: current)."""
    out = Path(out_dir)
    results, why = {}, []
    for part, tasks in p.jobs.items():
        done = read_results(out / part / EPISODES_FILE)
        missing = [t["key"] for t in tasks if done.get(t["key"], {}).get("hash") != t["hash"]]
        if missing:
            why.append(f"{out / part / EPISODES_FILE}: {len(missing)} episodes missing or made from other inputs "
                       f"(first: {missing[0]})")
        results[part] = [done.get(t["key"]) for t in tasks]
    if why:
        return why
    return [f"{out / n}: differs from its episodes" for n, text in summary_files(p, results, repo_relative(out)).items()
            if is_stale(out / n, text)]


def _ok(results):
    return [r for r in results if r and r.get("status") == "ok"]


def _passes(r) -> bool:
    return r.get("status") == "ok" and r["summary"]["verdict"] == "pass"


def _rate(passed: int, episodes: int) -> dict:
    lo, hi = wilson_interval(passed, episodes)
    return {"passed": passed, "episodes": episodes, "rate": round(passed / episodes, 4) if episodes else None,
            "low": round(lo, 4), "high": round(hi, 4)}


def _spearman(xs: list[float], ys: list[float]):
    """Spearman's rho of the two engines' pass rates (None when either engine gives every variant one rate)."""
    from scipy.stats import spearmanr

    if len(set(xs)) < 2 or len(set(ys)) < 2:
        return None
    return round(float(spearmanr(xs, ys).statistic), 3)


def summarise(p: Plan, results: dict) -> dict:
    engines = list(ENGINES)
    variants = list(dict.fromkeys(t["variant"] for t in p.jobs[f"turns-{engines[0]}"]))
    by = {e: {r["key"]: r for r in results[f"turns-{e}"] if r} for e in engines}
    rates, agreement = {}, {"both_pass": 0, "both_fail": 0, "only_" + engines[0]: 0, "only_" + engines[1]: 0}
    for v in variants:
        rates[v] = {}
        for e in engines:
            rs = [r for r in by[e].values() if r["variant"] == v]
            rates[v][e] = _rate(sum(_passes(r) for r in rs), len(rs))
    for key, a in by[engines[0]].items():
        b = by[engines[1]].get(key)
        if b is None:
            continue
        pa, pb = _passes(a), _passes(b)
        agreement["both_pass" if pa and pb else "both_fail" if not (pa or pb) else
                  f"only_{engines[0]}" if pa else f"only_{engines[1]}"] += 1
    pairs = sum(agreement.values())
    agreement["agree"] = agreement["both_pass"] + agreement["both_fail"]
    agreement["pairs"] = pairs
    agreement["fraction"] = round(agreement["agree"] / pairs, 4) if pairs else None
    rho = _spearman([rates[v][engines[0]]["rate"] for v in variants], [rates[v][engines[1]]["rate"] for v in variants])
    thesis = {}
    for e in engines:
        rs = [r for r in _ok(by[e].values()) if r["variant"] == THESIS]
        nominal = next((r for r in rs if r["scenario"] == 0), None)
        thesis[e] = {"nominal": {f: nominal["summary"][f] for f, *_ in SIDE_BY_SIDE} if nominal else None,
                     "median": {f: round(statistics.median(r["summary"][f] for r in rs), 2) for f, *_ in SIDE_BY_SIDE}
                     if rs else None}
    recipe = {}
    rby = {e: {r["key"]: r for r in results[f"recipe-{e}"] if r} for e in engines}
    for e in engines:
        rs = list(rby[e].values())
        recipe[e] = _rate(sum(_passes(r) for r in rs), len(rs))
    recipe_agree = sum(_passes(a) == _passes(rby[engines[1]][k]) for k, a in rby[engines[0]].items() if k in rby[engines[1]])
    per_variant = {}
    for v in variants:
        per_variant[v] = {}
        for e in engines:
            rs = [r for r in _ok(by[e].values()) if r["variant"] == v]
            per_variant[v][e] = {
                "median_yaw_error_deg": round(statistics.median(abs(r["summary"]["yaw_error_deg"]) for r in rs), 2) if rs else None,
                "median_total_slip_mm": round(statistics.median(r["summary"]["total_slip_mm"] for r in rs), 1) if rs else None,
                "median_worst_slip_per_stance_phase_mm": round(statistics.median(
                    r["summary"]["max_slip_mm_per_stance_phase"] for r in rs), 2) if rs else None,
                "self_collision_episodes": sum(1 for r in rs if r["summary"].get("self_collision_ticks")),
                "failed_runs": sum(1 for r in by[e].values() if r["variant"] == v and r.get("status") != "ok")}
    return {"generator": GENERATOR, "engines": engines, "variants_file": p.variants_file, "amount_deg": p.amount_deg,
            "scenarios": p.scenarios, "seed": p.seed, "recipe_file": p.recipe_file, "recipe_variant": p.recipe_variant,
            "pass_rates": rates, "agreement": agreement, "spearman_rho": rho, "thesis": thesis,
            "per_variant": per_variant, "recipe": recipe,
            "recipe_agreement": {"agree": recipe_agree, "pairs": min(len(rby[e]) for e in engines)}}


def _cmd(p: Plan, out: str) -> str:
    extra = "" if p.variants_file == repo_relative(VARIANTS_FILE) else f" --variants {p.variants_file}"
    extra += "" if p.recipe_file == repo_relative(RECIPE_FILE) else f" --recipe {p.recipe_file}"
    return f"quadsim crosscheck{extra} --amount {p.amount_deg:g} --scenarios {p.scenarios} --seed {p.seed} --out {out}"


def summary_md(p: Plan, s: dict, out: str = "results/crosscheck") -> str:
    e0, e1 = s["engines"]
    lines = [f"<!-- DO NOT EDIT: generated by `{GENERATOR}`; regenerate with `{_cmd(p, out)}` -->",
             "# The engines compared: PyBullet and MuJoCo", "",
             f"Every variant of `{s['variants_file']}`, a {s['amount_deg']:g} deg turn, on the nominal robot and the "
             f"draw of seed {s['seed']} ({s['scenarios']} robots, scenario 0 the nominal one; the development draw), "
             f"in both engines with link-link contact on; the pass criteria are the recipe's "
             f"(`{s['recipe_file']}`). Intervals are Wilson 95 %.", "",
             "## Pass rates", "",
             f"| variant | {e0} | {e1} | {e0} median abs yaw error, deg | {e1} | {e0} median total slip, mm | {e1} "
             f"| {e0} median worst slip per stance phase, mm | {e1} | episodes with link-link contact ({e0} / {e1}) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for v, by_e in s["pass_rates"].items():
        pv = s["per_variant"][v]
        cells = [f"{by_e[e]['passed']}/{by_e[e]['episodes']} ({percent_range((by_e[e]['low'], by_e[e]['high']))})"
                 for e in (e0, e1)]
        lines.append(f"| `{v}` | {cells[0]} | {cells[1]} | {pv[e0]['median_yaw_error_deg']} | {pv[e1]['median_yaw_error_deg']} "
                     f"| {pv[e0]['median_total_slip_mm']} | {pv[e1]['median_total_slip_mm']} "
                     f"| {pv[e0]['median_worst_slip_per_stance_phase_mm']} | {pv[e1]['median_worst_slip_per_stance_phase_mm']} "
                     f"| {pv[e0]['self_collision_episodes']} / {pv[e1]['self_collision_episodes']} |")
    a = s["agreement"]
    rho = "undefined (one engine gives every variant the same rate)" if s["spearman_rho"] is None else f"{s['spearman_rho']:.3f}"
    lines += ["", "## Agreement", "",
              "| measure | value |", "|---|---|",
              f"| per-episode verdict agreement | {a['agree']}/{a['pairs']} ({100 * a['fraction']:.1f} %) |",
              f"| both pass / both fail | {a['both_pass']} / {a['both_fail']} |",
              f"| pass in {e0} only / in {e1} only | {a['only_' + e0]} / {a['only_' + e1]} |",
              f"| rank correlation of the variants' pass rates (Spearman) | {rho} |", "",
              "## The thesis turn side by side", "",
              f"| figure | {e0}, nominal | {e1}, nominal | {e0}, median of the draw | {e1}, median of the draw |",
              "|---|---|---|---|---|"]
    th = s["thesis"]
    for f, label, unit, nd in SIDE_BY_SIDE:
        def cell(e, which):
            d = th[e][which]
            return "n/a" if d is None else f"{d[f]:.{nd}f}"
        lines.append(f"| {label}, {unit} | {cell(e0, 'nominal')} | {cell(e1, 'nominal')} | {cell(e0, 'median')} "
                     f"| {cell(e1, 'median')} |")
    r, ra = s["recipe"], s["recipe_agreement"]
    lines += ["", "## The recipe in both engines", "",
              f"`{s['recipe_variant']}` as `{s['recipe_file']}` runs it (feet leveled, the turn trimmed, then the turn), "
              "on the same robots:", "",
              "| engine | passed | 95 % interval |", "|---|---|---|"]
    for e in (e0, e1):
        lines.append(f"| {e} | {r[e]['passed']}/{r[e]['episodes']} | {percent_range((r[e]['low'], r[e]['high']))} |")
    lines += ["", f"The engines give the same verdict on {ra['agree']} of {ra['pairs']} robots.", "",
              "Each part's episodes are in its folder (`turns-ENGINE/`, `recipe-ENGINE/`, `episodes.jsonl`).", ""]
    return "\n".join(lines)


def summary_files(p: Plan, results: dict, out: str = "results/crosscheck") -> dict:
    s = summarise(p, results)
    return {"summary.json": json.dumps(s, indent=2) + "\n", "summary.md": summary_md(p, s, out)}
