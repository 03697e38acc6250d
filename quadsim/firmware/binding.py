"""Python binding of the C firmware's control loop (``libquadsim_fw``, loaded with cffi, ABI mode).

:class:`FirmwareWalkScript` has the interface of :class:`quadsim.gait.walk.WalkScript` (``update``,
``add_walk_straight``, ``add_turn``, ``clear``, ``feet_mm``, ``moving``, ``step_index``, ``idle``) and runs
the C code: each ``update`` is one firmware control tick, which also turns the feet into commanded servo
angles (``joints_rad``: IK knee up, plus the sag compensation of ``params.sag_compensation``, as
:func:`quadsim.model.sag.compensate` with the planned stance). Frames and units as in the C headers: thesis frame, mm, rad.

:func:`make_controller` is the seam of :func:`quadsim.sim.episode.make_controller` ("firmware"): a
FirmwareWalkScript booted into the home stance, checked against the robot file it is simulated with.
"""
from __future__ import annotations

import dataclasses
import re
import subprocess
from pathlib import Path

import numpy as np
from cffi import FFI

from quadsim.model import kinematics
from quadsim.firmware import protocol
from quadsim.common.errors import InputError
from quadsim.gait.walk import GaitParams
from quadsim.common.resources import REPO_ROOT
from quadsim.model.robot import LEG_NAMES, Robot

FIRMWARE_DIR = REPO_ROOT / "firmware"
BUILD_DIR = FIRMWARE_DIR / "build"
LIBRARY = BUILD_DIR / "libquadsim_fw.so"

WS_OK, WS_ERR_NONFINITE, WS_ERR_FULL = 0, 1, 2
# The turn planners by ws_turn_t (walkscript.h), named as quadsim.gait.walk.TURN_PLANNERS.
TURN_PLANNER_NAMES = ("thesis", "wave", "sweep")
FW_OK, FW_ERR_IK = 0, 1
# The compiled geometry (robot_params.h) is float32: its FK may differ from the robot file's by rounding only.
GEOMETRY_TOL_MM = 1e-2

INCLUDE_DIR = FIRMWARE_DIR / "include"


def _cdef() -> str:
    """The cffi declarations, read from the C headers themselves: the ws_params_t struct of
    walkscript.h and the functions of fw_api.h (preprocessor lines dropped; cffi skips comments)."""
    walkscript = (INCLUDE_DIR / "walkscript.h").read_text()
    struct = re.search(r"^typedef struct \{[^}]*\} ws_params_t;", walkscript, re.MULTILINE)
    if struct is None:
        raise RuntimeError(f"no ws_params_t struct in {INCLUDE_DIR / 'walkscript.h'}")
    api = (INCLUDE_DIR / "fw_api.h").read_text()
    return struct.group(0) + "\n" + "".join(ln + "\n" for ln in api.splitlines() if not ln.lstrip().startswith("#"))


_ffi = FFI()
_declared = False
_lib = None


def _declare() -> None:
    """Give cffi the declarations, once, on first use (importing the module reads no header)."""
    global _declared
    if not _declared:
        _ffi.cdef(_cdef())
        _declared = True


def build_library() -> Path:
    """Configure and build the host firmware (cmake, firmware/build); a no-op when it is up to date."""
    if not (BUILD_DIR / "CMakeCache.txt").exists():
        subprocess.run(["cmake", "-S", str(FIRMWARE_DIR), "-B", str(BUILD_DIR)], check=True,
                       stdout=subprocess.DEVNULL)
    subprocess.run(["cmake", "--build", str(BUILD_DIR), "--target", "quadsim_fw"], check=True,
                   stdout=subprocess.DEVNULL)
    return LIBRARY


def library(path: str | Path | None = None):
    """The loaded C library (built first if needed)."""
    global _lib
    _declare()
    if path is not None:
        return _checked(_ffi.dlopen(str(path)))
    if _lib is None:
        _lib = _checked(_ffi.dlopen(str(build_library())))
    return _lib


def _checked(lib):
    """``lib``, unless its ws_params_t is not the size of the binding's (read from walkscript.h)."""
    if lib.fw_api_params_size() != _ffi.sizeof("ws_params_t"):
        raise RuntimeError(f"the firmware library's ws_params_t is {lib.fw_api_params_size()} bytes, walkscript.h's "
                           f"{_ffi.sizeof('ws_params_t')}: rebuild it (`make firmware`)")
    return lib


def _block(nbytes: int):
    # double elements: the C structs need 8-byte alignment at most.
    return _ffi.new("double[]", nbytes // 8 + 1)


class FirmwareWalkScript:
    """The C WalkScript and control tick, with the interface of :class:`quadsim.gait.walk.WalkScript`."""

    def __init__(self, params: GaitParams | None = None, lib=None):
        self._lib = lib or library()
        self._state = _block(self._lib.fw_api_state_size())
        self._parser = _block(self._lib.fw_api_parser_size())
        self._lib.fw_api_parser_init(self._parser)
        self.params = params
        if params is None:
            self._lib.fw_api_init_default(self._state)
        else:
            self._lib.fw_api_init(self._state, params_struct(params))
        self.last_tick_status = 0

    @property
    def fifo_capacity(self) -> int:
        return int(self._lib.fw_api_fifo_capacity())

    @property
    def pending_capacity(self) -> int:
        """Walks and turns the firmware holds before expanding them into actions."""
        return int(self._lib.fw_api_pending_capacity())

    @property
    def max_cycles(self) -> int:
        """Most gait cycles the firmware takes in one walk or turn (WS_MAX_CYCLES)."""
        return int(self._lib.fw_api_max_cycles())

    def _check(self, status: int, what: str) -> None:
        if status == WS_ERR_NONFINITE:
            raise ValueError(f"{what} must be finite")
        if status == WS_ERR_FULL:
            why = (f"the firmware holds {self.pending_capacity} pending walks and turns already"
                   if self.pending >= self.pending_capacity else f"more than {self.max_cycles} gait cycles in one command")
            raise OverflowError(f"{what}: {why}; nothing queued")

    def add_walk_straight(self, distance_dm: float) -> None:
        """Queue a creep walk of ``distance_dm`` decimetres; OverflowError if it does not fit."""
        self._check(self._lib.fw_api_add_walk_straight(self._state, float(distance_dm)), "distance")

    def add_turn(self, angle_rad: float) -> None:
        """Queue a turn in place by ``angle_rad`` (positive = left); OverflowError if it does not fit."""
        self._check(self._lib.fw_api_add_turn(self._state, float(angle_rad)), "angle")

    def clear(self) -> None:
        self._lib.fw_api_clear(self._state)

    def update(self, dt: float) -> None:
        """One firmware control tick: WalkScript update, then IK of the feet into ``joints_rad``."""
        self.last_tick_status = int(self._lib.fw_api_tick(self._state, float(dt)))

    def _floats(self, fn, n: int = 12) -> np.ndarray:
        out = _ffi.new(f"float[{n}]")
        fn(self._state, out)
        return np.frombuffer(_ffi.buffer(out), dtype=np.float32).astype(float).reshape(4, 3)

    @property
    def feet_mm(self) -> np.ndarray:
        """(4, 3) current foot targets, mm, body frame, legs RF RB LF LB."""
        return self._floats(self._lib.fw_api_feet_mm)

    @property
    def joints_rad(self) -> np.ndarray:
        """(4, 3) commanded servo angles, rad (sag-compensated when the gait's sag_compensation is on)."""
        return self._floats(self._lib.fw_api_joints_rad)

    @property
    def servo_ticks(self) -> np.ndarray:
        """(4, 3) PWM timer compare values the firmware would write."""
        out = _ffi.new("uint32_t[12]")
        self._lib.fw_api_servo_ticks(self._state, out)
        return np.array(list(out), dtype=np.int64).reshape(4, 3)

    @property
    def turn_planner_name(self) -> str:
        """The turn planner the firmware picked from its params (a key of quadsim.gait.walk.TURN_PLANNERS)."""
        return TURN_PLANNER_NAMES[self._lib.fw_api_turn_planner(self._state)]

    @property
    def moving(self) -> int:
        return int(self._lib.fw_api_moving(self._state))

    @property
    def step_index(self) -> int:
        return int(self._lib.fw_api_step_index(self._state))

    @property
    def idle(self) -> bool:
        return bool(self._lib.fw_api_idle(self._state))

    @property
    def running(self) -> bool:
        return bool(self._lib.fw_api_running(self._state))

    @property
    def queued(self) -> int:
        """Actions planned and not yet started (a pending command is planned a gait cycle at a time)."""
        return int(self._lib.fw_api_queued(self._state))

    @property
    def pending(self) -> int:
        """Walks and turns not yet fully planned into actions."""
        return int(self._lib.fw_api_pending(self._state))

    @property
    def planned_stance(self) -> np.ndarray:
        """(4,) bool: the feet the controller keeps on the ground now (the firmware's ws_planned_stance)."""
        out = _ffi.new("uint8_t[4]")
        self._lib.fw_api_planned_stance(self._state, out)
        return np.array(list(out), dtype=bool)

    def reset_parser(self) -> None:
        """Forget any partial frame, as at power-up (a new client on the link starts afresh)."""
        self._lib.fw_api_parser_init(self._parser)

    def feed(self, data: bytes, now_ms: int) -> bytes:
        """Feed serial bytes (all at clock ``now_ms``) to the firmware's protocol handler; returns the replies."""
        reply = _ffi.new("uint8_t[49]")
        out = bytearray()
        for b in bytes(data):
            n = self._lib.fw_api_proto_feed(self._parser, self._state, b, now_ms % 2**32, reply)
            out += bytes(_ffi.buffer(reply, n))
        return bytes(out)


def params_struct(params: GaitParams):
    """A cffi ``ws_params_t *`` holding ``params``, filled field by field by name (GaitParams is the
    schema: floats round to float32, bools become 0/1, the leg order its 4 indices)."""
    _declare()
    p = _ffi.new("ws_params_t *")
    for fld in dataclasses.fields(params):
        value = getattr(params, fld.name)
        setattr(p, fld.name, list(value) if isinstance(value, tuple) else int(value) if isinstance(value, bool) else value)
    return p


def kin_inverse(leg: int, p_mm, lib=None):
    """The C IK: (theta (4, 3) rad, valid (4,) bool, status) for a foot target p_mm (3,) mm."""
    lib = lib or library()
    p = _ffi.new("float[3]", [float(v) for v in p_mm])
    th = _ffi.new("float[12]")
    valid = _ffi.new("uint8_t[4]")
    st = lib.fw_api_kin_inverse(int(leg), p, th, valid)
    theta = np.frombuffer(_ffi.buffer(th), dtype=np.float32).astype(float).reshape(4, 3)
    return theta, np.array([bool(v) for v in valid]), int(st)


def kin_forward(leg: int, theta_rad, lib=None):
    """The C FK: foot (3,) mm for thesis joint angles theta (3,) rad."""
    lib = lib or library()
    th = _ffi.new("float[3]", [float(v) for v in theta_rad])
    p = _ffi.new("float[3]")
    lib.fw_api_kin_forward(int(leg), th, p)
    return np.array(list(p), dtype=float)


def check_geometry(robot: Robot, lib=None) -> None:
    """Raise InputError unless the C firmware's compiled leg geometry gives the FK of ``robot``."""
    thetas = np.array([[0.3, 0.4, 0.5], [-0.7, -0.2, 1.1], [2.0, 0.9, -0.6]])
    for leg, name in enumerate(LEG_NAMES):
        g = robot.leg(name)
        for th in thetas:
            want = kinematics.forward(g, th)
            got = kin_forward(leg, th, lib)
            err_mm = float(np.max(np.abs(got - want)))
            if err_mm > GEOMETRY_TOL_MM:
                raise InputError(robot.source, f"legs.{name}",
                                 f"the firmware library was built for another geometry (FK differs by {err_mm:.3g} mm); "
                                 "run `quadsim firmware regen` and `make firmware`")


def boot_home(fw: FirmwareWalkScript, now_ms: int = 0) -> None:
    """Command the home stance (the WalkScript's idle feet) through the firmware's own ``set positions``,
    as a host does after power-up: the C firmware boots with its servos centred, the simulation spawns standing.
    With sag compensation on, the firmware commands that stance past its sag (all four feet loaded)."""
    reply = fw.feed(protocol.encode_set(protocol.SET_POSITIONS, fw.feet_mm), now_ms)
    if reply != bytes([protocol.SET_POSITIONS]):
        raise RuntimeError(f"the firmware refused its own home stance (reply {reply.hex() or 'none'})")


def make_controller(params: GaitParams, robot: Robot) -> FirmwareWalkScript:
    """The C WalkScript and control tick as an episode controller (``run_episode(controller="firmware")``):
    gait ``params``, checked against ``robot``'s geometry, commanding the home stance."""
    check_geometry(robot)
    fw = FirmwareWalkScript(params)
    boot_home(fw)
    return fw
