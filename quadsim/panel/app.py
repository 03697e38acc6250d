"""The control panel: a viser server (3D scene and GUI in the browser) over a :class:`~.link.RobotLink`.

Tabs: **Robot** (connect box, the thesis client's table with Send and Recv, twelve joint sliders, walk,
turn and stop), **Calibrate** (the leveling of ``quadsim level``, the turn trim of ``quadsim trim-turn``)
and **Replay** (an episode log or a report folder on a timeline). The GUI is shared by every browser
that opens the page. The scene is the URDF world: x forward, y left, z up, metres.
"""
from __future__ import annotations

import io
import math
import threading
import time
from pathlib import Path

import numpy as np

from quadsim.model.robot import DEFAULT_ROBOT_FILE, LEG_NAMES, load_robot
from quadsim.link.client import LinkError, Nak
from quadsim.panel import checks
from quadsim.panel.calibrate import leveling, turn_trim
from quadsim.panel.link import RobotLink
from quadsim.panel.replay import LEG_LABELS, load_replay

POLL_S = 0.25  # the link is asked for the joints this often: the pose follows a walk, a lost link shows
SLIDER_SETTLE_S = 0.3  # a slider still this long has been let go: its pose is sent (viser reports no release)
SLIDER_STEP_DEG = 0.5
TABLE_KINDS = {
    "Joints (deg)": "joints",
    "Offsets (deg)": "offsets",
    "Positions (mm, body frame: X right, Y up, Z forward)": "positions",
}
COMMAND_NAMES = {"joints": "set joints", "offsets": "set offsets", "positions": "set positions"}
LEG_COLOURS = ((200, 60, 160), (120, 70, 200), (40, 120, 230), (30, 170, 190))  # RF RB LF LB: none a margin colour
COM_COLOUR = (20, 20, 20)
CAMERA_POSITION_M = (0.17, -0.22, 0.25)


def _urdf(robot_file):
    """yourdfpy's model of the robot file's URDF (the committed one for the default robot)."""
    import yourdfpy

    from quadsim.sim.episode import urdf_text_for

    text = urdf_text_for(robot_file)
    if text is None:
        return yourdfpy.URDF.load(str(DEFAULT_ROBOT_FILE.parent / "quadruped.urdf"))
    return yourdfpy.URDF.load(io.BytesIO(text.encode()))


class RobotModel:
    """One ViserUrdf under a frame ``root``, posed from servo angles (4, 3) rad in leg order."""

    def __init__(self, server, urdf, root: str, z_m: float = 0.0, colour=None):
        from viser.extras import ViserUrdf

        self.frame = server.scene.add_frame(root, show_axes=False, position=(0.0, 0.0, z_m))
        self.urdf = ViserUrdf(server, urdf, root_node_name=root, mesh_color_override=colour)
        names = self.urdf.get_actuated_joint_names()
        order = [f"{leg}_{j}_joint" for leg in LEG_NAMES for j in checks.JOINT_NAMES]
        self._index = [order.index(n) for n in names]

    def pose(self, q_rad) -> None:
        q = np.asarray(q_rad, dtype=float).reshape(12)
        self.urdf.update_cfg(q[self._index])

    def place(self, pos_m, quat_xyzw) -> None:
        x, y, z, w = (float(v) for v in quat_xyzw)
        self.frame.position = tuple(float(v) for v in pos_m)
        self.frame.wxyz = (w, x, y, z)

    def show(self, visible: bool) -> None:
        self.frame.visible = visible


class Panel:
    """The panel's server: :meth:`start` serves it, :attr:`url` is where to point a browser."""

    def __init__(self, robot_file=None, variant: str = "thesis", params_file=None, port: str | None = None,
                 host: str = "127.0.0.1", http_port: int = 8080):
        self.robot_file = Path(robot_file or DEFAULT_ROBOT_FILE)
        self.robot = load_robot(self.robot_file)
        self.variant = variant
        self.params_file = params_file
        self.initial_port = port
        self.host = host
        self.http_port = int(http_port)
        self.link = RobotLink(self.robot_file, variant, params_file)
        self.lo_deg, self.hi_deg = checks.servo_limits_deg(self.robot)
        self.server = None
        self.replay = None
        self._stop = threading.Event()
        self._slider_q_deg = None  # set while a slider pose waits to be sent
        self._slider_moved_s = 0.0
        self._level = None
        self._trim_text = None
        self._marks = {}  # replay marks drawn in the scene, by name
        self.step_buttons = []
        self._refused = None  # (leg, joint, time) of the last slider value refused

    # ---- serving ---------------------------------------------------------------------------------------
    def start(self) -> str:
        """Start the web server, build the page, connect to the initial port; returns the page's URL."""
        import viser

        self.server = viser.ViserServer(host=self.host, port=self.http_port, label="quadsim panel", verbose=False)
        self.http_port = self.server.get_port()
        self._build_scene()
        self._build_gui()
        self._poller = threading.Thread(target=self._poll_loop, daemon=True, name="quadsim-panel-poll")
        self._poller.start()
        self.connect(self.initial_port)
        return self.url

    @property
    def url(self) -> str:
        host = "127.0.0.1" if self.host in ("0.0.0.0", "") else self.host
        return f"http://{host}:{self.http_port}/"

    def stop(self) -> None:
        self._stop.set()
        if getattr(self, "_poller", None) is not None:
            self._poller.join(timeout=2.0)
        self.link.close()
        if self.server is not None:
            self.server.stop()

    # ---- scene -----------------------------------------------------------------------------------------
    def _build_scene(self) -> None:
        from quadsim.sim.episode import home_stance
        from quadsim.gait.walk import rest_stance
        from quadsim.gait.variants import resolve_params

        s = self.server.scene
        s.set_up_direction("+z")
        s.add_grid("/ground", width=0.6, height=0.6, cell_size=0.05, section_size=0.1)
        self.server.initial_camera.position = CAMERA_POSITION_M
        self.server.initial_camera.look_at = (0.0, 0.0, 0.03)
        urdf = _urdf(self.robot_file if self.robot_file.resolve() != DEFAULT_ROBOT_FILE.resolve() else None)
        q_home, self.stand_z_m = home_stance(self.robot, rest_stance(resolve_params(self.variant, self.params_file)))
        self.q_home_rad = q_home
        self.live = RobotModel(self.server, urdf, "/live", self.stand_z_m)
        self.live.pose(q_home)
        self.ghost = RobotModel(self.server, urdf, "/replay/robot", 0.0, colour=(120, 160, 220, 0.55))  # see-through: the CoM mark is under it
        self.ghost.show(False)

    # ---- GUI -------------------------------------------------------------------------------------------
    def _build_gui(self) -> None:
        gui = self.server.gui
        gui.configure_theme(control_width="large", show_share_button=False)
        # Above the tabs: the link and the last message show whichever tab is open.
        self.status = gui.add_markdown("**Link:** not connected")
        self.message = gui.add_markdown("")
        tabs = gui.add_tab_group()
        with tabs.add_tab("Robot"):
            self._build_robot_tab()
        with tabs.add_tab("Calibrate"):
            self._build_calibrate_tab()
        self.replay_tab = tabs.add_tab("Replay")
        with self.replay_tab:
            self._build_replay_tab()

    def _build_robot_tab(self) -> None:
        gui = self.server.gui
        self.port_box = gui.add_text("Port", self.initial_port or "",
                                     hint="a pyserial URL: /dev/ttyUSB0, the pty of `quadsim serve --pty`, "
                                          "socket://127.0.0.1:PORT of `quadsim serve --tcp`; empty: a simulated robot")
        row = gui.add_button_group("Link", ("Connect", "Disconnect"))
        row.on_click(lambda e: self.connect(self.port_box.value) if e.target.value == "Connect" else self.disconnect())
        with gui.add_folder("Table"):
            self.table_kind = gui.add_dropdown("Mode", tuple(TABLE_KINDS), initial_value=tuple(TABLE_KINDS)[0])
            self.table_kind.on_update(lambda _: self.recv_table() if self.link.connected else None)
            self.table = [gui.add_vector3(label, (0.0, 0.0, 0.0), step=0.001) for label in LEG_LABELS]
            sr = gui.add_button_group("Table", ("Send", "Recv"))
            sr.on_click(lambda e: self.send_table() if e.target.value == "Send" else self.recv_table())
        with gui.add_folder("Joints (deg)"):
            self.sliders = []
            q0 = np.degrees(self.q_home_rad)
            for i, leg in enumerate(LEG_LABELS):
                for j, joint in enumerate(checks.JOINT_NAMES):
                    sl = gui.add_slider(f"{leg} {joint}", float(self.lo_deg[i, j]), float(self.hi_deg[i, j]),
                                        SLIDER_STEP_DEG, float(np.round(q0[i, j] / SLIDER_STEP_DEG) * SLIDER_STEP_DEG))
                    sl.on_update(lambda e, i=i, j=j: self._slider_moved(e, i, j))
                    self.sliders.append(sl)
            self._slider_ok_deg = np.array([sl.value for sl in self.sliders], dtype=float).reshape(4, 3)
            self._slider_sent_deg = self._slider_ok_deg.copy()  # what the robot has, as far as the panel knows
        with gui.add_folder("Walk and turn"):
            self.walk_dm = gui.add_number("Walk (dm)", 1.0, step=0.1)
            self.turn_deg = gui.add_number("Turn (deg, + left)", 45.0, step=1.0)
            wt = gui.add_button_group("Go", ("Walk", "Turn", "Stop"))
            wt.on_click(lambda e: self.move(e.target.value.lower()))

    def _build_calibrate_tab(self) -> None:
        gui = self.server.gui
        with gui.add_folder("Leveling (quadsim level)"):
            gui.add_markdown("Body on a block as tall as the stance, legs in the rest stance: each foot's height "
                             "above the table, mm (+ above).")
            self.heights = [gui.add_number(f"{leg} height (mm)", 0.0, step=0.01) for leg in LEG_LABELS]
            self.level_out = gui.add_markdown("")
            self.level_file = gui.add_text("Robot file to write", str(self.robot_file))
            b = gui.add_button_group("Leveling", ("Compute", "Try on the robot", "Save to the robot file"))
            b.on_click(lambda e: {"Compute": self.compute_level, "Try on the robot": self.try_level,
                                  "Save to the robot file": self.save_level}[e.target.value]())
        with gui.add_folder("Turn trim (quadsim trim-turn)"):
            self.trim_commanded = gui.add_number("Commanded (deg)", 360.0, step=1.0)
            self.trim_measured = gui.add_number("Measured (deg)", 360.0, step=0.1)
            self.trim_file = gui.add_text("Gait file to write", "gaits/trimmed.yaml")
            self.trim_out = gui.add_markdown("")
            b = gui.add_button_group("Trim", ("Compute turn_scale", "Save the gait file"))
            b.on_click(lambda e: self.compute_trim() if e.target.value.startswith("Compute") else self.save_trim())

    def _build_replay_tab(self) -> None:
        gui = self.server.gui
        self.replay_path = gui.add_text("Episode log or report folder", "results/turn-thesis")
        gui.add_button("Open").on_click(lambda _: self.open_replay(self.replay_path.value))
        self.replay_info = gui.add_markdown("")
        self.replay_tick = gui.add_slider("Tick", 0, 1, 1, 0, disabled=True)
        self.replay_tick.on_update(lambda _: self.show_tick(int(self.replay_tick.value)))
        self.replay_now = gui.add_markdown("")
        gui.add_markdown("Support polygon: green, the CoM (black dot) more than the margin bar inside it; amber, "
                         "less; red, outside. Dots: the stance feet (RF magenta, RB purple, LF blue, LB teal); "
                         "lines from them: where each foot slid.")
        gui.add_button("Back to the live robot").on_click(lambda _: self.close_replay())
        self.steps_folder = gui.add_folder("Steps")

    # ---- the link --------------------------------------------------------------------------------------
    def _say(self, text: str) -> None:
        self.message.content = text

    def _show_status(self) -> None:
        if self.link.lost is not None:
            self.status.content = f"**Link lost:** {self.link.lost}. Press Connect to reconnect."
        elif self.link.connected:
            what = "simulated robot (C firmware in the loop) at " if self.link.simulated else ""
            self.status.content = f"**Link:** connected to {what}`{self.link.url}`"
        else:
            self.status.content = "**Link:** not connected"

    def connect(self, url: str | None) -> bool:
        """Connect to ``url`` (empty: an in-process simulated robot); the page says how it went."""
        try:
            got = self.link.connect(url)
        except LinkError as exc:
            self._show_status()
            self._say(f"**Cannot connect:** {exc}. Nothing was sent.")
            return False
        self._show_status()
        self._say(f"Connected to `{got}`.")
        self._sync_from_robot()
        return True

    def disconnect(self) -> None:
        self.link.close()
        self._show_status()
        self._say("Disconnected.")

    def _request(self, what: str, fn, values=None):
        """Run one request; a refusal or a lost link goes to the page. Returns (ok, result)."""
        try:
            return True, fn()
        except Nak:
            self._say(f"**Refused:** {checks.explain_refusal(self.robot, what, values)}")
        except LinkError as exc:
            self._show_status()
            self._say(f"**{what} failed:** {exc}. Nothing more was sent.")
        return False, None

    def _sync_from_robot(self) -> None:
        ok, q = self._request("get joints", lambda: self.link.get("joints"))
        if ok:
            self._set_sliders(np.degrees(q))
            self.live.pose(q)
            if TABLE_KINDS[self.table_kind.value] == "joints":
                self._fill_table(np.degrees(q))

    def _fill_table(self, shown) -> None:
        for box, row in zip(self.table, shown):
            box.value = tuple(round(float(x), 3) + 0.0 for x in row)

    def _set_sliders(self, q_deg) -> None:
        # The sliders show 0.5 deg steps; what a slider move sends keeps the other eleven joints exact.
        self._slider_ok_deg = np.asarray(q_deg, dtype=float).reshape(4, 3).copy()
        self._slider_sent_deg = self._slider_ok_deg.copy()
        shown = np.clip(np.round(self._slider_ok_deg / SLIDER_STEP_DEG) * SLIDER_STEP_DEG, self.lo_deg, self.hi_deg)
        for sl, v in zip(self.sliders, shown.ravel()):
            sl.value = float(v)

    def _poll_loop(self) -> None:
        while not self._stop.wait(POLL_S):
            if not self.link.connected or self._slider_q_deg is not None:
                self._flush_slider()
                continue
            try:
                q = self.link.get("joints")
            except LinkError:
                if self.link.lost is not None:  # not a Disconnect or Connect that closed the port meanwhile
                    self._show_status()
                    self._say("**Link lost.** Nothing more is sent; press Connect to reconnect.")
                continue
            self.live.pose(q)

    # ---- table, sliders, walk ------------------------------------------------------------------------
    def table_values(self) -> np.ndarray:
        return np.array([v.value for v in self.table], dtype=float)

    def send_table(self) -> None:
        kind = TABLE_KINDS[self.table_kind.value]
        values = self.table_values()
        why = checks.check_table(self.robot, kind, values)
        if why:
            self._say(f"**Not sent:** {why}.")
            return
        if not self.link.connected:
            self._say("**Not connected:** nothing sent.")
            return
        wire = values if kind == "positions" else np.radians(values)
        ok, _ = self._request(COMMAND_NAMES[kind], lambda: self.link.set(kind, wire), values)
        if ok:
            self._say(f"Sent {COMMAND_NAMES[kind]}; the robot accepted it.")
            if kind != "offsets":
                self._sync_from_robot()

    def recv_table(self) -> None:
        kind = TABLE_KINDS[self.table_kind.value]
        if not self.link.connected:
            self._say("**Not connected:** nothing received.")
            return
        ok, v = self._request(f"get {kind}", lambda: self.link.get(kind))
        if ok:
            self._fill_table(v if kind == "positions" else np.degrees(v))
            self._say(f"Received {kind}.")

    def _slider_moved(self, event, i: int, j: int) -> None:
        if event.client is None:
            return  # set by the panel itself (a Recv), not dragged
        sl = self.sliders[3 * i + j]
        v = float(sl.value)
        lo, hi = float(self.lo_deg[i, j]), float(self.hi_deg[i, j])
        echo = self._refused is not None and self._refused[:2] == (i, j) and time.monotonic() - self._refused[2] < 1.0
        if echo and v in (lo, hi):
            # The box clamps a refused value to the limit as it loses focus: that echo is no move either.
            sl.value = float(self._slider_sent_deg[i, j])
            return
        if not (math.isfinite(v) and lo <= v <= hi):
            # Refused: so is what was typed on the way to it ("1", "12" of "120"): back to what the robot has.
            self._refused = (i, j, time.monotonic())
            self._slider_q_deg = None
            self._slider_ok_deg = self._slider_sent_deg.copy()
            self.live.pose(np.radians(self._slider_sent_deg))
            sl.value = float(self._slider_sent_deg[i, j])
            self._say(f"**Not sent:** {LEG_LABELS[i]} {checks.JOINT_NAMES[j]}: {v:g} deg is outside the servo "
                      f"limits [{lo:g}, {hi:g}] deg.")
            return
        self._slider_ok_deg[i, j] = v
        q_deg = self._slider_ok_deg.copy()
        self.live.pose(np.radians(q_deg))  # the pose follows the drag at once
        self._slider_q_deg = q_deg
        self._slider_moved_s = time.monotonic()

    def _flush_slider(self) -> None:
        q_deg = self._slider_q_deg
        if q_deg is None or time.monotonic() - self._slider_moved_s < SLIDER_SETTLE_S:
            return
        self._slider_q_deg = None
        if not self.link.connected:
            self._say("**Not connected:** the slider pose was not sent.")
            return
        ok, _ = self._request("set joints", lambda: self.link.set("joints", np.radians(q_deg)), q_deg)
        if ok:
            self._slider_sent_deg = q_deg
            self._say("Sent set joints from the sliders; the robot accepted it.")

    def move(self, what: str) -> None:
        if what == "stop":
            if self.link.connected and self._request("stop", lambda: self.link.call("stop"))[0]:
                self._say("Stopped; the walk script is cleared.")
            elif not self.link.connected:
                self._say("**Not connected:** nothing sent.")
            return
        amount = float(self.walk_dm.value if what == "walk" else self.turn_deg.value)
        why = checks.check_amount(what, amount)
        if why:
            self._say(f"**Not sent:** {why}.")
            return
        if not self.link.connected:
            self._say("**Not connected:** nothing sent.")
            return
        wire = amount if what == "walk" else math.radians(amount)
        if self._request(what, lambda: self.link.call(what, wire), amount)[0]:
            unit = "dm" if what == "walk" else "deg"
            self._say(f"Queued {what} {amount:g} {unit}.")

    # ---- calibration ---------------------------------------------------------------------------------
    def compute_level(self):
        from quadsim.common.errors import InputError

        try:
            self._level = leveling([h.value for h in self.heights], self.robot_file, self.variant, self.params_file)
        except InputError as exc:
            self._level = None
            self.level_out.content = f"**Not computed:** {exc}"
            return None
        rows = "\n".join(f"| {n} | {h:+.2f} | {c} | {o} |" for n, h, c, o in zip(
            LEG_LABELS, self._level.heights_mm,
            *zip(*[(", ".join(f"{x:+.3f}" for x in c), ", ".join(f"{x:.3f}" for x in o))
                   for c, o in zip(self._level.correction_deg, self._level.offsets_deg)])))
        self.level_out.content = ("| leg | height mm | correction deg (coxa, femur, tibia) | new offsets deg |\n"
                                  "|---|---|---|---|\n" + rows)
        return self._level

    def try_level(self) -> None:
        lv = self.compute_level()
        if lv is None:
            return
        why = checks.check_table(self.robot, "offsets", lv.offsets_deg)
        if why:
            self._say(f"**Not sent:** {why}.")
            return
        if not self.link.connected:
            self._say("**Not connected:** nothing sent.")
            return
        if self._request("set offsets", lambda: self.link.set("offsets", lv.offsets_rad), lv.offsets_deg)[0]:
            self._say("Sent set offsets: the robot runs the leveled offsets now (until it restarts).")

    def save_level(self) -> None:
        from quadsim.common.fileio import write_atomic

        lv = self.compute_level()
        if lv is None:
            return
        out = Path(self.level_file.value.strip() or self.robot_file)
        try:
            write_atomic(out, lv.robot_text)
        except OSError as exc:
            self._say(f"**Not saved:** {out}: {exc.strerror or exc}")
            return
        self._say(f"Wrote `{out}`; next: `quadsim firmware regen --robot {out}`.")

    def compute_trim(self):
        from quadsim.common.errors import InputError

        try:
            text, scale = turn_trim(float(self.trim_commanded.value), float(self.trim_measured.value),
                                    self.variant, self.params_file)
        except InputError as exc:
            self._trim_text = None
            self.trim_out.content = f"**Not computed:** {exc}"
            return None
        self._trim_text = text
        self.trim_out.content = f"new turn_scale: **{scale:g}**"
        return text

    def save_trim(self) -> None:
        from quadsim.common.fileio import write_atomic

        text = self.compute_trim()
        if text is None:
            return
        out = Path(self.trim_file.value.strip())
        try:
            write_atomic(out, text)
        except OSError as exc:
            self._say(f"**Not saved:** {out}: {exc.strerror or exc}")
            return
        self._say(f"Wrote `{out}`; next: `quadsim firmware regen --params {out}`.")

    # ---- replay ----------------------------------------------------------------------------------------
    def open_replay(self, path) -> bool:
        from quadsim.common.errors import InputError

        try:
            rep = load_replay(path)
        except InputError as exc:
            self.replay_info.content = f"**Cannot open:** {exc}"
            return False
        self.show_replay(rep)
        return True

    def show_replay(self, rep) -> None:
        """Put :class:`~.replay.Replay` ``rep`` on the timeline at tick 0, its steps in the step table."""
        self.replay_info.content = f"Opening `{rep.source}`..."
        self.replay = rep
        self.replay_path.value = rep.source
        self.replay_tick.max = rep.n - 1
        self.replay_tick.disabled = False
        self.steps_folder.remove()
        with self.replay_tab, self.server.gui.add_folder("Steps") as folder:
            self.steps_folder = folder
            self.step_buttons = []
            for st, row in zip(rep.steps, rep.step_rows()):
                b = self.server.gui.add_button(row, color="gray")
                b.on_click(lambda _, t=st["start_t_s"]: self.jump_to(t))
                self.step_buttons.append(b)
        self.ghost.show(rep.has_pose)
        self.live.show(False)
        self.replay_tick.value = 0
        self.show_tick(0)
        # Last: a page that sees the summary sees a replay ready to scrub.
        s = rep.summary
        pose = "" if rep.has_pose else " A report folder holds no joint angles: no 3D robot, no slip trails."
        unit = s.get("goal_unit", "")
        self.replay_info.content = (f"`{rep.source}`: {rep.meta.get('gait')} {rep.meta.get('amount')} {unit}, "
                                    f"{rep.n} ticks; achieved {s.get('achieved')} {unit}, least margin "
                                    f"{s.get('min_stability_margin_mm')} mm.{pose}")

    def close_replay(self) -> None:
        for name in list(self._marks):
            self._unmark(name)
        self.ghost.show(False)
        self.live.show(True)

    def _mark(self, name: str, handle) -> None:
        self._marks[name] = handle  # adding a node under a taken name replaces the old one

    def _unmark(self, name: str) -> None:
        h = self._marks.pop(name, None)
        if h is not None:
            h.remove()

    def jump_to(self, t_s: float) -> None:
        k = self.replay.tick_at(t_s)
        self.replay_tick.value = k  # calls show_tick

    def show_tick(self, k: int) -> None:
        rep = self.replay
        if rep is None:
            return
        k = int(np.clip(k, 0, rep.n - 1))
        s = self.server.scene
        poly = rep.support_xy_mm[k] / 1000.0
        colour = rep.margin_colour(k)
        z = 0.002  # just above the grid, so the floor does not hide it
        if len(poly) >= 2:
            closed = np.vstack([poly, poly[:1]]) if len(poly) > 2 else poly
            pts = np.stack([closed[:-1], closed[1:]], axis=1)
            seg = np.concatenate([pts, np.full(pts.shape[:2] + (1,), z)], axis=-1)
            self._mark("support", s.add_line_segments("/replay/marks/support", seg, colour, thickness=0.004))
        else:
            self._unmark("support")
        cx, cy = rep.com_xy_mm[k] / 1000.0
        self._mark("com", s.add_icosphere("/replay/marks/com", 0.007, COM_COLOUR, position=(float(cx), float(cy), z)))
        # Stance feet: where the log has each foot; a report folder only has the polygon's corners (unnamed).
        if rep.foot_xy_mm is not None:
            feet = rep.foot_xy_mm[k] / 1000.0
            marks = [(leg, feet[leg], LEG_COLOURS[leg]) for leg in range(4) if rep.stance[k, leg]]
        else:
            marks = [(i, xy, (90, 90, 90)) for i, xy in enumerate(poly)]
        shown = {i for i, _, _ in marks}
        for i, (fx, fy), c in marks:
            self._mark(f"stance {i}", s.add_icosphere(f"/replay/marks/stance/{i}", 0.008, c,
                                                      position=(float(fx), float(fy), z)))
        for leg in range(4):
            if leg not in shown:
                self._unmark(f"stance {leg}")
        for leg in range(4):
            trail = rep.slip_trail_mm(k, leg) / 1000.0
            if len(trail):
                seg = np.concatenate([trail, np.full(trail.shape[:2] + (1,), z)], axis=-1)
                self._mark(f"slip {leg}", s.add_line_segments(f"/replay/marks/slip/{LEG_NAMES[leg]}", seg,
                                                              LEG_COLOURS[leg], thickness=0.002))
            else:
                self._unmark(f"slip {leg}")
        if rep.has_pose:
            self.ghost.place(rep.base_pos_m[k], rep.base_quat_xyzw[k])
            self.ghost.pose(rep.q_rad[k])
        m = rep.margin_mm[k]
        stance = " ".join(LEG_LABELS[i] for i in range(4) if rep.stance[k, i])
        step = next((st for st in rep.steps if st["start_t_s"] <= rep.t_s[k] <= st["end_t_s"]), None)
        for st, b in zip(rep.steps, self.step_buttons):
            b.color = "blue" if st is step else "gray"
        self.replay_now.content = (f"t = {rep.t_s[k]:.2f} s, tick {k}"
                                   f"{'' if step is None else ', step ' + str(step['index']) + ' (' + step['moving'] + ' moves)'}"
                                   f"; stance feet {stance or 'none'}; support polygon of {len(poly)} feet, margin "
                                   f"{'-' if not np.isfinite(m) else f'{m:+.1f}'} mm")
