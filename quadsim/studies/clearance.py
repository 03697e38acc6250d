"""Link-link and link-floor clearance along an episode: its logged poses put back into the robot's
collision shapes, one control tick at a time (a geometric replay, no physics).

Clearances are in mm: the least distance between two links' collision shapes (negative: the depth
they overlap), capped at ``within_mm`` (farther apart than that reads as that).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadsim.model.robot import default_robot, load_robot
from quadsim.sim.episode import urdf_text_for

WITHIN_MM = 20.0


@dataclass(frozen=True)
class Clearance:
    """Least clearances over an episode (mm), and the tick where each was least."""

    pairs: list            # [(link_a, link_b)], every pair of links but a link and its parent
    pair_min_mm: np.ndarray   # (P,)
    pair_tick: np.ndarray     # (P,) int
    links: list            # the non-foot links
    floor_min_mm: np.ndarray  # (L,) each non-foot link's least height above the floor
    floor_tick: np.ndarray    # (L,) int

    def closest(self, n: int = 3) -> list[tuple[str, str, float, int]]:
        """The ``n`` closest pairs: (link_a, link_b, clearance mm, tick)."""
        order = np.argsort(self.pair_min_mm, kind="stable")[:n]
        return [(*self.pairs[i], float(self.pair_min_mm[i]), int(self.pair_tick[i])) for i in order]


def episode_clearance(log, robot_file=None, ticks=None, within_mm: float = WITHIN_MM) -> Clearance:
    """The clearances of ``log``'s poses (base_link pose and measured joints) on its robot; ``ticks``:
    which control ticks (default all)."""
    from quadsim.sim.pybullet_engine import Sim

    robot = default_robot() if robot_file is None else load_robot(robot_file)
    ks = np.arange(len(log.t_s)) if ticks is None else np.asarray(ticks, dtype=int)
    with Sim(robot, urdf_text=urdf_text_for(robot_file), fixed_base=True) as sim:
        pair = np.full((len(ks), len(sim.self_pairs)), within_mm)
        floor = np.full((len(ks), len(sim.other_links)), within_mm)
        for i, k in enumerate(ks):
            sim.set_pose(log.base_pos_m[k], log.base_quat_xyzw[k], log.q_meas_rad[k])
            pair[i] = sim.self_clearance_mm(within_mm)
            floor[i] = sim.floor_clearance_mm(within_mm)
        pairs, links = list(sim.self_pair_names), list(sim.other_link_names)
    pi, fi = np.argmin(pair, axis=0), np.argmin(floor, axis=0)
    return Clearance(pairs, pair.min(axis=0), ks[pi], links, floor.min(axis=0), ks[fi])
