"""Firmware generators: the C parameter headers, the shared test vectors, and the servo mapping reference.

Everything here is pure text generation from the robot file (``urdf/robot.yaml``) and the gait parameter
file (``gaits/default.yaml``); ``quadsim firmware regen`` / ``quadsim firmware vectors`` write the results.
Output is deterministic: floats are rounded to float32 (what the firmware stores) and printed with 9
significant digits, which round-trips a float32 exactly.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from quadsim.model import kinematics, sag
from quadsim.common.errors import InputError
from quadsim.common.resources import REPO_ROOT, data_path
from quadsim.firmware.cformat import banner, f32
from quadsim.model.robot import DEFAULT_ROBOT_FILE, JOINT_NAMES, LEG_NAMES, Robot, load_robot

FIRMWARE_DIR = REPO_ROOT / "firmware"
ROBOT_HEADER = FIRMWARE_DIR / "include" / "robot_params.h"
WALK_HEADER = FIRMWARE_DIR / "include" / "walk_params.h"
PARAMS_INIT_HEADER = FIRMWARE_DIR / "include" / "ws_params_init.h"
KIN_VECTORS = FIRMWARE_DIR / "tests" / "vectors" / "kinematics_vectors.h"
PROTO_VECTORS = FIRMWARE_DIR / "tests" / "vectors" / "protocol_vectors.txt"
SAG_VECTORS = FIRMWARE_DIR / "tests" / "vectors" / "sag_vectors.h"
DEFAULT_GAIT_FILE = data_path("gaits/default.yaml")

# Servo limit tolerance of the firmware (rad), matches KIN_LIMIT_TOL_RAD in kinematics.h.
FW_LIMIT_TOL_RAD = 1e-6
# Vectors keep this far (rad) from a servo limit so float32 and float64 agree on the valid flags.
_VECTOR_LIMIT_MARGIN_RAD = 1e-3


def _init(values, fmt=f32) -> str:
    """A (nested) C initializer list."""
    if isinstance(values, (list, tuple, np.ndarray)):
        return "{" + ", ".join(_init(v, fmt) for v in values) + "}"
    return fmt(values)


def _guard(path: Path) -> str:
    return "QUADSIM_" + path.name.upper().replace(".", "_")


# --------------------------------------------------------------------------- robot_params.h

def render_robot_header(robot_file: str | Path = DEFAULT_ROBOT_FILE) -> str:
    """The text of ``firmware/include/robot_params.h`` (raises InputError on a bad robot file)."""
    robot = load_robot(robot_file)
    legs = [robot.leg(n) for n in LEG_NAMES]
    sv = robot.servo
    g = _guard(ROBOT_HEADER)
    out = [banner("quadsim firmware regen", [robot_file]), f"#ifndef {g}\n#define {g}\n\n"]
    d = []

    def define(name, value, why):
        d.append(f"/* {why} */\n#define {name} {value}\n")

    define("ROBOT_LEG_COUNT", "4", "legs in the order RF, RB, LF, LB")
    define("ROBOT_JOINTS_PER_LEG", "3", "coxa, femur, tibia")
    d.append("/* leg indices */\n" + "".join(f"#define ROBOT_LEG_{n.upper()} {i}\n" for i, n in enumerate(LEG_NAMES)))
    for n, l in zip(LEG_NAMES, legs):
        u = n.upper()
        define(f"ROBOT_{u}_ALPHA_RAD", _init(l.alpha), f"{u}: theta = q + alpha, per joint (rad)")
        define(f"ROBOT_{u}_MOUNT_MM", _init(l.mount_mm), f"{u}: (dx, dy, dz), body centre to the first servo axis (mm, thesis frame)")
        define(f"ROBOT_{u}_D1_MM", f32(l.d1_mm), f"{u}: first to second servo axis (mm)")
        define(f"ROBOT_{u}_D2_MM", f32(l.d2_mm), f"{u}: second to third servo axis, femur (mm)")
        define(f"ROBOT_{u}_D3_MM", f32(l.d3_mm), f"{u}: third servo axis to the foot tip (mm)")
        define(f"ROBOT_{u}_D3X_MM", f32(l.d3x_mm), f"{u}: sideways offset of the foot tip (mm)")
    define("ROBOT_SERVO_LOWER_RAD", _init(sv.lower), "[joint] servo angle lower limit (rad)")
    define("ROBOT_SERVO_UPPER_RAD", _init(sv.upper), "[joint] servo angle upper limit (rad)")
    define("ROBOT_PULSE_MIN_US", f32(sv.pulse_min_us), "pulse at servo angle -pi/2 (us)")
    define("ROBOT_PULSE_MAX_US", f32(sv.pulse_max_us), "pulse at servo angle +pi/2 (us)")
    define("ROBOT_SERVO_UPDATE_HZ", f32(sv.update_hz), "servo PWM frame rate (Hz)")
    define("ROBOT_PWM_TIMER_TICK_HZ", f32(robot.pwm_timer_tick_hz), "PWM timer counter clock (Hz)")
    define("ROBOT_PWM_PERIOD_TICKS", f"{robot.pwm_period_ticks}u", "PWM timer period (ticks)")
    define("ROBOT_ASSEMBLY_OFFSET_RAD", _init([robot.assembly[n].offset for n in LEG_NAMES]),
           "[leg][joint] assembly offset added to the commanded servo angle (rad)")
    define("ROBOT_ASSEMBLY_DIR", _init([robot.assembly[n].direction for n in LEG_NAMES], fmt=str),
           "[leg][joint] servo direction, +1 or -1")
    # Sag compensation (quadsim/model/sag.py): the weight the stance feet carry and how far a loaded servo yields.
    define("ROBOT_TOTAL_MASS_KG", f32(robot.total_mass_kg), "total mass of the robot (kg), the robot file's estimates summed")
    define("ROBOT_GRAVITY_M_S2", f32(sag.G_M_S2), "gravity (m/s^2), as quadsim/model/sag.py")
    define("ROBOT_SERVO_STIFFNESS_NM_PER_RAD", f32(sag.servo_stiffness_nm_per_rad(robot)),
           "servo holding stiffness (N m/rad): stall torque * position gain / no-load speed")
    define("ROBOT_SERVO_DEADBAND_RAD", f32(sv.deadband_rad), "servo deadband (rad); a loaded servo yields half of it more")
    out.append("\n".join(d))
    out.append(f"\n#endif /* {g} */\n")
    return "".join(out)


# --------------------------------------------------------------------------- walk_params.h

def _load_gait(params_file: str | Path):
    # Imported here: quadsim.gait.walk sits above the firmware generator's other inputs and is optional for the robot header.
    from quadsim.gait.walk import load_gait_params

    return load_gait_params(params_file)


def _c_value(name: str, value):
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f32(value)
    if isinstance(value, (tuple, list)):
        return "{" + ", ".join(_c_value(name, v) for v in value) + "}"
    raise InputError(name, name, f"cannot express {type(value).__name__} in C")


# C type of a GaitParams field in ws_params_t (walkscript.h), by its Python type.
C_TYPES = {"float": "float", "bool": "uint8_t", "tuple": "uint8_t"}
# Length of an array field: a tuple field holds one leg index per leg.
C_ARRAY_LEN = {"tuple": 4}


def c_fields() -> list[tuple[str, str, int | None]]:
    """(C type, name, array length or None) of each GaitParams field, in order: the fields ws_params_t
    (firmware/include/walkscript.h) must declare."""
    from quadsim.gait.walk import GaitParams

    return [(C_TYPES[f.type], f.name, C_ARRAY_LEN.get(f.type)) for f in dataclasses.fields(GaitParams)]


def regen_command(variant: str | None = None) -> str:
    """The command that regenerates the headers (the banner's, and what --check tells to run)."""
    return "quadsim firmware regen" + (f" --variant {variant}" if variant is not None else "")


def walk_header_text(params, banner_text: str, source: str) -> str:
    """walk_params.h for a GaitParams: ``banner_text`` on top, then one ``WALK_<NAME>`` macro per field in
    schema order (``source`` names the parameters in an error message)."""
    g = _guard(WALK_HEADER)
    out = [banner_text, f"#ifndef {g}\n#define {g}\n\n"]
    for fld in dataclasses.fields(params):
        value = getattr(params, fld.name)
        cname = "WALK_" + fld.name.upper()
        out.append(f"/* {fld.metadata['c_doc']} */\n")
        if isinstance(value, (tuple, list)):
            out.append(f"#define {cname}_COUNT {len(value)}\n")
        out.append(f"#define {cname} {_c_value(source, value)}\n\n")
    out.append(f"#endif /* {g} */\n")
    return "".join(out)


def render_walk_header(params_file: str | Path = DEFAULT_GAIT_FILE, variant: str | None = None) -> str:
    """The text of ``firmware/include/walk_params.h`` from a gait parameter file, with a registered
    variant's overrides on top when ``variant`` names one (InputError if either is bad)."""
    if variant is None:
        params, sources = _load_gait(params_file), [params_file]
    else:
        from quadsim.gait.variants import VARIANTS_FILE, resolve_params

        params, sources = resolve_params(variant, params_file), [params_file, VARIANTS_FILE]
    return walk_header_text(params, banner(regen_command(variant), sources), str(params_file))


def render_params_init_header() -> str:
    """The text of ``firmware/include/ws_params_init.h``: ``WS_PARAMS_INIT``, a ws_params_t initializer
    that fills every GaitParams field from its walk_params.h macro, by name (so the C defaults follow
    the schema; the values stay in walk_params.h, regenerated per gait)."""
    from quadsim.gait.walk import GaitParams

    g = _guard(PARAMS_INIT_HEADER)
    out = [banner(regen_command(), [], note="Schema: the fields of quadsim.gait.walk.GaitParams, in order."),
           # Angle brackets: walk_params.h is looked up on the include path only, so an image built with
           # another gait's header (the arm Makefile's PARAMS_DIR, searched first) gets that one, not this folder's.
           f"#ifndef {g}\n#define {g}\n\n#include <walk_params.h>\n\n",
           "/* ws_params_t (walkscript.h) at the compiled-in gait, one designated field per GaitParams field. */\n",
           "#define WS_PARAMS_INIT \\\n    { \\\n"]
    out += [f"        .{f.name} = WALK_{f.name.upper()}, \\\n" for f in dataclasses.fields(GaitParams)]
    out.append(f"    }}\n\n#endif /* {g} */\n")
    return "".join(out)


def render_headers(robot_file=DEFAULT_ROBOT_FILE, params_file=DEFAULT_GAIT_FILE, variant: str | None = None,
                   board_file=None) -> dict[Path, str]:
    """The parameter headers, the board header and the firmware README's pin table, rendered fully
    before anything is written (so a bad input writes nothing)."""
    from quadsim.firmware.board import DEFAULT_BOARD_FILE, render_board_files

    files = {ROBOT_HEADER: render_robot_header(robot_file), WALK_HEADER: render_walk_header(params_file, variant),
             PARAMS_INIT_HEADER: render_params_init_header()}
    files.update(render_board_files(DEFAULT_BOARD_FILE if board_file is None else board_file, robot_file))
    return files


# --------------------------------------------------------------------------- servo mapping reference

def servo_pulse_us(robot: Robot, leg: int, joint: int, q_rad: float, offset_rad: float | None = None) -> float:
    """Pulse width (us) for servo angle q: (q + assembly offset) * dir, linear 1-2 ms over [-pi/2, pi/2], clamped."""
    asm = robot.assembly[LEG_NAMES[leg]]
    off = asm.offset[joint] if offset_rad is None else offset_rad
    u = (q_rad + off) * asm.direction[joint]
    lo, hi = robot.servo.pulse_min_us, robot.servo.pulse_max_us
    pulse = 0.5 * (lo + hi) + u * (hi - lo) / math.pi
    return min(max(pulse, lo), hi)


def servo_compare_ticks(robot: Robot, pulse_us: float) -> int:
    """Timer compare value for a pulse (us): rounded half up, clamped to the PWM period."""
    ticks = math.floor(pulse_us * robot.pwm_timer_tick_hz / 1e6 + 0.5)
    return min(max(ticks, 0), robot.pwm_period_ticks)


# --------------------------------------------------------------------------- kinematics vectors

def _r32(a):
    """Round to float32 and back: vector inputs are exactly what the firmware sees."""
    return np.asarray(a, dtype=np.float32).astype(float)


def _robust_solutions(g, theta, valid) -> bool:
    """True when no valid IK solution sits within the margin of a servo limit (flags then agree in float32)."""
    for k in range(4):
        if valid[k]:
            q = kinematics.servo_from_joint(g, theta[k])
            if np.any(np.minimum(q - g.lower_arr, g.upper_arr - q) < _VECTOR_LIMIT_MARGIN_RAD):
                return False
    return True


def _invalid_robust(g, p) -> bool:
    """True when every invalid solution is invalid by a margin: nudging the target never flips a flag."""
    _, v0 = kinematics.inverse(g, p)
    for dp in np.eye(3) * 0.05:
        for s in (1, -1):
            _, v = kinematics.inverse(g, p + s * dp)
            if not np.array_equal(v, v0):
                return False
    return True


def kinematics_cases(robot: Robot):
    """FK, IK and servo cases, computed by the Python reference (float64) from float32 inputs."""
    rng = np.random.default_rng(20180601)
    fk, ik, servo = [], [], []
    for li, n in enumerate(LEG_NAMES):
        g = robot.leg(n)
        alpha = g.alpha_arr
        # FK: centred servos, corners of the range, and random joint angles.
        qs = [np.zeros(3), g.lower_arr * 0.9, g.upper_arr * 0.9, np.array([0.3, -0.7, 1.2])]
        qs += list(rng.uniform(g.lower_arr, g.upper_arr, size=(6, 3)))
        for q in qs:
            th = _r32(q + alpha)
            fk.append((li, f"{n} q={np.round(q, 3).tolist()}", th, kinematics.forward(g, th)))

        def add_ik(label, p):
            p = _r32(p)
            theta, valid = kinematics.inverse(g, p)
            if _robust_solutions(g, theta, valid) and _invalid_robust(g, p):
                ik.append((li, f"{n} {label}", p, theta, valid))
                return True
            return False

        # Singular points of the thesis' formula: theta1 = 0, pi/2, pi (whichever lie in this leg's range).
        for t1 in (0.0, math.pi / 2, math.pi, -math.pi / 2, -math.pi):
            q1 = float(kinematics.wrap_angle(t1 - alpha[0]))
            if g.lower[0] + 0.01 < q1 < g.upper[0] - 0.01:
                for t23 in ((0.4, 0.6), (-0.2, 1.1), (0.9, 0.3)):
                    th = np.array([t1, *t23])
                    add_ik(f"theta1={t1:.4f}", kinematics.forward(g, th))
        # Stretched leg: theta3 = 0 puts the foot at full reach; just inside and just beyond.
        for t1off, t2 in ((0.0, 0.3), (0.4, 0.1), (-0.3, 0.6)):
            th = np.array([alpha[0] + t1off, t2, 0.0])
            p = kinematics.forward(g, th)
            mount = np.asarray(g.mount_mm)
            axis2 = kinematics.forward(g, th) - mount
            unit = axis2 / np.linalg.norm(axis2)
            add_ik(f"stretched-0.5mm t1off={t1off}", p - 0.5 * unit)
            add_ik(f"stretched+0.5mm t1off={t1off}", p + 0.5 * unit)
        # Unreachable: far away, on the first servo axis (A = B = 0), and far below.
        add_ik("unreachable far", np.asarray(g.mount_mm) + np.array([300.0, 0.0, 300.0]))
        add_ik("unreachable on axis 1", np.asarray(g.mount_mm) + np.array([0.0, -60.0, 0.0]))
        add_ik("unreachable below", np.asarray(g.mount_mm) + np.array([0.0, -200.0, 0.0]))
        # Round trips of random servo angles; the natural and the folded solutions.
        got = 0
        while got < 10:
            q = rng.uniform(g.lower_arr, g.upper_arr)
            got += add_ik(f"random q={np.round(q, 3).tolist()}", kinematics.forward(g, q + alpha))
        # Servo mapping: centred, both ends, clamped beyond, and with offsets and reversed direction.
        for q, off, dirn in ((0.0, 0.0, 1), (math.pi / 2, 0.0, 1), (-math.pi / 2, 0.0, 1), (2.0, 0.0, 1),
                             (-2.5, 0.0, 1), (0.5, 0.1, 1), (0.5, 0.1, -1), (-1.2, -0.05, -1),
                             (1.0, 0.3, 1), (0.123, 0.0, -1)):
            q32, off32 = float(np.float32(q)), float(np.float32(off))
            asm = dataclasses.replace(robot.assembly[n], direction=tuple([dirn] * 3))
            r2 = dataclasses.replace(robot, assembly={**robot.assembly, n: asm})
            pulse = servo_pulse_us(r2, li, 0, q32, off32)
            frac = pulse * robot.pwm_timer_tick_hz / 1e6 % 1.0
            if abs(frac - 0.5) < 1e-3:
                continue  # a tie: float32 may round either way
            servo.append((q32, off32, dirn, pulse, servo_compare_ticks(robot, pulse)))
    return fk, ik, servo


def render_kinematics_vectors(robot_file: str | Path = DEFAULT_ROBOT_FILE) -> str:
    """The C header of FK/IK/servo vectors the cmocka tests check the C core against."""
    robot = load_robot(robot_file)
    fk, ik, servo = kinematics_cases(robot)
    g = _guard(KIN_VECTORS)
    o = [banner("quadsim firmware vectors", [robot_file]), f"#ifndef {g}\n#define {g}\n\n"]
    o.append("/* Reference values from quadsim/model/kinematics.py (float64) for float32 inputs. */\n")
    o.append("typedef struct { int leg; const char *label; float theta_rad[3]; float p_mm[3]; } fk_vector_t;\n")
    o.append("typedef struct { int leg; const char *label; float p_mm[3]; float theta_rad[4][3]; int valid[4]; } ik_vector_t;\n")
    o.append("typedef struct { float q_rad; float offset_rad; int dir; float pulse_us; unsigned ticks; } servo_vector_t;\n\n")
    o.append("static const fk_vector_t FK_VECTORS[] = {\n")
    for li, label, th, p in fk:
        o.append(f"    {{{li}, \"{label}\", {_init(th)}, {_init(p)}}},\n")
    o.append("};\n\nstatic const ik_vector_t IK_VECTORS[] = {\n")
    for li, label, p, theta, valid in ik:
        vflags = "{" + ", ".join("1" if v else "0" for v in valid) + "}"
        o.append(f"    {{{li}, \"{label}\", {_init(p)},\n     {_init(theta)}, {vflags}}},\n")
    o.append("};\n\nstatic const servo_vector_t SERVO_VECTORS[] = {\n")
    for q, off, dirn, pulse, ticks in servo:
        o.append(f"    {{{f32(q)}, {f32(off)}, {dirn}, {f32(pulse)}, {ticks}u}},\n")
    o.append("};\n\n")
    o.append("#define FK_VECTOR_COUNT (sizeof FK_VECTORS / sizeof FK_VECTORS[0])\n")
    o.append("#define IK_VECTOR_COUNT (sizeof IK_VECTORS / sizeof IK_VECTORS[0])\n")
    o.append("#define SERVO_VECTOR_COUNT (sizeof SERVO_VECTORS / sizeof SERVO_VECTORS[0])\n")
    o.append(f"\n#endif /* {g} */\n")
    return "".join(o)


# --------------------------------------------------------------------------- sag compensation vectors

# A vector keeps its loaded feet this far (fraction of the weight) from zero load and its loaded joints this
# far (N m) from zero torque: there the deadband term jumps, and float32 and float64 could land either side.
_SAG_LOAD_MARGIN = 1e-3
_SAG_TORQUE_MARGIN_NM = 1e-4


def _sag_robust(robot: Robot, q, feet, stance) -> bool:
    weight = robot.total_mass_kg * sag.G_M_S2
    f = np.asarray(feet, dtype=float)
    w = np.asarray(stance, dtype=float)
    a = np.stack([np.ones(4), f[:, 0], f[:, 2]]) * np.sqrt(w)
    raw = np.sqrt(w) * (np.linalg.pinv(a) @ np.array([weight, 0.0, 0.0]))
    # One foot: the pinv's tiny positive share renormalises to the whole weight, whatever its size.
    if w.sum() != 1 and np.any((w > 0) & (np.abs(raw) < _SAG_LOAD_MARGIN * weight)):
        return False
    loads = sag.stance_loads_n(feet, stance, weight)
    tau = sag.holding_torques_nm(robot, q, loads)[:, 1:]
    return not np.any((loads[:, None] > 0) & (np.abs(tau) < _SAG_TORQUE_MARGIN_NM))


def sag_cases(robot: Robot):
    """Sag compensation cases from quadsim/model/sag.py (float64) for float32 inputs: (label, feet, stance, gain,
    q, loads, compensated q). Stances of 4, 3, 2, 1 and 0 feet; home, body-shifted, turned and jittered feet."""
    from quadsim.gait.walk import GaitParams, home_stance, load_gait_params, rotate_ground

    rng = np.random.default_rng(20181127)
    base = load_gait_params()
    tuned = GaitParams(**{**base.__dict__, "body_shift_mm": 22.0, "belly_y_mm": 55.0, "leg_x_pos_mm": 80.0,
                          "leg_z_retracted_mm": 55.0, "leg_lift_mm": 12.0})
    stances = [(1, 1, 1, 1), (0, 1, 1, 1), (1, 0, 1, 1), (1, 1, 0, 1), (1, 1, 1, 0)]
    few = [(1, 0, 0, 1), (1, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 0)]
    poses = []
    for pname, params in (("default", base), ("tuned", tuned)):
        home = home_stance(params)
        poses.append((f"{pname} home", home))
        for dx, dz in ((12.0, 0.0), (-9.0, 14.0), (15.0, -15.0), (-20.0, -6.0)):
            poses.append((f"{pname} shifted ({dx:g}, {dz:g})", home - np.array([dx, 0.0, dz])))
        poses.append((f"{pname} turned 20 deg", rotate_ground(home, math.radians(20.0))))
        for k in range(3):
            poses.append((f"{pname} jitter {k}", home + rng.uniform(-10.0, 10.0, size=(4, 3))))
    cases = []
    for label, feet in poses:
        feet = _r32(feet)
        try:
            q = _r32(kinematics.servos_from_feet(robot, feet))
        except kinematics.UnreachableError:
            continue
        for st in stances + (few if label.endswith("home") or "shifted" in label else []):
            stance = np.array(st, dtype=bool)
            for gain in (1.0, 0.5):
                if not _sag_robust(robot, q, feet, stance):
                    continue
                loads = sag.stance_loads_n(feet, stance, robot.total_mass_kg * sag.G_M_S2)
                out = sag.compensate(robot, q, feet, stance, gain)
                cases.append((f"{label} stance {''.join(map(str, st))} gain {gain:g}", feet, st, gain, q, loads, out))
    return cases


def render_sag_vectors(robot_file: str | Path = DEFAULT_ROBOT_FILE) -> str:
    """The C header of sag compensation vectors the cmocka tests check firmware/src/sag.c against."""
    robot = load_robot(robot_file)
    g = _guard(SAG_VECTORS)
    o = [banner("quadsim firmware vectors", [robot_file]), f"#ifndef {g}\n#define {g}\n\n"]
    o.append("/* Reference values from quadsim/model/sag.py (float64) for float32 inputs; leg order RF RB LF LB. */\n")
    o.append("typedef struct {\n    const char *label;\n    float feet_mm[4][3];\n    unsigned char stance[4];\n"
             "    float gain;\n    float q_rad[4][3];\n    float loads_n[4];\n    float out_rad[4][3];\n} sag_vector_t;\n\n")
    o.append("static const sag_vector_t SAG_VECTORS[] = {\n")
    for label, feet, st, gain, q, loads, out in sag_cases(robot):
        o.append(f"    {{\"{label}\",\n     {_init(feet)}, {{{', '.join(map(str, st))}}}, {f32(gain)},\n"
                 f"     {_init(q)},\n     {_init(loads)},\n     {_init(out)}}},\n")
    o.append("};\n\n#define SAG_VECTOR_COUNT (sizeof SAG_VECTORS / sizeof SAG_VECTORS[0])\n")
    o.append(f"\n#endif /* {g} */\n")
    return "".join(o)


def render_vectors(robot_file=DEFAULT_ROBOT_FILE) -> dict[Path, str]:
    """Every committed vectors file, rendered fully before anything is written."""
    from quadsim.firmware.vectors import render_protocol_vectors

    return {KIN_VECTORS: render_kinematics_vectors(robot_file), PROTO_VECTORS: render_protocol_vectors(robot_file),
            SAG_VECTORS: render_sag_vectors(robot_file)}


__all__ = [
    "JOINT_NAMES",
    "render_robot_header",
    "render_walk_header",
    "render_headers",
    "render_params_init_header",
    "c_fields",
    "render_kinematics_vectors",
    "render_sag_vectors",
    "render_vectors",
    "servo_pulse_us",
    "servo_compare_ticks",
]
