"""The panel's link to the robot: one :class:`quadsim.link.client.Client`, shared by the GUI's threads.

A URL opens any pyserial port (the robot on USB, ``quadsim serve --pty`` or ``--tcp``); no URL starts
:class:`SimulatedRobot` in this process: :class:`quadsim.link.server.Server` (the C firmware in the loop) on a
TCP port of 127.0.0.1, served from a thread. Angles are servo angles (rad), positions foot x, y, z (mm,
body frame: X right, Y up, Z forward), arrays (4, 3) in leg order RF RB LF LB.
"""
from __future__ import annotations

import threading

import numpy as np

from quadsim.link.client import Client, LinkError

REPLY_TIMEOUT_S = 2.0  # a robot answers in ms, a simulated one on a busy machine in tenths: 2 s of silence is a lost link


class SimulatedRobot:
    """``quadsim serve --tcp 0`` in a thread of this process; :attr:`url` is its socket:// URL."""

    def __init__(self, robot_file=None, variant: str = "thesis", params_file=None):
        from quadsim.link.server import Server, TcpLink  # pybullet loads only when a simulated robot is asked for

        link = TcpLink(0)
        try:
            self.server = Server(link, robot_file=robot_file, variant=variant, params_file=params_file)
        except BaseException:
            link.close()
            raise
        self.url = link.url
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self.server.serve, args=(self._stop.is_set,), daemon=True,
                                        name="quadsim-panel-sim")
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)
        self.server.close()


class RobotLink:
    """The panel's connection: :meth:`connect`, then one request at a time from any thread.

    Every failure of a request is a :class:`quadsim.link.client.LinkError` (a refusal is its subclass
    ``Nak``); after a failure other than a refusal the link counts as lost (:attr:`lost`) until the next
    :meth:`connect`.
    """

    def __init__(self, robot_file=None, variant: str = "thesis", params_file=None,
                 timeout_s: float = REPLY_TIMEOUT_S):
        self.robot_file = robot_file
        self.variant = variant
        self.params_file = params_file
        self.timeout_s = float(timeout_s)
        self.url: str | None = None
        self.lost: str | None = None  # why the link was lost, or None
        self._client: Client | None = None
        self._sim: SimulatedRobot | None = None
        self._lock = threading.RLock()

    @property
    def connected(self) -> bool:
        return self._client is not None and self.lost is None

    @property
    def simulated(self) -> bool:
        return self._sim is not None

    def connect(self, url: str | None) -> str:
        """Open ``url`` (None or "": an in-process simulated robot) and check it answers; returns the URL.
        Raises LinkError (and holds no port) when the port cannot be opened or does not answer."""
        with self._lock:
            self.close()
            url = (url or "").strip() or None
            if url is None:
                self._sim = SimulatedRobot(self.robot_file, self.variant, self.params_file)
                url = self._sim.url
            try:
                client = Client(url, timeout_s=self.timeout_s)
            except LinkError:
                self.close()
                raise
            self._client, self.url, self.lost = client, url, None
            try:
                client.get_joints()  # a port that opens but does not answer is no robot
            except LinkError as exc:
                self.close()
                raise LinkError(f"{url} opened but does not answer: {exc}") from None
            return url

    def close(self) -> None:
        with self._lock:
            if self._client is not None:
                try:
                    self._client.close()
                except Exception:  # a port that vanished (USB pulled) cannot be closed cleanly
                    pass
            self._client = None
            if self._sim is not None:
                self._sim.close()
                self._sim = None

    def call(self, method: str, *args):
        """``Client.<method>(*args)`` under the lock; a lost link raises LinkError without touching the port."""
        from quadsim.link.client import Nak

        with self._lock:
            if self._client is None:
                raise LinkError("not connected")
            if self.lost is not None:
                raise LinkError(f"link lost: {self.lost}")
            try:
                return getattr(self._client, method)(*args)
            except Nak:
                raise
            except LinkError as exc:
                self.lost = str(exc)
                raise
            except Exception as exc:  # pyserial's own errors (a device unplugged) are a lost link too
                self.lost = f"{self.url}: {exc}"
                raise LinkError(self.lost) from None

    def get(self, kind: str) -> np.ndarray:
        return self.call("get", kind)

    def set(self, kind: str, values) -> None:
        self.call("set", kind, np.asarray(values, dtype=float).reshape(4, 3))
