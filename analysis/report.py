"""The episode report: report.json, report.md and plots from an :class:`EpisodeLog`.

``build_report(log, thresholds)`` returns the content of report.json (a plain dict, floats rounded so
the JSON is byte-identical for identical input); ``write_report(report, log, out_dir)`` writes the
JSON, the Markdown and the PNG plots, each atomically.

Coordinates in the report: ground plane in mm, x forward at the start, y left (= 1000 * world xy);
heights mm above the floor; angles deg; times s (the time of a sample, which ends its tick).
The analysis starts when the robot has landed: the first tick with three feet on the floor and the
body no longer falling or bouncing (|vertical speed| < LANDED_VZ_MM_S), else the first tick with three
feet supporting it (in contact or within the contact gap), else the first tick with any foot on the
floor. So a robot spawned a little above the floor is not reported as falling, nor, when its servo
errors make some feet touch first, as tipping over them while the rest come down.
"""
from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np

from quadsim.common.fileio import write_atomic

from analysis import slip as slip_mod
from analysis import tipping
from analysis.stability import nesm_mm, static_margin_mm
from analysis.support import (LEG_LABELS, ground_xy_mm, measured_support, planned_support, polygon_kind, support_feet,
                      unpad)
from analysis.thresholds import Thresholds

# The spawn drop is over once the body moves up or down slower than this (mm/s); standing, under 2.
LANDED_VZ_MM_S = 5.0

GENERATOR = "quadsim report"
SCHEMA_VERSION = 1
PLOT_FILES = ("top_view.png", "margin.png", "slip.png", "attitude.png")
# Rounding (decimals) per kind of value: 0.01 mm and 0.01 deg are far below what matters for a
# 3D-printed robot and far above physics round-off, so identical runs give identical JSON.
_MM, _DEG, _S, _RATIO, _KG = 2, 2, 3, 3, 4
MAX_EVENTS_IN_MARKDOWN = 60
# Top view: at most this many leg lifts labelled, on a ring this far (points) from their CoM points.
MAX_LIFT_LABELS, LIFT_LABEL_RING_PT = 16, 70.0
# CoM-outside intervals shallower than this (mm) get no event sentence (contact flicker on an edge).
REPORTED_OUTSIDE_MM = 0.05
# A lift margin this close to zero (mm) is the 'CoM on the triangle's edge' case of the square stance.
ON_EDGE_MM = 2.0
# A handover: the ticks where the load moves between the legs, from one tick before a planned stance
# change (a foot that sits lower than planned touches early) to this many after it (the load settling).
HANDOVER_TICKS_BEFORE, HANDOVER_TICKS_AFTER = 1, 3


# ---------------------------------------------------------------------------------------------
# rounding


def _r(x, nd: int):
    """Round to ``nd`` decimals; NaN/inf -> None; -0.0 -> 0.0."""
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x):
        return None
    return round(x, nd) + 0.0


def _rl(a, nd: int):
    """Round an array (any shape) into nested lists."""
    a = np.asarray(a, dtype=float)
    if a.ndim == 0:
        return _r(a, nd)
    return [_rl(x, nd) for x in a]


def _num(x, nd: int) -> str:
    """A figure for the text, rounded once: to the decimals report.json keeps, printed with all of them,
    so report.md, its events and its failure list show the number report.json holds."""
    v = _r(x, nd)
    return "-" if v is None else f"{v:.{nd}f}"


def _mm(x) -> str:
    return _num(x, _MM)


def _deg(x) -> str:
    return _num(x, _DEG)


def _pct(ratio) -> str:
    """A ratio (report.json keeps 3 decimals) as a percentage with the 1 decimal those give."""
    v = _r(ratio, _RATIO)
    return "-" if v is None else f"{100.0 * v:.1f}%"


def _jsonable(x):
    """Meta values -> plain JSON types (numpy scalars and arrays included), floats kept as they are."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, np.generic):
        return _jsonable(x.item())
    if isinstance(x, float):
        return _r(x, 9)
    return x


# ---------------------------------------------------------------------------------------------
# analysis


def _leg_word(moving: int) -> str:
    return LEG_LABELS[moving] if 0 <= moving < 4 else ("body" if moving == 4 else "idle")


def _step_runs(step_index, moving):
    """(step index, moving code, start tick, end tick) for each contiguous run of one step index."""
    si = np.asarray(step_index, dtype=int)
    out = []
    if len(si) == 0:
        return out
    change = np.flatnonzero(np.diff(si) != 0) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change - 1, [len(si) - 1]])
    for s, e in zip(starts.tolist(), ends.tolist()):
        if si[s] < 0:
            continue
        codes, counts = np.unique(np.asarray(moving[s:e + 1], dtype=int), return_counts=True)
        out.append((int(si[s]), int(codes[np.argmax(counts)]), s, e))
    return out


def _nanmin(a):
    a = np.asarray(a, dtype=float)
    return float(np.nanmin(a)) if np.any(np.isfinite(a)) else float("nan")


def _analyse(log, th: Thresholds) -> dict:
    """Every per-tick quantity the report needs, unrounded."""
    t = np.asarray(log.t_s, dtype=float)
    n = len(t)
    if n == 0:
        raise ValueError("episode log has no samples")
    dt = float(np.median(np.diff(t))) if n > 1 else 1.0 / float(log.meta.get("control_hz", 50.0))
    mu = float(log.meta.get("friction") or 0.0)
    if not mu > 0:
        raise ValueError(f"episode log meta 'friction' must be > 0, got {log.meta.get('friction')!r}")
    com = np.asarray(log.com_m, dtype=float)
    com_xy = ground_xy_mm(com)
    com_z = 1000.0 * com[:, 2]
    down = support_feet(log, th.contact_gap_mm)
    contact = np.asarray(log.foot_contact, dtype=bool)
    verts, counts = measured_support(log, th.contact_gap_mm)
    pverts, pcounts = planned_support(log)
    margin = static_margin_mm(com_xy, verts, counts)
    planned_margin = static_margin_mm(com_xy, pverts, pcounts)
    vz_mm_s = 1000.0 * np.asarray(log.base_lin_vel_m_s, dtype=float)[:, 2]
    settled = np.flatnonzero((contact.sum(axis=1) >= 3) & (np.abs(vz_mm_s) < LANDED_VZ_MM_S))
    standing = settled if len(settled) else np.flatnonzero(down.sum(axis=1) >= 3)
    landed = standing if len(standing) else np.flatnonzero(contact.any(axis=1))
    first = int(landed[0]) if len(landed) else n
    active = np.arange(n) >= first
    stance = np.asarray(log.planned_stance, dtype=bool)
    # Rocking: every foot planned down, one of them off the floor, so the robot stands on a tripod.
    four_planned = active & stance.all(axis=1)
    rocking = four_planned & (stance & ~down).any(axis=1)
    change = np.flatnonzero((stance[1:] != stance[:-1]).any(axis=1)) + 1
    handover = np.zeros(n, dtype=bool)
    for k in change:
        handover[max(k - HANDOVER_TICKS_BEFORE, 0):k + HANDOVER_TICKS_AFTER + 1] = True
    sl = slip_mod.analyse_slip(log, mu, th.slip_noise_floor_mm, th.min_normal_force_n)
    rpy = np.asarray(log.base_rpy_rad, dtype=float)
    roll_deg, pitch_deg = tipping.tilt_deg(rpy)
    tilt = np.maximum(np.abs(roll_deg), np.abs(pitch_deg))
    base = np.asarray(log.base_pos_m, dtype=float)
    return dict(
        t=t, n=n, dt=dt, mu=mu, com_xy=com_xy, com_z=com_z, verts=verts, counts=counts,
        pverts=pverts, pcounts=pcounts, feet_xy=ground_xy_mm(log.foot_contact_point_m),
        margin=np.where(active, margin, np.nan), planned_margin=np.where(active, planned_margin, np.nan),
        nesm=np.where(active, nesm_mm(margin, com_z), np.nan), first=first, active=active,
        slip=sl, roll=roll_deg, pitch=pitch_deg, tilt=np.where(active, tilt, 0.0),
        base_xy=ground_xy_mm(base), base_z=1000.0 * base[:, 2], rpy=rpy, contact=contact,
        stance=stance, four_planned=four_planned, rocking=rocking, handover=handover,
        body_contact=np.asarray(log.body_contact, dtype=bool) & active,
        moving=np.asarray(log.moving, dtype=int), step_index=np.asarray(log.step_index, dtype=int),
    )


def _goal(log, a) -> dict:
    """Commanded and achieved motion: deg of yaw for a turn, mm forward for straight, from the
    command tick to the end."""
    gait = str(log.meta.get("gait", ""))
    # Measured from the sample before the command (meta['command_tick']): settling is not motion.
    k0 = min(max(0, int(log.meta.get("command_tick", 0) or 0) - 1), a["n"] - 1)
    yaw0, yaw1 = float(a["rpy"][k0, 2]), float(a["rpy"][-1, 2])
    d = a["base_xy"][-1] - a["base_xy"][k0]
    heading = np.array([math.cos(yaw0), math.sin(yaw0)])
    along = float(d @ heading)
    across = float(d @ np.array([-heading[1], heading[0]]))
    commanded = float(log.meta.get("commanded") or 0.0)
    if gait == "straight":
        achieved = along
        yaw_error = math.degrees(yaw1 - yaw0)
        position_error = math.hypot(along - commanded, across)
        unit = "mm"
    else:
        achieved = math.degrees(yaw1 - yaw0)
        yaw_error = achieved - commanded
        position_error = math.hypot(*d)
        unit = "deg"
    return dict(k0=k0, commanded=commanded, achieved=achieved, unit=unit, yaw_error_deg=yaw_error,
                position_error_mm=position_error, along_mm=along, across_mm=across)


def _outward_push(log, a, first_step: int):
    """Mean outward horizontal force (N) per foot in contact that the legs put on the floor while
    standing before the first step (minus the floor's friction along the body-centre-to-foot line)."""
    k = slice(a["first"], first_step)
    if first_step <= a["first"]:
        return None
    fr = np.asarray(log.foot_friction_n, dtype=float)[k, :, :2]
    d = a["feet_xy"][k] - a["base_xy"][k][:, None, :]
    unit = d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-9)
    radial = np.einsum("nfi,nfi->nf", fr, unit)
    c = a["contact"][k]
    return float(-radial[c].mean()) if c.any() else None


def _stance_radius(a, k: int) -> float:
    """Mean horizontal distance (mm) of the four feet from the body origin at tick ``k``."""
    d = a["feet_xy"][k] - a["base_xy"][k]
    return float(np.mean(np.hypot(d[:, 0], d[:, 1])))


def _steps(a, th: Thresholds) -> list[dict]:
    out = []
    inc = a["slip"].increments_mm
    use = a["slip"].friction_use
    for index, moving, s, e in _step_runs(a["step_index"], a["moving"]):
        ticks = slice(s, e + 1)
        stance_feet = np.flatnonzero(a["stance"][ticks].all(axis=0))
        lift = None
        if 0 <= moving < 4:
            up = np.flatnonzero(~a["contact"][ticks, moving])
            lift = s + int(up[0]) if len(up) else None
        slip = {LEG_LABELS[f]: float(inc[ticks, f].sum()) for f in stance_feet}
        fu = {LEG_LABELS[f]: float(use[ticks, f].max()) for f in stance_feet}
        out.append(dict(
            index=index, moving_code=moving, moving=_leg_word(moving), start=s, end=e, lift=lift,
            stance_feet=[LEG_LABELS[f] for f in stance_feet], slip_mm=slip, friction_use=fu,
            min_margin_mm=_nanmin(a["margin"][ticks]), min_planned_margin_mm=_nanmin(a["planned_margin"][ticks]),
            margin_at_lift_mm=float(a["planned_margin"][lift]) if lift is not None else None,
            lift_support=unpad(a["pverts"][lift], a["pcounts"][lift]) if lift is not None else None,
            lift_com=a["com_xy"][lift] if lift is not None else None,
            measured_margin_at_lift_mm=float(a["margin"][lift]) if lift is not None else None,
            com_outside_s=float(np.sum(~(a["margin"][ticks] >= 0) & a["active"][ticks]) * a["dt"]),
            body_contact=bool(a["body_contact"][ticks].any()),
            max_tilt_deg=float(a["tilt"][ticks].max()),
        ))
    return out


def _step_at(steps, k):
    for st in steps:
        if st["start"] <= k <= st["end"]:
            return st
    return None


def _context(steps, k, t) -> tuple[str, int | None]:
    st = _step_at(steps, k)
    if st is None:
        return f"t = {t[k]:.2f} s, idle", None
    verb = "moves" if st["moving"] == "body" else "lifts"
    return f"t = {t[k]:.2f} s, step {st['index']} ({st['moving']} {verb})", st["index"]


def _events(log, a, steps, th: Thresholds, fall) -> list[dict]:
    """What went wrong, in time order, each with a sentence."""
    t, dt = a["t"], a["dt"]
    ev = []

    def add(k, kind, text, order):
        ctx, step = _context(steps, k, t)
        ev.append(dict(t_s=_r(t[k], _S), tick=int(k), step=step, kind=kind, text=f"{ctx}: {text}", _o=order))

    for st in steps:
        if st["lift"] is not None and st["margin_at_lift_mm"] < th.min_stability_margin_mm:
            m = st["margin_at_lift_mm"]
            where = f"{_mm(m)} mm inside" if m >= 0 else f"{_mm(-m)} mm outside"
            add(st["lift"], "low_margin_at_lift",
                f"{st['moving']} lifts with the CoM {where} the triangle of the other three feet "
                f"(limit {th.min_stability_margin_mm:g} mm)", 0)
    for iv in tipping.outside_support_intervals(np.where(a["active"], a["margin"], 0.0), dt):
        k = iv.worst_tick
        if not np.isfinite(iv.worst):
            add(iv.start, "no_support", f"no foot on the floor for {iv.duration_s:.2f} s", 1)
            continue
        if iv.worst > -REPORTED_OUTSIDE_MM:
            continue  # on the edge to within round-off: counted in the totals, not worth a sentence
        kind = polygon_kind(a["counts"][k])
        add(iv.start, "com_outside",
            f"CoM {_mm(-iv.worst)} mm outside the support {kind} for {iv.duration_s:.2f} s", 1)
    inc, use = a["slip"].increments_mm, a["slip"].friction_use
    named = set()  # (foot, first tick, last tick) of the steps with a per-step slip event
    for st in steps:
        ticks = slice(st["start"], st["end"] + 1)
        slid = [(leg, mm) for leg, mm in st["slip_mm"].items() if mm > th.max_slip_mm_per_step]
        if slid:
            first = min(int(np.flatnonzero(inc[ticks, LEG_LABELS.index(leg)] > 0)[0]) for leg, _ in slid)
            words = ", ".join(f"{leg} {_mm(mm)} mm" for leg, mm in slid)
            add(st["start"] + first, "slip", f"{words.replace(' ', ' slid ', 1) if len(slid) == 1 else 'slid: ' + words}"
                f" (limit {th.max_slip_mm_per_step:g} mm per step)", 2)
        named.update((LEG_LABELS.index(leg), st["start"], st["end"]) for leg, _ in slid)
        hot = [(leg, u) for leg, u in st["friction_use"].items() if u > th.max_friction_use]
        if hot:
            first = min(int(np.flatnonzero(use[ticks, LEG_LABELS.index(leg)] > th.max_friction_use)[0])
                        for leg, _ in hot)
            words = ", ".join(f"{leg} {_pct(u)}" for leg, u in hot)
            add(st["start"] + first, "friction", f"friction cone use {words} "
                f"(limit {100 * th.max_friction_use:g}%)", 3)
    for p in a["slip"].phases:
        if p.slip_mm <= th.max_slip_mm_per_stance_phase:
            continue
        if any(f == p.foot and s0 <= p.end and e0 >= p.start for f, s0, e0 in named):
            continue  # the step's sentence already says this foot slid
        k = p.start + int(np.argmax(inc[p.start:p.end + 1, p.foot]))
        add(k, "stance_slip",
            f"{LEG_LABELS[p.foot]} slid {_mm(p.slip_mm)} mm over its stance phase (t = {t[p.start]:.2f}-"
            f"{t[p.end]:.2f} s; limit {th.max_slip_mm_per_stance_phase:g} mm), {_mm(inc[k, p.foot])} mm of it in "
            f"this tick and {_mm(_handover_slip_mm(p, a))} mm in all where a leg landed or lifted", 2)
    names = list(log.meta.get("link_names") or [])
    for iv in tipping.body_contact_intervals(a["body_contact"], dt):
        links = tipping.links_in_contact(log.body_contact_links, names, iv.start, iv.end)
        what = ", ".join(links) if links else "a body link"
        add(iv.start, "body_contact", f"body on the floor ({what}) for {iv.duration_s:.2f} s", 4)
    for e in _self_contact_events(log, dt):
        add(e["tick"], "self_contact", e["text"], 4)
        ev[-1].update(links=e["links"], depth_mm=e["depth_mm"])
    for iv in tipping.intervals(a["tilt"] > th.max_tilt_deg, a["tilt"], dt, "max"):
        k = iv.worst_tick
        axis = "roll" if abs(a["roll"][k]) >= abs(a["pitch"][k]) else "pitch"
        add(iv.start, "tilt", f"body tilted {_deg(iv.worst)} deg in {axis} for {iv.duration_s:.2f} s "
            f"(limit {th.max_tilt_deg:g} deg)", 5)
    if fall is not None:
        add(fall, "fall", f"the robot fell (body {_mm(a['base_z'][fall])} mm above the floor, "
            f"tilt {_deg(a['tilt'][fall])} deg)", 6)
    ev.sort(key=lambda e: (e["tick"], e["_o"]))
    for e in ev:
        del e["_o"]
    return ev


def _self_contacts(log):
    """(P,) pair names "a/b", (N, P) bool contact and (N, P) depth mm of a log that simulated
    link-link contact; None for a log without (made without it, or before it existed)."""
    if not log.meta.get("self_collision") or "self_contact" not in log.arrays:
        return None
    pairs = [f"{a}/{b}" for a, b in log.meta.get("self_contact_pairs") or []]
    hit = np.asarray(log.self_contact, dtype=bool)
    depth = np.where(hit, np.asarray(log.self_contact_depth_mm, dtype=float), 0.0)
    if hit.ndim != 2 or hit.shape[1] != len(pairs) or depth.shape != hit.shape:
        raise ValueError(f"episode log self_contact has shape {hit.shape}, its meta names {len(pairs)} link pairs")
    return pairs, hit, depth


def _self_contact_events(log, dt: float) -> list[dict]:
    """One event per run of ticks in which a pair of links touched: its first tick, the pair, the
    deepest penetration (mm) in the run."""
    sc = _self_contacts(log)
    if sc is None:
        return []
    pairs, hit, depth = sc
    out = []
    for p in np.flatnonzero(hit.any(axis=0)):
        a, b = pairs[p].split("/")
        for iv in tipping.intervals(hit[:, p], depth[:, p], dt, "max"):
            d = _r(iv.worst, _MM)
            out.append(dict(tick=iv.start, links=[a, b], depth_mm=d,
                            text=f"{a} touched {b} for {iv.duration_s:.2f} s, up to {_num(d, _MM)} mm deep "
                                 f"(at t = {float(log.t_s[iv.worst_tick]):.2f} s)"))
    return out


def _self_contact_summary(log) -> dict:
    """Summary fields of link-link contact; {} for a log without it, so its summary reads as before."""
    sc = _self_contacts(log)
    if sc is None:
        return {}
    pairs, hit, depth = sc
    touched = hit.any(axis=0)
    return {"self_collision_ticks": int(hit.any(axis=1).sum()),
            "self_collision_max_depth_mm": _r(depth.max() if depth.size else 0.0, _MM),
            "self_collision_pairs": [pairs[p] for p in np.flatnonzero(touched)]}


def _failures(s: dict, th: Thresholds, goal: dict, gait: str) -> list[str]:
    f = []
    m = s["min_stability_margin_mm"]
    if m is None or m < th.min_stability_margin_mm:
        f.append(f"stability margin fell to {'none (no support)' if m is None else f'{_mm(m)} mm'}, "
                 f"below {th.min_stability_margin_mm:g} mm (min_stability_margin_mm)")
    if s["max_slip_mm_per_step"] > th.max_slip_mm_per_step:
        f.append(f"a stance foot slid {_mm(s['max_slip_mm_per_step'])} mm in one step, more than "
                 f"{th.max_slip_mm_per_step:g} mm (max_slip_mm_per_step)")
    if s["max_slip_mm_per_stance_phase"] > th.max_slip_mm_per_stance_phase:
        f.append(f"a foot slid {_mm(s['max_slip_mm_per_stance_phase'])} mm in one stance phase, more than "
                 f"{th.max_slip_mm_per_stance_phase:g} mm (max_slip_mm_per_stance_phase)")
    if s["total_slip_mm"] > th.max_total_slip_mm:
        f.append(f"the feet slid {_mm(s['total_slip_mm'])} mm in total, more than {th.max_total_slip_mm:g} mm "
                 "(max_total_slip_mm)")
    if s["max_friction_use"] > th.max_friction_use:
        f.append(f"a stance foot used {_pct(s['max_friction_use'])} of the friction cone, more than "
                 f"{100 * th.max_friction_use:g}% (max_friction_use)")
    if s["belly_contact"] and not th.allow_body_contact:
        f.append("the body touched the floor (allow_body_contact is false)")
    if s.get("self_collision_ticks") and not th.allow_self_collision:
        f.append(f"links touched each other ({', '.join(s['self_collision_pairs'])}) for {s['self_collision_ticks']} "
                 f"ticks, up to {_mm(s['self_collision_max_depth_mm'])} mm deep (allow_self_collision is false)")
    if s["fell"]:
        f.append(f"the robot fell at t = {s['fall_t_s']:.2f} s (fall_height_mm / fall_tilt_deg)")
    elif s["max_tilt_deg"] > th.max_tilt_deg:
        f.append(f"the body tilted {_deg(s['max_tilt_deg'])} deg, more than {th.max_tilt_deg:g} deg (max_tilt_deg)")
    if abs(goal["yaw_error_deg"]) > th.max_yaw_error_deg:  # decided unrounded, printed as report.json holds it
        what = "turned" if gait != "straight" else "yawed"
        f.append(f"the body {what} {'+' if s['yaw_error_deg'] > 0 else ''}{_deg(s['yaw_error_deg'])} deg off target, more than "
                 f"{th.max_yaw_error_deg:g} deg (max_yaw_error_deg)")
    if goal["position_error_mm"] > th.max_position_error_mm:
        what = "ended" if gait == "straight" else "drifted"
        f.append(f"the body {what} {_mm(s['position_error_mm'])} mm from its target, more than "
                 f"{th.max_position_error_mm:g} mm (max_position_error_mm)")
    if s.get("unreachable_ticks"):
        f.append(f"the plan put a foot out of reach for {s['unreachable_ticks']} ticks, where the controller "
                 "held its last reachable command: this is not the gait as planned (unreachable_ticks)")
    return f


def build_report(log, thresholds: Thresholds | None = None) -> dict:
    """The content of report.json for an :class:`~quadsim.sim.log.EpisodeLog`; see the module
    docstring for units and frames. Deterministic: identical logs give identical dicts."""
    th = thresholds or Thresholds()
    a = _analyse(log, th)
    t, dt = a["t"], a["dt"]
    goal = _goal(log, a)
    steps = _steps(a, th)
    fall = tipping.fall_tick(log.base_pos_m, a["rpy"], th.fall_height_mm, th.fall_tilt_deg)
    if fall is not None and fall < a["first"]:
        after = np.flatnonzero(np.arange(a["n"]) >= a["first"])
        fall = tipping.fall_tick(np.asarray(log.base_pos_m)[after], a["rpy"][after], th.fall_height_mm,
                                 th.fall_tilt_deg)
        fall = None if fall is None else int(after[fall])
    events = _events(log, a, steps, th, fall)
    inc = a["slip"].increments_mm
    first_step = steps[0]["start"] if steps else a["n"]
    step_slips = [v for st in steps for v in st["slip_mm"].values()]
    lifts = [st["margin_at_lift_mm"] for st in steps if st["margin_at_lift_mm"] is not None]
    gait = str(log.meta.get("gait", ""))
    active = a["active"]
    summary = {
        "min_stability_margin_mm": _r(_nanmin(a["margin"]), _MM),
        "min_margin_at_lift_mm": _r(min(lifts), _MM) if lifts else None,
        "min_nesm_mm": _r(_nanmin(a["nesm"]), _MM),
        "com_outside_support_s": _r(np.sum(~(a["margin"] >= 0) & active) * dt, _S),
        "total_slip_mm": _r(inc.sum(), _MM),
        "slip_per_foot_mm": {LEG_LABELS[f]: _r(inc[:, f].sum(), _MM) for f in range(4)},
        "max_slip_mm_per_step": _r(max(step_slips) if step_slips else 0.0, _MM),
        "max_slip_mm_per_stance_phase": _r(max((p.slip_mm for p in a["slip"].phases), default=0.0), _MM),
        "max_friction_use": _r(a["slip"].friction_use.max(), _RATIO),
        "belly_contact": bool(a["body_contact"].any()),
        "body_contact_s": _r(a["body_contact"].sum() * dt, _S),
        "max_tilt_deg": _r(a["tilt"].max(), _DEG),
        "min_body_height_mm": _r(np.min(np.where(active, a["base_z"], np.inf)) if active.any() else None, _MM),
        "fell": fall is not None,
        "fall_t_s": _r(t[fall], _S) if fall is not None else None,
        "commanded": _r(goal["commanded"], _MM),
        "achieved": _r(goal["achieved"], _MM),
        "goal_unit": goal["unit"],
        "yaw_error_deg": _r(goal["yaw_error_deg"], _DEG),
        "position_error_mm": _r(goal["position_error_mm"], _MM),
        "duration_s": _r(t[-1] - t[0] + dt, _S),
        "steps": len(steps),
        "standing_friction_use": _r(a["slip"].friction_use[a["first"]:first_step].max(), _RATIO)
        if first_step > a["first"] else None,
        "standing_outward_push_n": _r(_outward_push(log, a, first_step), _RATIO),
        "stance_radius_start_mm": _r(_stance_radius(a, goal["k0"]), _MM),
        "stance_radius_end_mm": _r(_stance_radius(a, a["n"] - 1), _MM),
    }
    summary["tipped"] = bool(summary["fell"] or summary["max_tilt_deg"] > th.max_tilt_deg)
    summary.update(_self_contact_summary(log))
    unreachable = int(log.meta.get("unreachable_ticks") or 0)
    if unreachable:
        # Only when there are any, so every reachable episode's summary stays as it was.
        summary["unreachable_ticks"] = unreachable
    failures = _failures(summary, th, goal, gait)
    summary["failures"] = failures
    summary["verdict"] = "fail" if failures else "pass"
    meta = log.meta
    report = {
        "generator": GENERATOR,
        "schema_version": SCHEMA_VERSION,
        "gait": gait,
        "variant": meta.get("variant"),
        "amount": _jsonable(meta.get("amount")),
        "params": _jsonable(meta.get("params") or {}),
        "friction": _jsonable(meta.get("friction")),
        "controller": meta.get("controller"),
        "seed": _jsonable(meta.get("seed")),
        "physics_hz": _jsonable(meta.get("physics_hz")),
        # Named only when not pybullet, so the reports made before there was a choice stay as they are.
        **({"engine": meta["engine"]} if meta.get("engine", "pybullet") != "pybullet" else {}),
        "contact_sampling": meta.get("contact_sampling", "instant"),
        "control_hz": _jsonable(meta.get("control_hz")),
        "scenario": _jsonable(meta.get("scenario")),
        "robot": {"file": str(meta.get("robot_file")), "total_mass_kg": _r(meta.get("total_mass_kg"), _KG)},
        "thresholds": _jsonable(th.as_dict()),
        "summary": summary,
        "margin_loss": _margin_loss(a, th),
        "steps": [_step_json(st, t) for st in steps],
        "stance_phases": [_phase_json(p, t, a) for p in a["slip"].phases],
        "events": events,
        "samples": _samples_json(a),
    }
    return report


def _margin_loss(a, th: Thresholds) -> dict:
    """Where the measured margin is under the bar, in ticks: with a leg up by plan (``leg_up``), on
    a tripod while all four feet are planned down (``rocking``: unequal legs, the fourth foot off the
    floor), or on four feet. No support counts as under the bar. Times in s, margins in mm."""
    active, margin = a["active"], a["margin"]
    low = active & ~(margin >= th.min_stability_margin_mm)
    leg_up = active & ~a["four_planned"]
    rocking = a["rocking"]

    def worst(mask):
        return _r(_nanmin(margin[mask]), _MM) if mask.any() else None

    low_rocking = low & rocking
    return {
        "bar_mm": _r(th.min_stability_margin_mm, _MM),
        "ticks_below_bar": {"leg_up": int(np.sum(low & leg_up)), "rocking": int(np.sum(low_rocking)),
                            "four_feet": int(np.sum(low & a["four_planned"] & ~rocking))},
        # Where the rocking ticks under the bar are: standing still (no step), and in which steps.
        "rocking_below_bar_standing": int(np.sum(low_rocking & (a["step_index"] < 0))),
        "rocking_below_bar_steps": sorted({int(k) for k in a["step_index"][low_rocking] if k >= 0}),
        "four_feet_planned_s": _r(a["four_planned"].sum() * a["dt"], _S),
        "rocking_s": _r(rocking.sum() * a["dt"], _S),
        "min_margin_leg_up_mm": worst(leg_up),
        "min_margin_rocking_mm": worst(rocking),
    }


def _step_json(st, t) -> dict:
    return {
        "index": st["index"],
        "moving": st["moving"],
        "start_t_s": _r(t[st["start"]], _S),
        "end_t_s": _r(t[st["end"]], _S),
        "lift_t_s": _r(t[st["lift"]], _S) if st["lift"] is not None else None,
        "stance_feet": st["stance_feet"],
        "min_margin_mm": _r(st["min_margin_mm"], _MM),
        "min_planned_margin_mm": _r(st["min_planned_margin_mm"], _MM),
        "margin_at_lift_mm": _r(st["margin_at_lift_mm"], _MM),
        "lift_support_xy_mm": _rl(st["lift_support"], _MM) if st["lift_support"] is not None else None,
        "lift_com_xy_mm": _rl(st["lift_com"], _MM) if st["lift_com"] is not None else None,
        "measured_margin_at_lift_mm": _r(st["measured_margin_at_lift_mm"], _MM),
        "com_outside_s": _r(st["com_outside_s"], _S),
        "slip_mm": {k: _r(v, _MM) for k, v in st["slip_mm"].items()},
        "max_friction_use": _r(max(st["friction_use"].values()) if st["friction_use"] else 0.0, _RATIO),
        "body_contact": st["body_contact"],
        "max_tilt_deg": _r(st["max_tilt_deg"], _DEG),
    }


def _handover_slip_mm(p, a) -> float:
    """Slip (mm) of stance phase ``p`` in handover ticks (see HANDOVER_TICKS_BEFORE)."""
    ticks = slice(p.start, p.end + 1)
    return float(np.sum(a["slip"].increments_mm[ticks, p.foot][a["handover"][ticks]]))


def _phase_json(p, t, a) -> dict:
    return {
        "foot": LEG_LABELS[p.foot], "start_t_s": _r(t[p.start], _S), "end_t_s": _r(t[p.end], _S),
        "slip_mm": _r(p.slip_mm, _MM), "slip_at_handover_mm": _r(_handover_slip_mm(p, a), _MM),
        "drift_mm": _r(p.drift_mm, _MM), "max_drift_mm": _r(p.max_drift_mm, _MM),
        "max_friction_use": _r(p.max_friction_use, _RATIO),
    }


def _samples_json(a) -> dict:
    return {
        "t": _rl(a["t"], _S),
        "com_xy_mm": _rl(a["com_xy"], _MM),
        "com_height_mm": _rl(a["com_z"], _MM),
        "support_xy_mm": [_rl(unpad(v, c), _MM) for v, c in zip(a["verts"], a["counts"])],
        "margin_mm": _rl(a["margin"], _MM),
        "planned_margin_mm": _rl(a["planned_margin"], _MM),
        "nesm_mm": _rl(a["nesm"], _MM),
        "moving": [int(m) for m in a["moving"]],
        "step": [int(s) for s in a["step_index"]],
        "slip_cumulative_mm": _rl(a["slip"].cumulative_mm, _MM),
        "friction_use": _rl(a["slip"].friction_use, _RATIO),
        "roll_deg": _rl(a["roll"], _DEG),
        "pitch_deg": _rl(a["pitch"], _DEG),
        "body_height_mm": _rl(a["base_z"], _MM),
        "body_contact": [bool(b) for b in a["body_contact"]],
    }


# ---------------------------------------------------------------------------------------------
# JSON


def dumps_stable(obj, _indent: int = 0) -> str:
    """Deterministic JSON: sorted keys, 1-space indent, lists of scalars (and short lists of lists)
    on one line. NaN is not allowed (the report uses null)."""
    pad = " " * (_indent + 1)
    if isinstance(obj, dict):
        if not obj:
            return "{}"
        items = [f"{pad}{json.dumps(str(k))}: {dumps_stable(obj[k], _indent + 1)}" for k in sorted(obj)]
        return "{\n" + ",\n".join(items) + "\n" + " " * _indent + "}"
    if isinstance(obj, (list, tuple)):
        if not any(isinstance(x, (dict, list, tuple)) for x in obj):
            return json.dumps(list(obj), allow_nan=False, separators=(", ", ": "))
        inline = json.dumps(list(obj), allow_nan=False, separators=(", ", ": "))
        if len(inline) <= 100 and not any(isinstance(x, dict) for x in obj):
            return inline
        return "[\n" + ",\n".join(pad + dumps_stable(x, _indent + 1) for x in obj) + "\n" + " " * _indent + "]"
    return json.dumps(obj, allow_nan=False)


def report_json(report: dict) -> str:
    """report.json text (ends with a newline)."""
    return dumps_stable(report) + "\n"


# ---------------------------------------------------------------------------------------------
# Markdown


def _fmt(x, nd=_MM, unit=""):
    """A report.json value in the text, with the decimals it was rounded to (mm and deg: 2)."""
    return "-" if x is None else f"{x:.{nd}f}{unit}"


def _explanations(report) -> list[str]:
    """Why it failed, in words a robot builder can act on (rules over the summary and steps)."""
    s, th = report["summary"], report["thresholds"]
    out = []
    leg_steps = [st for st in report["steps"] if st["moving"] != "body"]
    low = [st for st in leg_steps if st["margin_at_lift_mm"] is not None
           and st["margin_at_lift_mm"] < th["min_stability_margin_mm"]]
    on_edge = [st for st in low if abs(st["margin_at_lift_mm"]) <= ON_EDGE_MM]
    off = [st for st in low if abs(st["margin_at_lift_mm"]) > ON_EDGE_MM]
    if on_edge:
        legs = ", ".join(f"step {st['index']} {st['moving']} {_fmt(st['margin_at_lift_mm'])} mm" for st in on_edge)
        out.append(
            f"**Legs lift with the CoM on the edge of the support triangle** ({legs}). With the feet on a "
            "square around the body centre, lifting one leg leaves a triangle whose long edge is the square's "
            "diagonal, and that diagonal passes through the body centre: the margin is zero, so any sag or "
            "lean tips the body towards the lifted leg. A creep gait shifts the body away from the leg (into "
            "the triangle of the other three, body_shift_mm) before lifting it.")
    if off:
        legs = ", ".join(f"step {st['index']} {st['moving']} {_fmt(st['margin_at_lift_mm'])} mm" for st in off)
        out.append(
            f"**Legs lift with too little margin** ({legs}; limit {th['min_stability_margin_mm']:g} mm). "
            "The previous steps left the CoM near or beyond the edge of the triangle the other three feet "
            "make; shift the body into that triangle before the lift, or place the feet so it is larger.")
    if s["com_outside_support_s"] and s["com_outside_support_s"] > 0:
        out.append(
            f"**CoM outside the support polygon for {s['com_outside_support_s']:.2f} s.** While it is outside, "
            "only the lifted leg's servo (or the belly) can stop the body rotating onto that leg; on the real "
            "robot this looks like leaning onto the moving leg.")
    loss = report.get("margin_loss")
    if loss and loss["ticks_below_bar"]["rocking"] > 0:
        where = []
        if loss["rocking_below_bar_standing"]:
            where.append(f"{loss['rocking_below_bar_standing']} standing still before or after the command")
        steps = loss["rocking_below_bar_steps"]
        if steps:
            shown = ", ".join(str(k) for k in steps[:8]) + (f" and {len(steps) - 8} more" if len(steps) > 8 else "")
            where.append(f"{'the rest ' if where else ''}in step{'s' if len(steps) > 1 else ''} {shown}")
        out.append(
            f"**The robot rocks on three of its four feet.** For {loss['rocking_s']:.2f} s of the "
            f"{loss['four_feet_planned_s']:.2f} s with all four feet planned down, one of them was off the floor "
            f"(more than {th['contact_gap_mm']:g} mm above where it touches), so the robot stood on a tripod: "
            f"{loss['ticks_below_bar']['rocking']} ticks under the {th['min_stability_margin_mm']:g} mm bar "
            f"({'; '.join(where)}), down to {_fmt(loss['min_margin_rocking_mm'])} mm (with a leg up by plan: "
            f"{loss['ticks_below_bar']['leg_up']} ticks, down to {_fmt(loss['min_margin_leg_up_mm'])} mm). Legs "
            "of unequal length do this (servo assembly errors, or sag). The tripod's inner edge is a diagonal "
            "of the four feet, so the margin is the CoM's distance to that diagonal: a square stance (the "
            "thesis' home) puts the CoM on both diagonals, and a body move that carries it across one passes "
            "over it. Keep the CoM the bar's distance off both diagonals whenever four feet are down (the "
            "rotation wave's stagger does, between its first and last cycle), or make the legs equal "
            "(calibrated servo offsets).")
    phase_over = s["max_slip_mm_per_stance_phase"] > th["max_slip_mm_per_stance_phase"]
    if (s["max_slip_mm_per_step"] > th["max_slip_mm_per_step"] or s["total_slip_mm"] > th["max_total_slip_mm"]
            or phase_over):
        worst = max(((v, st["index"], leg) for st in report["steps"] for leg, v in st["slip_mm"].items()),
                    default=None)
        text = (f"**Feet slide**: {_fmt(s['total_slip_mm'])} mm in total"
                + (f", worst {worst[2]} {_fmt(worst[0])} mm in step {worst[1]}" if worst else "")
                + f"; friction use up to {_pct(s['max_friction_use'])} of mu = {report['friction']}. "
                "A foot slides when its horizontal force reaches mu times its normal force.")
        if phase_over and report["stance_phases"]:
            ph = max(report["stance_phases"], key=lambda p: p["slip_mm"])
            share = ph["slip_at_handover_mm"]
            text += (f" The worst stance phase: {ph['foot']} slid {_fmt(ph['slip_mm'])} mm from t = {ph['start_t_s']:.2f} "
                     f"to {ph['end_t_s']:.2f} s (limit {th['max_slip_mm_per_stance_phase']:g} mm), {_fmt(share)} mm of "
                     "it in the ticks where a leg landed or lifted")
            if share >= 0.5 * ph["slip_mm"]:
                text += (": the load moving between the legs. Each loaded leg gives sideways, the floor holds "
                         "that as sideways force, and a foot lets it go when its load changes.")
            else:
                text += "."
        if s["standing_friction_use"] is not None and s["standing_friction_use"] > th["max_friction_use"]:
            text += (f" Even standing before the command the feet used {_pct(s['standing_friction_use'])} "
                     "of their friction cone")
            push = s["standing_outward_push_n"]
            if push is not None and push > 0:
                text += (f": the splayed legs push outwards against the floor ({_num(push, _RATIO)} N per foot), so the "
                         "extra horizontal force of a step or a body move makes them slide.")
            else:
                text += "."
        r0, r1 = s["stance_radius_start_mm"], s["stance_radius_end_mm"]
        if r0 is not None and r1 is not None and abs(r1 - r0) >= 1.0:
            text += (f" The feet ended {_fmt(abs(r1 - r0))} mm {'further from' if r1 > r0 else 'closer to'} the "
                     f"body centre on average ({_fmt(r0)} -> {_fmt(r1)} mm).")
        out.append(text)
    elif s["max_friction_use"] > th["max_friction_use"]:
        out.append(
            f"**Close to sliding**: a foot used {_pct(s['max_friction_use'])} of its friction cone "
            f"(mu = {report['friction']}); a slightly slipperier floor will make it slide.")
    if s["belly_contact"]:
        touched = [f"{st['index']} ({st['moving']})" for st in report["steps"] if st["body_contact"]]
        out.append(
            f"**The belly touched the floor** for {s['body_contact_s']:.2f} s (lowest body origin "
            f"{_fmt(s['min_body_height_mm'])} mm above the floor; the lower plate hangs about 20 mm below it). "
            + (f"It happened in step(s) {', '.join(touched)}. " if touched else "")
            + "Either the body sank (servos sagging under load) or it tipped onto a lifted leg; a higher "
            "belly_y_mm or keeping the CoM inside the triangle prevents it.")
    if s["tipped"]:
        out.append(f"**The body tilted {_fmt(s['max_tilt_deg'])} deg** (limit {th['max_tilt_deg']:g} deg)"
                   + (", and fell." if s["fell"] else "."))
    if abs(s["yaw_error_deg"] or 0.0) > th["max_yaw_error_deg"] or (s["position_error_mm"] or 0.0) > th["max_position_error_mm"]:
        unit = s["goal_unit"]
        out.append(
            f"**Goal missed**: commanded {s['commanded']:g} {unit}, achieved {_fmt(s['achieved'])} {unit} "
            f"(yaw error {_fmt(s['yaw_error_deg'])} deg, position error {_fmt(s['position_error_mm'])} mm). "
            "Slipping feet and a tipping body both eat into the motion the legs make.")
    if not out:
        out.append("All thresholds were met: the CoM stayed inside the support polygon with at least "
                   f"{_fmt(s['min_stability_margin_mm'])} mm to spare and the feet held.")
    return out


def _scenario_line(scenario) -> str:
    """' Scenario K of the draw: ...' for a report of one compare scenario, else ''."""
    if not scenario or "index" not in scenario:
        return ""
    from quadsim.model.scenarios import describe

    return f" Scenario {scenario['index']} of the seed's draw: {describe(scenario)}."


def report_markdown(report: dict) -> str:
    """report.md text: banner, verdict, step table, events, explanations, plots."""
    s = report["summary"]
    unit = s["goal_unit"]
    lines = [
        f"<!-- DO NOT EDIT: generated by `{GENERATOR}` from a simulated episode; "
        "rerun the command to regenerate. -->",
        "",
        f"# {report['gait']} ({report['variant']}): **{s['verdict'].upper()}**",
        "",
    ]
    if s["failures"]:
        lines += ["Failed because:", ""] + [f"- {f}" for f in s["failures"]] + [""]
    else:
        lines += ["Every threshold was met.", ""]
    lines += [
        f"Commanded {s['commanded']:g} {unit}, achieved {_fmt(s['achieved'])} {unit}. "
        f"Robot {_num(report['robot']['total_mass_kg'] * 1000, _KG - 3)} g, floor friction mu = {report['friction']}, "
        f"controller {report['controller']}, seed {report['seed']}"
        + (f", engine {report['engine']}." if report.get("engine") else ".")
        + _scenario_line(report.get("scenario")),
        "",
        "| quantity | value | limit |",
        "|---|---|---|",
        f"| min stability margin | {_fmt(s['min_stability_margin_mm'])} mm | >= {report['thresholds']['min_stability_margin_mm']:g} mm |",
        f"| min margin at a leg lift | {_fmt(s['min_margin_at_lift_mm'])} mm | |",
        f"| min energy margin (NESM) | {_fmt(s['min_nesm_mm'])} mm | |",
        f"| CoM outside support | {s['com_outside_support_s']:.2f} s | |",
        f"| total slip | {_fmt(s['total_slip_mm'])} mm | <= {report['thresholds']['max_total_slip_mm']:g} mm |",
        f"| max slip in one step | {_fmt(s['max_slip_mm_per_step'])} mm | <= {report['thresholds']['max_slip_mm_per_step']:g} mm |",
        f"| max slip in one stance phase | {_fmt(s['max_slip_mm_per_stance_phase'])} mm | "
        f"<= {report['thresholds']['max_slip_mm_per_stance_phase']:g} mm |",
        f"| max friction use | {_pct(s['max_friction_use'])} | <= {100 * report['thresholds']['max_friction_use']:g}% |",
        f"| belly contact | {'yes' if s['belly_contact'] else 'no'} ({s['body_contact_s']:.2f} s) | "
        f"{'allowed' if report['thresholds']['allow_body_contact'] else 'none'} |",
        *([f"| link-link contact | {'yes' if s['self_collision_ticks'] else 'no'} ({s['self_collision_ticks']} ticks, "
           f"max {_fmt(s['self_collision_max_depth_mm'])} mm) | "
           f"{'allowed' if report['thresholds'].get('allow_self_collision') else 'none'} |"]
          if "self_collision_ticks" in s else []),
        f"| max tilt | {_fmt(s['max_tilt_deg'])} deg | <= {report['thresholds']['max_tilt_deg']:g} deg |",
        f"| fell | {'yes, t = %.2f s' % s['fall_t_s'] if s['fell'] else 'no'} | no |",
        f"| yaw error | {_fmt(s['yaw_error_deg'])} deg | <= {report['thresholds']['max_yaw_error_deg']:g} deg |",
        f"| position error | {_fmt(s['position_error_mm'])} mm | <= {report['thresholds']['max_position_error_mm']:g} mm |",
        "",
        "## Steps",
        "",
        "Margins in mm (positive: CoM inside). *At lift*: the CoM against the planned stance feet when the "
        "moving foot leaves the floor. Slip in mm per stance foot during the step.",
        "",
        "| step | moving | t (s) | margin at lift | min margin | CoM outside (s) | slip RF | slip RB | slip LF | slip LB | friction use | body contact |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for st in report["steps"]:
        sl = [(_fmt(st["slip_mm"][leg]) if leg in st["slip_mm"] else "") for leg in LEG_LABELS]
        lines.append(
            f"| {st['index']} | {st['moving']} | {st['start_t_s']:.2f}-{st['end_t_s']:.2f} | "
            f"{_fmt(st['margin_at_lift_mm'])} | {_fmt(st['min_margin_mm'])} | {st['com_outside_s']:.2f} | "
            + " | ".join(sl) + f" | {_pct(st['max_friction_use'])} | {'yes' if st['body_contact'] else ''} |")
    lines += ["", "## Events", ""]
    events = report["events"]
    if not events:
        lines.append("None.")
    for e in events[:MAX_EVENTS_IN_MARKDOWN]:
        lines.append(f"- {e['text']}")
    if len(events) > MAX_EVENTS_IN_MARKDOWN:
        lines.append(f"- ... and {len(events) - MAX_EVENTS_IN_MARKDOWN} more in report.json")
    lines += ["", "## Why", ""]
    for para in _explanations(report):
        lines += [para, ""]
    lines += ["## Plots", ""]
    for name, title in zip(PLOT_FILES, ("Top view", "Stability margin", "Slip", "Attitude")):
        lines.append(f"![{title}]({name})")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------
# plots


def render_plots(report: dict, log=None) -> dict[str, bytes]:
    """PNG bytes per file name. Deterministic: Agg canvas, fixed size and dpi, no metadata."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib import cm, colormaps, colors

    sm = report["samples"]
    t = np.asarray(sm["t"], dtype=float)
    margin = np.array([np.nan if m is None else m for m in sm["margin_mm"]], dtype=float)
    planned = np.array([np.nan if m is None else m for m in sm["planned_margin_mm"]], dtype=float)
    th = report["thresholds"]
    out = {}

    def png(fig) -> bytes:
        FigureCanvasAgg(fig)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
        return buf.getvalue()

    leg_colours = {"RF": "tab:red", "RB": "tab:orange", "LF": "tab:blue", "LB": "tab:cyan", "body": "0.8"}

    # top view
    fig = Figure(figsize=(7, 7))
    fig.subplots_adjust(bottom=0.16)
    ax = fig.add_subplot(1, 1, 1)
    lifts = [st for st in report["steps"] if st["margin_at_lift_mm"] is not None]
    lim = max([5.0] + [abs(st["margin_at_lift_mm"]) for st in lifts])
    norm = colors.TwoSlopeNorm(vcenter=0.0, vmin=-lim, vmax=lim)
    cmap = colormaps["RdYlGn"]
    com = np.asarray(sm["com_xy_mm"], dtype=float)
    # The lift points sit within a few mm of each other, so the labels go round them on a ring with a
    # leader line each, at most MAX_LIFT_LABELS of them (every k-th lift) so that none overlap.
    every = max(1, math.ceil(len(lifts) / MAX_LIFT_LABELS))
    labelled = lifts[::every]
    for st in lifts:
        poly = np.asarray(st["lift_support_xy_mm"], dtype=float).reshape(-1, 2)
        c = cmap(norm(st["margin_at_lift_mm"]))
        if len(poly) >= 3:
            ax.fill(poly[:, 0], poly[:, 1], facecolor=c, alpha=0.25, edgecolor=c, linewidth=1.0)
        elif len(poly) == 2:
            ax.plot(poly[:, 0], poly[:, 1], color=c, linewidth=2)
        p = st["lift_com_xy_mm"]
        ax.plot(p[0], p[1], "o", color=c, markeredgecolor="k", markersize=5)
    for i, st in enumerate(labelled):
        ang = 2.0 * math.pi * i / len(labelled) + math.pi / 2.0
        ax.annotate(f"{st['index']} {st['moving']}", st["lift_com_xy_mm"], textcoords="offset points",
                    xytext=(LIFT_LABEL_RING_PT * math.cos(ang), LIFT_LABEL_RING_PT * math.sin(ang)),
                    ha="center", va="center", fontsize=7,
                    bbox=dict(boxstyle="round,pad=0.15", facecolor="white", edgecolor="0.6", linewidth=0.4),
                    arrowprops=dict(arrowstyle="-", color="0.4", linewidth=0.4))
    if log is not None:
        # At the report's 0.01 mm, as every other plotted figure: the raw contact points carry the
        # last-bit noise of the processor's BLAS kernels, which would move the axes by a pixel.
        pts = np.round(ground_xy_mm(log.foot_contact_point_m), 2)
        cont = np.asarray(log.foot_contact, dtype=bool)
        for f, leg in enumerate(LEG_LABELS):
            ax.plot(pts[cont[:, f], f, 0], pts[cont[:, f], f, 1], ".", markersize=1.5,
                    color=leg_colours[leg], label=f"{leg} contact")
    ax.plot(com[:, 0], com[:, 1], "-", color="k", linewidth=1, label="CoM path")
    sc = cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sc, ax=ax, label="margin at the lift, planned stance feet (mm)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (mm, forward at the start)")
    ax.set_ylabel("y (mm, left)")
    ax.set_title("Top view: CoM path; support triangle and CoM at each leg lift"
                 + (f" (one in {every} labelled)" if every > 1 else ""), fontsize=10)
    # Below the axes, so it covers no foot trail.
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.11), ncol=5, fontsize=7, markerscale=4)
    ax.grid(True, linewidth=0.3)
    out["top_view.png"] = png(fig)

    def shade(ax):
        seen = set()
        for st in report["steps"]:
            if st["moving"] == "body":
                continue
            lab = f"{st['moving']} steps" if st["moving"] not in seen else None
            seen.add(st["moving"])
            ax.axvspan(st["start_t_s"], st["end_t_s"], color=leg_colours[st["moving"]], alpha=0.15,
                       linewidth=0, label=lab)

    # margin over time
    fig = Figure(figsize=(9, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    shade(ax)
    ax.plot(t, margin, color="k", linewidth=1.2, label="static margin (feet in contact)")
    ax.plot(t, planned, color="tab:purple", linewidth=0.9, linestyle="--", label="margin of planned stance")
    ax.axhline(0.0, color="tab:red", linewidth=0.8)
    ax.axhline(th["min_stability_margin_mm"], color="tab:green", linewidth=0.8, linestyle=":",
               label="pass threshold")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("margin (mm)")
    ax.set_title("Static stability margin")
    # Outside the axes, right: inside, every corner holds data on some episode.
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    fig.subplots_adjust(right=0.78)
    ax.grid(True, linewidth=0.3)
    out["margin.png"] = png(fig)

    # slip per foot
    fig = Figure(figsize=(9, 6))
    ax1 = fig.add_subplot(2, 1, 1)
    ax2 = fig.add_subplot(2, 1, 2, sharex=ax1)
    cum = np.asarray(sm["slip_cumulative_mm"], dtype=float).reshape(-1, 4)
    use = np.asarray(sm["friction_use"], dtype=float).reshape(-1, 4)
    shade(ax1)
    for f, leg in enumerate(LEG_LABELS):
        ax1.plot(t, cum[:, f], color=leg_colours[leg], linewidth=1.2, label=leg)
        ax2.plot(t, use[:, f], color=leg_colours[leg], linewidth=0.9, label=leg)
    ax1.set_ylabel("cumulative slip (mm)")
    ax1.set_title("Foot slip on the floor")
    ax1.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    fig.subplots_adjust(right=0.84)
    ax2.axhline(th["max_friction_use"], color="k", linestyle=":", linewidth=0.8, label="pass threshold")
    ax2.axhline(1.0, color="tab:red", linewidth=0.8)
    ax2.set_ylabel("friction use |Ft|/(mu Fn)")
    ax2.set_xlabel("t (s)")
    for a_ in (ax1, ax2):
        a_.grid(True, linewidth=0.3)
    out["slip.png"] = png(fig)

    # attitude
    fig = Figure(figsize=(9, 6))
    ax1 = fig.add_subplot(2, 1, 1)
    ax2 = fig.add_subplot(2, 1, 2, sharex=ax1)
    shade(ax1)
    ax1.plot(t, sm["roll_deg"], label="roll", color="tab:blue")
    ax1.plot(t, sm["pitch_deg"], label="pitch", color="tab:orange")
    for sgn in (1, -1):
        ax1.axhline(sgn * th["max_tilt_deg"], color="k", linestyle=":", linewidth=0.8)
    ax1.set_ylabel("angle (deg)")
    ax1.set_title("Body attitude and height")
    ax1.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    h = np.asarray(sm["body_height_mm"], dtype=float)
    ax2.plot(t, h, color="k", label="body origin height")
    bc = np.asarray(sm["body_contact"], dtype=bool)
    if bc.any():
        ax2.plot(t[bc], h[bc], "x", color="tab:red", markersize=4, label="body on the floor")
    ax2.set_ylabel("height above floor (mm)")
    ax2.set_xlabel("t (s)")
    ax2.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    fig.subplots_adjust(right=0.80)
    for a_ in (ax1, ax2):
        a_.grid(True, linewidth=0.3)
    out["attitude.png"] = png(fig)
    return out


def report_files(report: dict, log) -> dict:
    """File name -> bytes/str of everything a report folder holds (what write_report writes)."""
    files = {"report.json": report_json(report), "report.md": report_markdown(report)}
    files.update(render_plots(report, log))
    return files


def stale_report_files(report: dict, log, out_dir) -> list[Path]:
    """The files of ``out_dir`` that differ from (or are missing in) a fresh rendering of ``report``."""
    from quadsim.common.fileio import is_stale

    out = Path(out_dir)
    return [out / name for name, data in report_files(report, log).items() if is_stale(out / name, data)]


def write_report(report: dict, log, out_dir, save_log: bool = False) -> list[Path]:
    """Write report.json, report.md and the plots (and the episode log, episode.npz, with ``save_log``)
    as ``out_dir``'s whole contents, all at once (:func:`quadsim.common.fileio.write_folder_atomic`): killed at
    any moment, the folder holds the old report or the new one, never a mix. A folder holding other
    files is refused and left alone. Returns the paths written."""
    from quadsim.common.fileio import write_folder_atomic

    files = report_files(report, log)
    if save_log:
        files[LOG_FILE] = log.save
    return write_folder_atomic(out_dir, files, may_replace=_report_file)


LOG_FILE = "episode.npz"


def _report_file(name: str) -> bool:
    """A name a report folder may hold from an earlier report (what a new one replaces)."""
    return name in ("report.json", "report.md", LOG_FILE) or name.endswith(".png")


def check_report_folder(out_dir) -> None:
    """InputError (before any simulation) when ``out_dir`` holds anything a report would not replace."""
    from quadsim.common.fileio import check_replaceable_folder

    check_replaceable_folder(out_dir, _report_file)
