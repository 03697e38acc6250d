"""``quadsim validate``: the recipe on fresh draws of robots, the pass rate a builder may expect.

Every comparison ranks and tunes on the development draw (seed 0, ``gaits/seeds.yaml``), so its pass
rates flatter what was chosen on it. A validation runs the recipe (``gaits/recipe.yaml``: the variant,
the turn, the foot leveling and the turn trim) unchanged on the draws of seeds nothing was chosen on,
and reports the pooled pass rate with its 95 % Wilson interval. It refuses a development seed.

Each seed's draw is its scenarios 1..N: robots as drawn. Scenario 0, the nominal robot, is the same in
every draw and is the robot the gaits were developed on, so it is left out. The episodes run through
the batch machinery of ``quadsim compare`` (:mod:`quadsim.studies.batch`: the same tasks and hashes, the
same workers, resumable), one folder for all seeds, keys ``VARIANT@SEED#K``.
"""
from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path

import yaml

from analysis.passrate import CONFIDENCE, percent_range, wilson_interval
from quadsim.common.errors import InputError
from quadsim.common.fileio import is_stale, read_yaml, repo_relative, write_atomic
from quadsim.common.interrupt import Interrupted
from quadsim.common.resources import data_path
from quadsim.common.yamlio import shown
from quadsim.gait.walk import check_amount
from quadsim.model.scenarios import RANGES, check_range, describe, describe_ranges, draw_scenarios, load_ranges
from quadsim.studies.batch import (EPISODES_FILE, MAX_EPISODES_WITHOUT_YES, _failed_on, check_preparation,
                                   find_variant, folder_lock, make_tasks, normal_contact_sampling, read_results,
                                   report_command, run_batch, run_task)
from quadsim.studies.seeds import SeedRegistry, load_seed_registry
from quadsim.gait.variants import VARIANTS_FILE

GENERATOR = "quadsim validate"
RECIPE_FILE = data_path("gaits/recipe.yaml")
RANGES_FILE = "ranges.yaml"
# key -> (what it must be, may it be null)
RECIPE_KEYS = {"variant": ("a registered variant's name", False), "turn_deg": ("a turn, deg", False),
               "level_feet_mm": ("a leveling resolution, mm", True),
               "trim_turn_deg": ("a calibration turn, deg", True),
               "thresholds": ("a pass-criteria file under the package data (gaits/...)", True)}


@dataclass(frozen=True)
class Recipe:
    """The recommended turn as a builder runs it: ``variant`` turning ``turn_deg`` (deg), its feet first
    leveled with heights read to +-``level_feet_mm`` (mm; None: not leveled), then its turn trimmed by a
    calibration turn of ``trim_turn_deg`` (deg; None: not trimmed); verdicts by ``thresholds_file``
    (None: the report's defaults)."""

    variant: str
    turn_deg: float
    level_feet_mm: float | None
    trim_turn_deg: float | None
    thresholds_file: Path | None
    source: str

    def describe(self) -> str:
        """One sentence: what each robot does."""
        steps = []
        if self.level_feet_mm is not None:
            steps.append(f"its feet leveled first, each foot's height read to +-{self.level_feet_mm:g} mm "
                         "(`quadsim level`)")
        if self.trim_turn_deg is not None:
            steps.append(f"its turn trimmed by a {self.trim_turn_deg:g} deg calibration turn (`quadsim trim-turn`)")
        how = "; ".join(steps) if steps else "neither leveled nor trimmed"
        return f"`{self.variant}` turning {self.turn_deg:g} deg; {how}"

    def as_dict(self) -> dict:
        return {"variant": self.variant, "turn_deg": self.turn_deg, "level_feet_mm": self.level_feet_mm,
                "trim_turn_deg": self.trim_turn_deg,
                "thresholds": None if self.thresholds_file is None else repo_relative(self.thresholds_file)}


def load_recipe(path: str | Path | None = None) -> Recipe:
    """The recipe file (default ``gaits/recipe.yaml``); a missing or bad key is an InputError naming it."""
    path = RECIPE_FILE if path is None else Path(path)
    src = str(path)
    data = read_yaml(path)
    if not isinstance(data, Mapping):
        raise InputError(src, "(top level)", f"must be a mapping of {', '.join(RECIPE_KEYS)}")
    for key in data:
        if key not in RECIPE_KEYS:
            raise InputError(src, str(key), f"unknown key; expected {', '.join(RECIPE_KEYS)}")
    for key, (what, nullable) in RECIPE_KEYS.items():
        if key not in data or (data[key] is None and not nullable):
            raise InputError(src, key, f"missing; must be {what}")
    if not isinstance(data["variant"], str):
        raise InputError(src, "variant", f"must be {RECIPE_KEYS['variant'][0]}, got {shown(data['variant'])}")
    numbers = {}
    for key in ("turn_deg", "level_feet_mm", "trim_turn_deg"):
        v = data[key]
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
            raise InputError(src, key, f"must be {RECIPE_KEYS[key][0]}, got {shown(v)}")
        numbers[key] = None if v is None else float(v)
    thresholds = data["thresholds"]
    if thresholds is not None:
        if not isinstance(thresholds, str) or not data_path(thresholds).is_file():
            raise InputError(src, "thresholds", f"no such pass-criteria file under the package data: {shown(thresholds)}")
        thresholds = data_path(thresholds)
    return Recipe(data["variant"], numbers["turn_deg"], numbers["level_feet_mm"], numbers["trim_turn_deg"],
                  thresholds, repo_relative(path))


def check_seeds(seeds: list[int], registry: SeedRegistry) -> list[int]:
    """The seeds, refused (InputError) when one repeats or is a development seed."""
    seen = set()
    for seed in seeds:
        if seed in seen:
            raise InputError("--seeds", "seeds", f"seed {seed} is given twice")
        seen.add(seed)
        if seed in registry.development:
            fresh = ", ".join(str(s) for s in registry.validation) or "none registered"
            raise InputError("--seeds", "seeds", f"seed {seed} is a development seed ({registry.source}: gaits or "
                                                 "the recipe were chosen on its draw); a validation needs a fresh "
                                                 f"draw (validation seeds: {fresh})")
    return list(seeds)


def scenario_ranges(ranges_file=None, friction_range=None) -> dict:
    """The draw's ranges: the defaults, a ranges file's on top, then ``friction_range`` (low, high) if given."""
    ranges = load_ranges(ranges_file)
    if friction_range is not None:
        ranges["friction"] = check_range("--friction-range", "friction", list(friction_range))
    return ranges


@dataclass(frozen=True)
class Plan:
    recipe: Recipe
    variants_file: Path
    seeds: list[int]
    scenarios: int
    ranges: dict
    draws: dict  # seed -> its scenarios 1..N
    tasks: list[dict]
    registry: SeedRegistry
    physics_hz: float | None
    contact_sampling: str | None


def plan(recipe: Recipe, seeds: list[int], scenarios: int = 20, *, variants_file=None, ranges_file=None,
         friction_range=None, physics_hz=None, contact_sampling=None, registry: SeedRegistry | None = None,
         yes: bool = False, **task_options) -> Plan:
    """Every episode of a validation, checked before anything runs (InputError on bad input).
    ``task_options``: further keyword arguments of :func:`quadsim.studies.batch.make_tasks` (an option a
    comparison's tasks take, e.g. another engine), passed to every seed's tasks."""
    registry = load_seed_registry() if registry is None else registry
    seeds = check_seeds(seeds, registry)
    if scenarios < 1:
        raise InputError("--scenarios", "scenarios", f"must be >= 1, got {scenarios}")
    if len(seeds) * scenarios > MAX_EPISODES_WITHOUT_YES and not yes:
        raise InputError("--scenarios", "scenarios", f"{len(seeds)} seeds x {scenarios} robots = "
                                                     f"{len(seeds) * scenarios} episodes, more than "
                                                     f"{MAX_EPISODES_WITHOUT_YES}; pass --yes to run them all")
    variants_file = Path(VARIANTS_FILE if variants_file is None else variants_file)
    variant = find_variant(variants_file, recipe.variant)
    turn_deg = check_amount("turn", recipe.turn_deg, f"{recipe.source}: turn_deg")
    trim, level = check_preparation("turn", recipe.trim_turn_deg, recipe.level_feet_mm,
                                    f"{recipe.source}: trim_turn_deg", f"{recipe.source}: level_feet_mm")
    recipe = replace(recipe, turn_deg=turn_deg, trim_turn_deg=trim, level_feet_mm=level)
    th = None
    if recipe.thresholds_file is not None:
        from analysis.thresholds import load_thresholds

        th = load_thresholds(recipe.thresholds_file).as_dict()
    ranges = scenario_ranges(ranges_file, friction_range)
    draws, tasks = {}, []
    for seed in seeds:
        draws[seed] = draw_scenarios(scenarios + 1, seed, ranges)[1:]
        tasks += make_tasks([variant], draws[seed], "turn", turn_deg, seed, physics_hz, thresholds=th,
                            contact_sampling=contact_sampling, trim_turn_deg=trim, level_feet_mm=level,
                            seed_in_key=True, **task_options)
    return Plan(recipe, variants_file, seeds, scenarios, ranges, draws, tasks, registry, physics_hz,
                contact_sampling)


def validate(p: Plan, out_dir, *, workers: int = 2, scheduler=None, progress: bool = True, runner=run_task) -> dict:
    """Run (or resume) every episode of the plan into ``out_dir`` and write its summaries; returns the
    summary (as summary.json holds it)."""
    try:
        with folder_lock(out_dir) as out:
            results = run_batch(p.tasks, out, workers=workers, scheduler=scheduler, progress=progress,
                                runner=runner, label="validate")
            files = summary_files(p, results, out)
            for name, text in files.items():
                write_atomic(out / name, text)
    except Interrupted as exc:
        if exc.detail:
            raise
        raise Interrupted(exc.signum, f"no finished episode lost ({Path(out_dir) / EPISODES_FILE}); the same "
                                      "command runs the rest") from None
    return json.loads(files["summary.json"])


def stale_validation(p: Plan, out_dir) -> list[str]:
    """Why a validation folder is not what the plan gives, without running anything (empty: current)."""
    out = Path(out_dir)
    done = read_results(out / EPISODES_FILE) if (out / EPISODES_FILE).exists() else {}
    why = [f"{out / EPISODES_FILE}: episode {t['key']} missing or made from other inputs"
           for t in p.tasks if done.get(t["key"], {}).get("hash") != t["hash"]]
    if why:
        return why
    files = summary_files(p, [done[t["key"]] for t in p.tasks], out)
    return [f"{out / n}: differs from its episodes" for n, text in files.items() if is_stale(out / n, text)]


def _passed(results: list[dict]) -> int:
    return sum(1 for r in results if r["status"] == "ok" and r["summary"]["verdict"] == "pass")


def _rate(passed: int, episodes: int) -> dict:
    low, high = wilson_interval(passed, episodes)
    return {"passed": passed, "episodes": episodes, "pass_rate": round(passed / episodes, 6) if episodes else 0.0,
            "wilson95_low": low, "wilson95_high": high}


def summarise(p: Plan, results: list[dict]) -> dict:
    """The validation's figures: per seed and pooled pass rates with their intervals, every failure."""
    by_key = {r["key"]: r for r in results}
    per_seed, failures, errors = [], [], []
    for seed in p.seeds:
        mine = [by_key[t["key"]] for t in p.tasks if t["seed"] == seed]
        per_seed.append({"seed": seed, **_rate(_passed(mine), len(mine))})
    for t in p.tasks:
        r = by_key[t["key"]]
        entry = {"key": t["key"], "seed": t["seed"], "scenario": t["scenario"]["index"],
                 "robot": describe(t["scenario"])}
        if r["status"] != "ok":
            errors.append({**entry, "reason": r["reason"]})
        elif r["summary"]["verdict"] != "pass":
            failures.append({**entry, "failed_on": _failed_on(r["summary"]), "failures": r["summary"]["failures"],
                             **({"calibration_yaw_deg": r["trim"]["achieved_deg"]} if "trim" in r else {})})
    avoided = sorted(p.registry.development)
    return {"generated_by": f"{GENERATOR} (DO NOT EDIT)", "recipe": p.recipe.as_dict(), "recipe_file": p.recipe.source,
            "seeds": p.seeds, "robots_per_seed": p.scenarios, "scenarios": f"1-{p.scenarios} of each seed's draw",
            "ranges": {k: [float(lo), float(hi)] for k, (lo, hi) in p.ranges.items()},
            "development_seeds_avoided": avoided, "seed_registry": p.registry.source,
            "confidence": CONFIDENCE, "pooled": _rate(_passed(results), len(results)), "per_seed": per_seed,
            "failures": failures, "errors": errors}


def _ranges_text(ranges: dict) -> str:
    head = (f"# DO NOT EDIT: generated by `{GENERATOR}`: the ranges its robots were drawn from.\n"
            "# Scenario ranges for `quadsim report --scenario-ranges` (factor: [low, high]).\n")
    return head + yaml.safe_dump({k: [float(v[0]), float(v[1])] for k, v in ranges.items()}, sort_keys=False)


def _rerun(p: Plan, out: Path) -> str:
    """The commands that rerun one validation episode (seed S, robot K) with its full report."""
    r = p.recipe
    registry = Path(p.variants_file).resolve() == Path(VARIANTS_FILE).resolve()
    pick = f"--variant {r.variant}" if registry else f"--variants {repo_relative(p.variants_file)} --variant {r.variant}"
    ranges = None if p.ranges == RANGES else repo_relative(out / RANGES_FILE)
    cmd = report_command("turn", r.turn_deg, "S", "--params TRIMMED.yaml" if r.trim_turn_deg is not None else pick,
                         r.thresholds_file, ranges, p.physics_hz, normal_contact_sampling(p.contact_sampling),
                         r.level_feet_mm, _engine(p))
    if r.trim_turn_deg is not None:
        cmd = (f"quadsim trim-turn {pick} --commanded-deg {r.trim_turn_deg:g} --measured-deg YAW --out TRIMMED.yaml` "
               f"(YAW: the robot's calibration yaw, in the failures table or `trim` in {EPISODES_FILE}), then `{cmd}")
    return cmd


def _engine(p: Plan) -> str:
    """The physics engine the plan's episodes run in (a task names it only when it is not pybullet)."""
    return p.tasks[0].get("engine", "pybullet") if p.tasks else "pybullet"


def _registered(p: Plan) -> str:
    """Whether the drawn seeds are the registry's validation seeds, as a clause."""
    unregistered = [str(x) for x in p.seeds if x not in p.registry.validation]
    if not unregistered:
        return " (validation seeds of the registry)"
    return f" ({', '.join(unregistered)} not in the registry: list {'it' if len(unregistered) == 1 else 'them'} " \
           "under `validation` before committing this)"


def summary_md(p: Plan, s: dict, out: Path) -> str:
    pooled = s["pooled"]
    crit = (f"pass criteria from `{repo_relative(p.recipe.thresholds_file)}`" if p.recipe.thresholds_file is not None
            else "the report's default pass criteria")
    avoided = ", ".join(str(x) for x in s["development_seeds_avoided"]) or "none registered"
    lines = [f"<!-- DO NOT EDIT: generated by `{GENERATOR}` from {Path(p.recipe.source).name}. -->", "",
             f"# Validation of the recipe: {len(p.seeds)} fresh draw{'s' if len(p.seeds) != 1 else ''} of "
             f"{p.scenarios} robots", "",
             f"The recipe (`{p.recipe.source}`): {p.recipe.describe()}; {crit}; simulated in {_engine(p)}, "
             "link-link contact checked.", "",
             f"Each draw is scenarios 1-{p.scenarios} of its seed, robots as drawn within "
             f"{describe_ranges(p.ranges)}. Scenario 0, the nominal robot, is the same in every draw and the robot "
             "the gaits were developed on, so it is left out.", "",
             f"Development seeds avoided (`{s['seed_registry']}`): {avoided}. Seeds drawn: "
             f"{', '.join(str(x) for x in p.seeds)}{_registered(p)}.", "",
             f"**Pooled: {pooled['passed']}/{pooled['episodes']} pass, {100 * CONFIDENCE:g} % Wilson interval "
             f"{percent_range((pooled['wilson95_low'], pooled['wilson95_high']))}.**", "",
             "| seed | passed | 95 % interval |", "|---:|---:|---:|"]
    for row in [*s["per_seed"], {"seed": "all", **pooled}]:
        lines.append(f"| {row['seed']} | {row['passed']}/{row['episodes']} | "
                     f"{percent_range((row['wilson95_low'], row['wilson95_high']))} |")
    lines += ["", "## Failures", ""]
    if not s["failures"]:
        lines.append("No robot failed.")
    else:
        trim = p.recipe.trim_turn_deg is not None
        lines += ["Each: the criteria it failed with its figure: margin (min, mm), slip (worst per stance phase, mm), "
                  "yaw (error, deg), belly (body on the floor), fell, tilt (deg)."
                  + (" Calibration yaw: what its calibration turn made (deg)." if trim else ""), "",
                  "| seed | robot | drawn | failed on |" + (" calibration yaw deg |" if trim else ""),
                  "|---:|---:|---|---|" + ("---:|" if trim else "")]
        for f in s["failures"]:
            lines.append(f"| {f['seed']} | {f['scenario']} | {f['robot']} | {', '.join(f['failed_on'])} |"
                         + (f" {f['calibration_yaw_deg']:.2f} |" if trim else ""))
    if s["errors"]:
        lines += ["", "## Episodes that failed to run", ""]
        lines += [f"- `{e['key']}`: {e['reason']}" for e in s["errors"]]
    lines += ["", f"One episode's full report (steps, events, explanations, plots), seed S and robot K: "
                  f"`{_rerun(p, out)}`."]
    return "\n".join(lines) + "\n"


def summary_files(p: Plan, results: list[dict], out: Path) -> dict:
    s = summarise(p, results)
    files = {"summary.json": json.dumps(s, indent=2, sort_keys=False) + "\n", "summary.md": summary_md(p, s, out)}
    if p.ranges != RANGES:
        files[RANGES_FILE] = _ranges_text(p.ranges)
    return files
