"""A Universal Robots arm driven over RTDE with servoJ (the ur_rtde library, SDU Robotics).

servoJ is a streaming command: the controller expects a new target every control period (500 Hz
on e-series, 125 Hz on CB3) and smooths it with `lookahead_time` and `gain`. So the stream has a
thread of its own, paced by the library's initPeriod()/waitPeriod(), that sends the newest
released command every period while the clutch is engaged; the 500 Hz pipeline only drops the
command in a one-slot mailbox and never waits for the network.

Safety rules this file keeps:
- not engaged, E-stop, fault or close() → servoStop() at the next period (≤ 8 ms), close() also
  stopScript() so the robot is left with no program running;
- after any stop that the operator did not ask for with the clutch (E-stop, a refused servoJ, a
  lost connection, a command stream that went silent) streaming starts again only with a new
  engage — a disengaged command, then an engaged one — so the arm never jumps to a target it was
  not following;
- the controller watches this program too: on connect the servo thread arms ur_rtde's RTDE
  watchdog at WATCHDOG_MIN_HZ and kicks it every period, engaged or not. If the thread or the
  whole process dies (killed, frozen, a lost cable) the kicks stop and the controller stops the
  robot and its control script by itself within 1 / WATCHDOG_MIN_HZ = 100 ms of the last kick —
  the servo target is never held by a controller nobody is feeding. Its script stopped, the
  controller refuses servoJ until the output is connected again.
"""

from __future__ import annotations

import threading
import time

import numpy as np

from telesim_gui.core.devices.device_thread import DeviceThread
from telesim_gui.core.devices.driver import DriverContext, Param
from telesim_gui.core.devices.robot_output import JointsWithArrival, RobotOutput
from telesim_gui.core.messages.command import JointCommand

# servoJ's speed and acceleration are ignored by the controller (URScript manual, servoj) but the
# call takes them; these are the values of ur_rtde's own servoJ example.
SERVO_SPEED = 0.5
SERVO_ACCELERATION = 0.5
SERVO_STOP_DECELERATION = 10.0  # rad/s², ur_rtde's default for servoStop(a)
COMMAND_TIMEOUT_S = 0.2  # no new command this long while streaming: the pipeline stopped
# The controller stops the robot if not kicked this often (ur_rtde setWatchdog, whose default this
# is): 100 ms without a kick. Far above the servo rate (one kick per 2 ms at 500 Hz, 8 ms on a
# CB3) so a busy machine does not trip it, short enough that a dead program moves nothing.
WATCHDOG_MIN_HZ = 10.0
JOINTS_STALE_S = 0.5  # reported joints older than this are not shown as the robot's
RECONNECT_EVERY_S = 1.0


class UrRtdeOutput(JointsWithArrival, RobotOutput):
    SCHEME, TITLE = "ur-rtde", "UR robot (RTDE)"
    REQUIRES = ("rtde_control", "rtde_receive")
    INSTALL_HINT = "pip install 'telesim-gui[ur]'"
    PARAMS = (
        Param("host", where="host", help="the robot controller's address"),
        Param("frequency", int, None, help="servoJ rate in Hz (500 e-series, 125 CB3; default from the profile)"),
        Param("lookahead", float, None, help="servoJ lookahead time, 0.03…0.2 s (default from the profile)"),
        Param("gain", float, None, help="servoJ gain, 100…2000 (default from the profile)"),
    )

    @classmethod
    def create(cls, values, context: DriverContext):
        ur = context.profile.outputs.ur_rtde
        pick = {"frequency": ur.frequency_hz, "lookahead": ur.lookahead_time_s, "gain": ur.gain}
        given = {k: (pick[k] if values.get(k) is None else values[k]) for k in pick}
        return cls(values["host"], n_joints=context.profile.dof, **given)

    def __init__(self, host: str, frequency: int = 500, lookahead: float = 0.1, gain: float = 300.0,
                 n_joints: int = 6):
        if not host:
            raise ValueError("ur-rtde: give the robot's address, e.g. ur-rtde://192.168.1.10")
        # The controller's own limits (URScript servoj; RTDE runs at most at 500 Hz): refusing here
        # says which value is wrong instead of a bare RuntimeError from the library at connect.
        if not 1 <= int(frequency) <= 500:
            raise ValueError(f"frequency: {frequency} Hz is outside 1…500 (500 e-series, 125 CB3)")
        if not 0.03 <= float(lookahead) <= 0.2:
            raise ValueError(f"lookahead: {lookahead} s is outside 0.03…0.2")
        if not 100 <= float(gain) <= 2000:
            raise ValueError(f"gain: {gain} is outside 100…2000")
        super().__init__(f"ur-rtde://{host}")
        self.host = host
        self.frequency = int(frequency)
        self.lookahead = float(lookahead)
        self.gain = float(gain)
        self.n_joints = n_joints
        self._command: JointCommand | None = None  # the mailbox: rebinding is atomic
        self._package_stamp: float | None = None  # the controller's time of the last RTDE package
        self._command_at = 0.0
        self._halt_requested = threading.Event()
        self._worker = DeviceThread()
        self._stop = self._worker.stopping  # what the thread waits on
        self._joints: tuple[np.ndarray, float] | None = None  # (q, monotonic time read)
        self._estopped = False  # survives a lost link: a reconnect must not undo the E-stop

    # --- the interface ---

    def connect(self) -> None:
        """Start the servo thread; it connects (which may take seconds) and shows failure in
        status() — this call never blocks on the network."""
        if self._worker.running:
            return
        self._halt_requested.clear()
        self._command = None
        self._estopped = False  # a new connect() is a fresh start (OutputLink's contract)
        self._set_state("disconnected")
        with self._lock:
            self._last_error = None
        self._worker.start(self._run, f"servoJ {self.name}")

    def close(self) -> None:
        self._worker.stop(timeout=3.0)
        self._joints = None
        with self._lock:
            failed = self._state == "error"
        if not failed:  # keep a failure visible after close; close is not a recovery
            self._set_state("disconnected")

    def stop(self) -> None:
        # OutputLink.stop() acts only on a connected link; the E-stop must also hold while this
        # driver is reconnecting, so it is remembered here whatever the state.
        with self._lock:
            self._estopped = True
        self._halt_requested.set()
        super().stop()

    def resume(self) -> None:
        with self._lock:
            self._estopped = False
        super().resume()

    def _deliver(self, command: JointCommand) -> None:
        self._command_at = time.monotonic()
        self._command = command

    def withhold(self) -> None:
        # The servo thread streams the mailbox on its own: emptied, its next period sends
        # servoStop instead of driving the UR on to a target the arm was held away from.
        self._command = None

    def _halt(self) -> None:
        # servoStop is sent by the servo thread at its next period: ur_rtde's interfaces are not
        # safe to call from two threads at once, and the period is at most 8 ms.
        self._halt_requested.set()

    # servoJ streams only while engaged; disengaged, servoStop leaves the UR where it stopped.
    STREAMS_HOLDS = False

    def reported_state(self) -> tuple[np.ndarray, float] | None:
        joints = self._joints
        if joints is None or time.monotonic() - joints[1] > JOINTS_STALE_S:
            return None
        return joints[0].copy(), float(joints[1])

    # --- the servo thread ---

    def _run(self) -> None:
        interfaces = self._open()
        if interfaces is None:
            return
        control, receive = interfaces
        servo = _ServoState()
        try:
            if self._stop.is_set():  # close() came while the constructors were connecting
                return
            if not self._arm_watchdog(control):
                return
            self._set_connected()
            while not self._stop.is_set():
                if not (control.isConnected() and receive.isConnected()):
                    servo.streaming = False
                    servo.latched = True
                    if not self._reconnect(control, receive):
                        return
                    servo.script_stopped = False  # reconnecting uploaded and started it again
                    continue
                t_start = control.initPeriod()
                try:
                    self._kick_watchdog(control, servo)
                    self._read_joints(receive)
                    self._period(control, servo)
                except RuntimeError as exc:  # the library's way of saying the link or script died
                    servo.streaming, servo.latched = False, True
                    self._set_state("error", f"UR controller at {self.host}: {exc}")
                control.waitPeriod(t_start)
        except Exception as exc:  # noqa: BLE001 - a bug here must show in status, not end silently
            self._set_state("error", f"the servo thread for {self.host} failed: {exc!r}")
        finally:
            self._shut(control, receive, servo)

    def _open(self):
        try:
            import rtde_control
            import rtde_receive
        except ImportError as exc:
            self._set_state("error", f"ur_rtde is not installed ({exc}); {self.INSTALL_HINT}")
            return None
        receive = None
        try:
            receive = rtde_receive.RTDEReceiveInterface(self.host, float(self.frequency))
            control = rtde_control.RTDEControlInterface(self.host, float(self.frequency))
        except RuntimeError as exc:
            if receive is not None:  # half a connection is still a socket held open
                receive.disconnect()
            self._set_state("error", f"cannot connect to the UR controller at {self.host}: {exc} "
                                     "(is the robot on, in remote control, and reachable?)")
            return None
        return control, receive

    def _arm_watchdog(self, control) -> bool:
        """Arm the controller's watchdog; without it this output drives nothing (state error)."""
        try:
            armed = control.setWatchdog(WATCHDOG_MIN_HZ)
        except RuntimeError as exc:
            armed, why = False, f": {exc}"
        else:
            why = ""
        if not armed:
            self._set_state("error", f"the UR controller at {self.host} did not arm the RTDE watchdog{why}; "
                                     "nothing is streamed without it")
        return bool(armed)

    def _kick_watchdog(self, control, servo: _ServoState) -> None:
        # Every period, engaged or not: the kicks are the controller's proof that this thread is
        # alive. A refused kick means the control script is no longer running (the watchdog fired
        # after a stall, a protective stop, the pendant): nothing more is streamed.
        if control.kickWatchdog() or servo.script_stopped:
            return
        servo.script_stopped = True
        self._count("watchdog_kicks_refused")
        self._command = None
        self._script_stopped(servo, "stopped its control script (the RTDE watchdog fired, a protective "
                                    "stop, or the program was stopped)")

    def _script_stopped(self, servo: _ServoState, what: str) -> None:
        """The controller's script has stopped: nothing more is delivered (state "error") until
        the stop is cleared on the pendant and the output is connected again."""
        servo.streaming, servo.latched, servo.script_stopped = False, True, True
        self._set_state("error", f"the UR controller at {self.host} {what}: clear it on the pendant, "
                                 "then connect the robot again")

    def _set_connected(self) -> None:
        with self._lock:
            self._state = "stopped" if self._estopped else "connected"

    def _period(self, control, servo: _ServoState) -> None:
        if self._halt_requested.is_set():
            self._halt_requested.clear()
            self._command = None  # a resumed stream must not replay what was released before
            servo.latched = True
            if servo.streaming:
                servo.streaming = False
                control.servoStop(SERVO_STOP_DECELERATION)
            return
        command = self._command
        fresh = command is not None and time.monotonic() - self._command_at <= COMMAND_TIMEOUT_S
        if command is not None and not command.engaged:
            servo.latched = False  # a disengaged command re-arms the stream
        want = fresh and command.engaged and not servo.latched and self.delivering
        if want:
            q = [float(v) for v in command.q]
            if control.servoJ(q, SERVO_SPEED, SERVO_ACCELERATION, 1.0 / self.frequency,
                              self.lookahead, self.gain):
                servo.streaming = True
                return
            # Refused: a protective stop, the program stopped on the pendant, a limit violated,
            # the watchdog fired.
            self._count("servoj_refused")
            self._script_stopped(servo, "refused servoJ (protective stop, the program was stopped, "
                                        "or the RTDE watchdog fired)")
            control.servoStop(SERVO_STOP_DECELERATION)
            return
        if servo.streaming:
            servo.streaming = False
            if command is not None and command.engaged and not fresh:
                self._count("command_timeouts")
                servo.latched = True
            control.servoStop(SERVO_STOP_DECELERATION)

    def _read_joints(self, receive) -> None:
        q = np.asarray(receive.getActualQ(), dtype=float)
        if not (q.shape == (self.n_joints,) and np.all(np.isfinite(q))):
            self._count("bad_joint_readings")
            return
        # ur_rtde answers from its last package even when packages stop coming (and stays
        # "connected"): only a package newer than the last one makes the joints fresh again.
        stamp = getattr(receive, "getTimestamp", None)
        stamp = stamp() if stamp is not None else None
        last = self._package_stamp
        if stamp is not None and last is not None and stamp <= last:
            return
        self._package_stamp = stamp
        self._joints = (q, time.monotonic())

    def _reconnect(self, control, receive) -> bool:
        """Retry until the link is back (True) or close() is called (False)."""
        self._package_stamp = None  # a new connection's package times start afresh
        self._set_state("error", f"lost the connection to the UR controller at {self.host}; reconnecting")
        while not self._stop.wait(RECONNECT_EVERY_S):
            try:
                ok = (receive.isConnected() or receive.reconnect()) and \
                     (control.isConnected() or control.reconnect())
                # A link that stayed up while its script was stopped (the watchdog fired while the
                # other socket was down) needs the script uploaded again before it can be armed.
                if ok and not _program_running(control):
                    ok = control.reconnect()
            except RuntimeError:
                ok = False
            # The controller removed the watchdog when the link went (its script stopped); the
            # reconnected script needs it again before anything is streamed.
            if ok and self._arm_watchdog(control):
                self._count("reconnects")
                self._command = None
                with self._lock:
                    self._last_error = None
                self._set_connected()
                return True
        return False

    def _shut(self, control, receive, servo: _ServoState) -> None:
        # Whatever ended the loop, leave the robot stopped with no program running.
        for step in (lambda: control.servoStop(SERVO_STOP_DECELERATION), control.stopScript,
                     control.disconnect, receive.disconnect):
            try:
                step()
            except RuntimeError as exc:
                self._note_failure(f"closing the link to {self.host}: {exc}")

    def _note_failure(self, message: str) -> None:
        with self._lock:
            self._last_error = message


class _ServoState:
    """What the servo thread knows about its own stream."""

    def __init__(self) -> None:
        self.streaming = False  # servoJ sent last period, so a stop must be sent
        self.latched = False  # waiting for a disengaged command before streaming again
        self.script_stopped = False  # the controller's script is not running: said once, in status


def _program_running(control) -> bool:
    running = getattr(control, "isProgramRunning", None)
    return True if running is None else bool(running())
