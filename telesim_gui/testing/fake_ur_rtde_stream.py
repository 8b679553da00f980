"""The UR controller stand-in of fake_ur_rtde.py (no UR controller nor URSim can run here),
with an RTDE output stream that can go quiet while both sockets stay open: a controller whose
RTDE thread stalls, a switch that drops packets without resetting the connection, a cable pulled
before TCP notices.

What the client library does then is ur_rtde's: RTDEReceiveInterface reads the stream on a
thread of its own into a RobotState, and every getter (getActualQ, getTimestamp, …) answers from
that RobotState — so when packages stop coming, the getters go on returning the last package's
values and isConnected() stays True (src/rtde_receive_interface.cpp, ur_rtde 1.5). getTimestamp()
is that package's controller time (seconds since the controller started): it stops advancing
with them. Without `quiet`, every read is a fresh package, as at 500 Hz. The receive socket
can also drop alone (`drop_receive`).
"""

from __future__ import annotations

import sys
import time

from telesim_gui.testing.fake_ur_rtde import FakeUrController, _Receive, make_modules


class StreamingUrController(FakeUrController):
    def __init__(self, q0, **kwargs) -> None:
        super().__init__(q0, **kwargs)
        self.quiet = False  # the output stream stopped; the sockets did not
        self._started = time.monotonic()
        self._package: tuple[float, list[float]] | None = None  # (controller time, actual q)

    def drop_receive(self) -> None:
        """The receive interface's socket alone goes — ur_rtde's receive thread disconnects it
        when a read throws — and stays down until restore(); the control socket stays up."""
        with self.lock:
            self.reachable = False
            self.links["receive"] = False

    def _last_package(self) -> tuple[float, list[float]]:
        with self.lock:
            if not self.links["receive"]:
                raise RuntimeError("RTDE receive: not connected")
            if not self.quiet or self._package is None:
                self._advance()
                self._package = (time.monotonic() - self._started, [float(v) for v in self.q_actual])
            return self._package

    def actual_q(self) -> list[float]:
        return list(self._last_package()[1])

    def timestamp(self) -> float:
        return self._last_package()[0]


class _StreamReceive(_Receive):
    def getTimestamp(self):
        return self.ctl.timestamp()


def install(monkeypatch, ctl: StreamingUrController) -> None:
    control, receive = make_modules(ctl)
    receive.RTDEReceiveInterface = type("RTDEReceiveInterface", (_StreamReceive,), {"ctl": ctl})
    monkeypatch.setitem(sys.modules, "rtde_control", control)
    monkeypatch.setitem(sys.modules, "rtde_receive", receive)
