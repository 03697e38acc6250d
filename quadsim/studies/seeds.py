"""The registry of the scenario draws' seeds (``gaits/seeds.yaml``): which were used to choose something.

A draw that chose a gait, its parameters or the recipe is a *development* draw: its pass rates flatter
what was chosen on it. The studies name it in their summaries; ``quadsim validate`` refuses it. The
*validation* seeds are fresh draws kept for ``quadsim validate``.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from quadsim.common.errors import InputError
from quadsim.common.fileio import read_yaml, repo_relative
from quadsim.common.resources import data_path
from quadsim.common.yamlio import shown

SEEDS_FILE = data_path("gaits/seeds.yaml")
SECTIONS = {"development": "chose", "validation": "use"}


@dataclass(frozen=True)
class SeedUse:
    """One registered seed: its draw's size (scenarios 0..scenarios-1) and what it was used for."""

    seed: int
    scenarios: int
    purpose: tuple[str, ...]


@dataclass(frozen=True)
class SeedRegistry:
    development: dict[int, SeedUse]
    validation: dict[int, SeedUse]
    source: str

    def development_note(self, seed: int, scenarios: int, chooses: bool = False) -> str:
        """One sentence for a study's summary: whether its draw is a development draw. ``chooses``: the
        study itself chooses on its draw (a tune), which makes any draw one."""
        where = f"`{self.source}`"
        if seed in self.development:
            return (f"Development draw: seed {seed}, {scenarios} scenarios: a draw the gaits and the recipe were "
                    f"chosen on ({where}), so these pass rates flatter what was chosen on it; fresh draws: "
                    "`quadsim validate`.")
        if chooses:
            return (f"Development draw: seed {seed}, {scenarios} scenarios: this search chose on it, and it is not "
                    f"yet among the development seeds of {where}.")
        kind = "a validation seed of" if seed in self.validation else "not in"
        return (f"Draw: seed {seed}, {scenarios} scenarios, {kind} {where}: a study that chooses anything on it "
                "makes it a development seed.")


def load_seed_registry(path: str | Path | None = None) -> SeedRegistry:
    """The registry file (default ``gaits/seeds.yaml``); a malformed one is an InputError naming the field."""
    path = SEEDS_FILE if path is None else Path(path)
    src = str(path)
    data = read_yaml(path)
    if not isinstance(data, Mapping):
        raise InputError(src, "(top level)", f"must be a mapping with {', '.join(SECTIONS)}")
    bad = [k for k in data if k not in SECTIONS]
    if bad:
        raise InputError(src, str(bad[0]), f"unknown section; expected {', '.join(SECTIONS)}")
    out: dict[str, dict[int, SeedUse]] = {}
    seen: dict[int, str] = {}
    for section, what in SECTIONS.items():
        entries = data.get(section) or []
        if not isinstance(entries, list):
            raise InputError(src, section, f"must be a list of {{seed, scenarios, {what}}}, got {shown(entries)}")
        out[section] = {}
        for i, e in enumerate(entries):
            field = f"{section}[{i}]"
            if not isinstance(e, Mapping) or set(e) != {"seed", "scenarios", what}:
                raise InputError(src, field, f"must be a mapping of exactly seed, scenarios and {what}")
            seed, n, purpose = e["seed"], e["scenarios"], e[what]
            if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
                raise InputError(src, f"{field}.seed", f"must be an integer >= 0, got {shown(seed)}")
            if not isinstance(n, int) or isinstance(n, bool) or n < 1:
                raise InputError(src, f"{field}.scenarios", f"must be an integer >= 1, got {shown(n)}")
            purpose = [purpose] if isinstance(purpose, str) else purpose
            if not (isinstance(purpose, list) and purpose and all(isinstance(p, str) and p for p in purpose)):
                raise InputError(src, f"{field}.{what}", f"must be a sentence or a list of them, got {shown(e[what])}")
            if seed in seen:
                raise InputError(src, f"{field}.seed", f"seed {seed} is listed twice (also in {seen[seed]})")
            seen[seed] = field
            out[section][seed] = SeedUse(seed, n, tuple(purpose))
    return SeedRegistry(out["development"], out["validation"], repo_relative(path))
