"""An episode to scrub: an episode log (``quadsim run --log``) or a report folder (``quadsim report``).

Both give, per control tick k: the CoM's ground projection, the measured support polygon and the static
stability margin (the report's numbers, :func:`analysis.report.build_report`), and the stance feet; the
step table is the report's. Only a log holds the joints and the base pose (so the 3D robot) and the feet's
contact points (so the slip trails): a report folder keeps neither, and :attr:`Replay.has_pose` is False.
World frame of the episode log (x forward at the start, y left, z up); ground points in mm, poses in m.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from quadsim.common.errors import InputError
from quadsim.model.robot import LEG_NAMES

LEG_LABELS = tuple(n.upper() for n in LEG_NAMES)
DEFAULT_MARGIN_BAR_MM = 5.0  # the report's own bar when it names none


@dataclass
class Replay:
    """Frames of one episode; arrays over N ticks. ``support_xy_mm[k]`` is (V, 2), V = 0..4 vertices."""

    source: str
    t_s: np.ndarray
    com_xy_mm: np.ndarray
    support_xy_mm: list
    margin_mm: np.ndarray  # NaN before the robot has landed
    stance: np.ndarray  # (N, 4) bool, the feet the gait has down
    steps: list
    margin_bar_mm: float
    summary: dict
    q_rad: np.ndarray | None = None  # (N, 4, 3) URDF joint positions (servo angles)
    base_pos_m: np.ndarray | None = None
    base_quat_xyzw: np.ndarray | None = None
    foot_xy_mm: np.ndarray | None = None  # (N, 4, 2) where each foot touches the floor
    foot_touched: np.ndarray | None = None  # (N, 4) bool
    meta: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.t_s)

    @property
    def has_pose(self) -> bool:
        return self.q_rad is not None

    def tick_at(self, t_s: float) -> int:
        """The tick whose time is nearest ``t_s``."""
        return int(np.clip(np.searchsorted(self.t_s, t_s - 1e-9), 0, self.n - 1))

    def margin_colour(self, k: int) -> tuple[int, int, int]:
        """RGB of the support polygon at tick k: red with the CoM outside it, amber inside but nearer its
        edge than the margin bar, green beyond the bar, grey before landing."""
        m = self.margin_mm[k]
        if not np.isfinite(m):
            return (150, 150, 150)
        if m < 0.0:
            return (220, 40, 40)
        return (235, 160, 20) if m < self.margin_bar_mm else (40, 170, 70)

    def slip_trail_mm(self, k: int, leg: int) -> np.ndarray:
        """(M, 2, 2) mm: segments joining where foot ``leg`` touched the floor at consecutive ticks up to
        tick k (its slip trail: a foot that holds its ground draws a dot, one that slides a line); empty
        without a log."""
        if self.foot_xy_mm is None or k < 1:
            return np.zeros((0, 2, 2))
        xy = self.foot_xy_mm[: k + 1, leg]
        both = self.foot_touched[1: k + 1, leg] & self.foot_touched[:k, leg]
        return np.stack([xy[:-1][both], xy[1:][both]], axis=1)

    def step_rows(self) -> list[str]:
        """One line per gait step: index, what moves, its time span, least margin and slip."""
        rows = []
        for st in self.steps:
            slip = sum((st.get("slip_mm") or {}).values())
            margin = st.get("min_margin_mm")
            rows.append(f"{st['index']:>2} {st['moving']:<4} {st['start_t_s']:5.2f}-{st['end_t_s']:5.2f} s  "
                        f"margin {'-' if margin is None else f'{margin:+.1f}'} mm  slip {slip:.1f} mm")
        return rows


def _stance_from_moving(moving) -> np.ndarray:
    m = np.asarray(moving, dtype=int)
    legs = np.arange(4)[None, :]
    return (m[:, None] != legs) & (m[:, None] != 4) | (m[:, None] < 0)


def _from_report(report: dict, source: str, log=None) -> Replay:
    try:
        s = report["samples"]
        t = np.asarray(s["t"], dtype=float)
        com = np.asarray(s["com_xy_mm"], dtype=float).reshape(len(t), 2)
        support = [np.asarray(p, dtype=float).reshape(-1, 2) for p in s["support_xy_mm"]]
        margin = np.asarray([np.nan if m is None else m for m in s["margin_mm"]], dtype=float)
        moving = s["moving"]
        steps = list(report["steps"])
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(source, "samples", f"not a quadsim report: {exc}") from None
    if not (len(support) == len(margin) == len(moving) == len(t)) or len(t) == 0:
        raise InputError(source, "samples", "its per-tick series differ in length or are empty")
    bar = float((report.get("margin_loss") or {}).get("bar_mm", DEFAULT_MARGIN_BAR_MM))
    rep = Replay(source, t, com, support, margin, _stance_from_moving(moving), steps, bar,
                 dict(report.get("summary") or {}), meta={k: report.get(k) for k in ("gait", "amount", "variant")})
    if log is not None:
        rep.stance = np.asarray(log.planned_stance, dtype=bool)
        rep.q_rad = np.asarray(log.q_meas_rad, dtype=float)
        rep.base_pos_m = np.asarray(log.base_pos_m, dtype=float)
        rep.base_quat_xyzw = np.asarray(log.base_quat_xyzw, dtype=float)
        rep.foot_xy_mm = 1000.0 * np.asarray(log.foot_touch_point_m, dtype=float)[..., :2]
        rep.foot_touched = np.asarray(log.foot_touched, dtype=bool)
        rep.meta.update({k: log.meta.get(k) for k in ("gait", "amount", "variant", "robot_file")})
    return rep


def load_replay(path) -> Replay:
    """An episode log (``.npz``) or a report folder (holding ``report.json``), or that ``report.json``;
    anything else is an InputError naming the path."""
    p = Path(str(path).strip()).expanduser()
    source = str(path)
    if p.is_dir():
        p = p / "report.json"
    if not p.exists():
        raise InputError(source, "(file)", "no such episode log or report folder")
    if p.suffix == ".npz":
        from analysis.report import build_report

        from quadsim.sim.log import EpisodeLog

        try:
            log = EpisodeLog.load(p)
            report = build_report(log)
        except Exception as exc:  # a damaged or foreign .npz: one line, not a traceback
            raise InputError(source, "(file)", f"not a quadsim episode log: {exc}") from None
        return _from_report(report, source, log)
    if p.name == "report.json":
        try:
            report = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise InputError(source, "report.json", f"cannot read: {exc}") from None
        return _from_report(report, source)
    raise InputError(source, "(file)", "expected an episode log (.npz) or a report folder (report.json)")
