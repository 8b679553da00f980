"""A recorded session laid out on its time axis, for replay: read once, then looked up by time.

`ReplayTimeline.load(path)` reads the channels replay shows (everything but the raw pose
samples, which the commands already answer for) into numpy arrays, and `state_at(t)` finds what
the twin showed at session time t: the last command released at or before t, the last cubes,
robot state, target and hold reason before it. No interpolation: a replayed frame is one the
session really had.

Memory stays bounded by the file: a 10-minute 500 Hz session is ~300k commands, a few MB of
float64 per joint; the arrays grow by doubling while reading (no Python list of floats, which
would cost ~5x as much). A file whose process was killed (no summary) is first repaired in
place (repair.py), so that other tools can seek in it too; a file a crash cut short is read up to
its last whole chunk; either says so in `warning`. A file without a single command is a
ValueError naming the file.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from telesim_gui.core.recording.channels import (
    COMMAND,
    CUBES,
    GRIPPER_STATE,
    LOG,
    ROBOT_STATE,
    STUDY_EVENT,
    TARGET,
    TIMING,
)
from telesim_gui.core.recording.reader import Recorded, Recording, RecordingUnreadable
from telesim_gui.core.recording.repair import mend_for_replay

NO_CUBES: dict = {}  # one object: the window tells a change of cubes by identity
TOPICS = {COMMAND, CUBES, GRIPPER_STATE, LOG, ROBOT_STATE, STUDY_EVENT, TARGET, TIMING}


class _Rows:
    """A growable float64 table: append rows, then `array()` trims it to what was written."""

    def __init__(self, width: int, capacity: int = 4096) -> None:
        self._data = np.empty((capacity, width) if width else capacity)
        self.n = 0

    def append(self, row) -> None:
        if self.n == len(self._data):
            grown = np.empty((2 * len(self._data), *self._data.shape[1:]))
            grown[:self.n] = self._data
            self._data = grown
        self._data[self.n] = row
        self.n += 1

    def array(self) -> np.ndarray:
        return self._data[:self.n].copy()


@dataclass(frozen=True)
class Marker:
    """A study event on the timeline: `kind` is the event (pick, place, note, …)."""

    t: float
    kind: str
    label: str


@dataclass(frozen=True)
class ReplayState:
    """What the twin shows at `t`: the command released at `command_t` (the last at or before t)."""

    t: float
    index: int  # of the command, into ReplayTimeline.command_t
    command_t: float
    q: np.ndarray
    gripper: float
    engaged: bool
    hold_reason: str
    cubes: dict[str, tuple[tuple[float, ...], tuple[float, ...]]]
    robot_q: np.ndarray | None  # what the robot output reported last, if it was recorded
    target: tuple[np.ndarray, np.ndarray] | None  # the TCP target while engaged
    last_event: Marker | None


def _whole(recording: Recording, damage: list[str]) -> Iterator[Recorded]:
    """The recording's messages up to the first one that cannot be decoded (a damaged file,
    not only a cut one); what went wrong is appended to `damage`."""
    records = iter(recording)
    while True:
        try:
            r = next(records)
        except StopIteration:
            return
        except RecordingUnreadable:
            raise
        except (ValueError, KeyError, TypeError) as exc:
            damage.append(f"{type(exc).__name__}: {exc}".splitlines()[0])
            return
        yield r


def _before(times: np.ndarray, t: float) -> int:
    """Index of the last time at or before t; -1 if there is none."""
    return int(np.searchsorted(times, t, side="right")) - 1


def _event_label(event) -> str:
    extra = event.note or event.cube
    return f"{event.event} ({extra})" if extra else event.event


class _Collected:
    """The channels of one recording as they are read, one method per topic, into growable
    tables; finish() hands them to the timeline as arrays."""

    def __init__(self, timeline) -> None:
        self.tl = timeline
        self.commands = self.gripper_cmd = self.engaged = self.robot_q = None
        self.command_t, self.robot_t = _Rows(0), _Rows(0)
        self.target_t, self.target_p, self.target_q = _Rows(0), _Rows(3), _Rows(4)
        self.gripper_t, self.gripper_pos, self.gripper_load = _Rows(0), _Rows(0), _Rows(0)
        self.timing_t, self.cycle_s, self.cube_t = _Rows(0), _Rows(0), _Rows(0)
        # Hold reasons from /log (written on every change, never thinned); the commands' own field
        # stands in for a file without those lines (a recorder that only kept commands).
        self.log_holds: list[tuple[float, str]] = []
        self.command_holds: list[tuple[float, str]] = []
        self.takes = {COMMAND: self.command, TIMING: self.timing, TARGET: self.target,
                      ROBOT_STATE: self.robot_state, GRIPPER_STATE: self.gripper_state,
                      CUBES: self.cubes, LOG: self.log, STUDY_EVENT: self.study_event}

    def command(self, r) -> None:
        v = r.value
        if self.commands is None:
            self.tl.joint_names = v.joint_names
            self.commands, self.gripper_cmd, self.engaged = _Rows(len(v.q)), _Rows(0), _Rows(0)
        if len(v.q) != self.commands._data.shape[1]:
            return  # a command of another arm: not this replay's (never written so far)
        self.command_t.append(v.t)
        self.commands.append(v.q)
        self.gripper_cmd.append(v.gripper.position)
        self.engaged.append(v.engaged)
        if not self.command_holds or self.command_holds[-1][1] != v.hold_reason:
            self.command_holds.append((v.t, v.hold_reason))

    def timing(self, r) -> None:
        self.timing_t.append(r.value.t)
        self.cycle_s.append(r.value.cycle_s)

    def target(self, r) -> None:
        self.target_t.append(r.t)
        self.target_p.append(r.value.position)
        self.target_q.append(r.value.orientation)

    def robot_state(self, r) -> None:
        v = r.value
        if self.robot_q is None:
            self.robot_q, self.tl.robot_output = _Rows(len(v.positions)), v.output
        if len(v.positions) == self.robot_q._data.shape[1]:
            self.robot_t.append(v.t)
            self.robot_q.append(v.positions)

    def gripper_state(self, r) -> None:
        v = r.value
        self.gripper_t.append(v.t)
        self.gripper_pos.append(np.nan if v.position is None else v.position)
        self.gripper_load.append(np.nan if v.load_pct is None else v.load_pct)

    def cubes(self, r) -> None:
        self.cube_t.append(r.t)
        self.tl.cube_poses.append(r.value.poses)

    def log(self, r) -> None:
        if r.value.name == "pipeline":
            self.log_holds.append((r.t, r.value.message))

    def study_event(self, r) -> None:
        if not r.value.undone:
            self.tl.markers.append(Marker(r.t, r.value.event, _event_label(r.value)))

    def finish(self) -> None:
        tl = self.tl
        if self.commands is None or self.command_t.n == 0:
            raise ValueError(f"{tl.path}: no commands recorded: nothing to replay")
        tl.command_t, tl.command_q = self.command_t.array(), self.commands.array()
        tl.command_gripper, tl.command_engaged = self.gripper_cmd.array(), self.engaged.array().astype(bool)
        if self.robot_q is not None:
            tl.robot_t, tl.robot_q = self.robot_t.array(), self.robot_q.array()
        tl.target_t, tl.target_p, tl.target_q = self.target_t.array(), self.target_p.array(), self.target_q.array()
        tl.gripper_t, tl.gripper_position = self.gripper_t.array(), self.gripper_pos.array()
        tl.gripper_load = self.gripper_load.array()
        tl.timing_t, tl.cycle_s = self.timing_t.array(), self.cycle_s.array()
        tl.cube_t = self.cube_t.array()
        holds = self.log_holds or self.command_holds
        tl.hold_t = np.array([t for t, _ in holds], float)
        tl.hold_reasons = [reason for _, reason in holds]
        tl.markers.sort(key=lambda m: m.t)
        tl.marker_t = np.array([m.t for m in tl.markers], float)


class ReplayTimeline:
    """The arrays of one recording; build with `load`. Times are session times, s."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.metadata: dict[str, str] = {}
        self.warning: str | None = None
        self.joint_names: tuple[str, ...] = ()
        self.command_t = self.command_q = self.command_gripper = self.command_engaged = np.empty(0)
        self.robot_t = self.robot_q = np.empty(0)
        self.robot_output = ""
        self.target_t = self.target_p = self.target_q = np.empty(0)
        self.gripper_t = self.gripper_position = self.gripper_load = np.empty(0)
        self.timing_t = self.cycle_s = np.empty(0)
        self.cube_t = np.empty(0)
        self.cube_poses: list[dict] = []
        self.hold_t = np.empty(0)
        self.hold_reasons: list[str] = []
        self.markers: list[Marker] = []
        self.marker_t = np.empty(0)

    # --- reading ------------------------------------------------------------------------------
    @classmethod
    def load(cls, path: Path | str) -> ReplayTimeline:
        """Read the recording once. Raises RecordingUnreadable (a ValueError) for a file that is
        not a recording and ValueError for one that holds no command."""
        self = cls(Path(path))
        mended = mend_for_replay(self.path)  # a killed session's file gets its summary first
        recording = Recording(self.path, TOPICS)
        collected, damage = _Collected(self), []
        for r in _whole(recording, damage):
            take = collected.takes.get(r.topic)
            if take is not None:
                take(r)
        self.metadata = dict(recording.metadata)
        collected.finish()
        self._sorted()
        if damage:
            self.warning = (f"{self.path}: a damaged message after {self.end:.1f} s ({damage[0]}); "
                            f"replaying the {self.duration:.1f} s before it")
        elif mended:
            self.warning = mended
        elif not recording.complete:
            self.warning = (f"{self.path}: the recording ends early (cut short by a crash?); "
                            f"replaying the {self.duration:.1f} s that could be read")
        return self

    def _sorted(self) -> None:
        """Each channel in time order: the writer keeps call order, which a thread may have
        interleaved by a cycle; searchsorted needs them sorted."""
        for times, *columns in ((self.command_t, "command_q", "command_gripper", "command_engaged"),
                                (self.robot_t, "robot_q"), (self.target_t, "target_p", "target_q"),
                                (self.gripper_t, "gripper_position", "gripper_load"),
                                (self.timing_t, "cycle_s")):
            if len(times) and np.any(np.diff(times) < 0):
                order = np.argsort(times, kind="stable")
                for name in columns:
                    setattr(self, name, getattr(self, name)[order])
                times[:] = times[order]

    # --- looking up ---------------------------------------------------------------------------
    @property
    def start(self) -> float:
        return float(self.command_t[0])

    @property
    def end(self) -> float:
        return float(self.command_t[-1])

    @property
    def duration(self) -> float:
        return self.end - self.start

    @property
    def robot(self) -> str | None:
        """The profile the session ran (the label `run --record` and `autopilot --record` write)."""
        return self.metadata.get("robot") or None

    def clamp(self, t: float) -> float:
        return min(max(float(t), self.start), self.end)

    def state_at(self, t: float) -> ReplayState:
        i = max(_before(self.command_t, t), 0)  # before the first command: the first one
        cube_i = _before(self.cube_t, t)  # none yet: the twin's own starting cubes
        robot_i = _before(self.robot_t, t)
        hold_i = _before(self.hold_t, t)
        engaged = bool(self.command_engaged[i])
        target_i = _before(self.target_t, t)
        event_i = _before(self.marker_t, t)
        return ReplayState(
            t=float(t), index=i, command_t=float(self.command_t[i]), q=self.command_q[i],
            gripper=float(self.command_gripper[i]), engaged=engaged,
            hold_reason=self.hold_reasons[hold_i] if hold_i >= 0 else "",
            cubes=self.cube_poses[cube_i] if cube_i >= 0 else NO_CUBES,
            robot_q=self.robot_q[robot_i] if robot_i >= 0 else None,
            target=(self.target_p[target_i], self.target_q[target_i]) if engaged and target_i >= 0 else None,
            last_event=self.markers[event_i] if event_i >= 0 else None)

    def window(self, t0: float, t1: float, max_points: int = 600,
               fk: Callable[[np.ndarray], np.ndarray] | None = None) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """The plotted traces between t0 and t1, at most ~max_points each: {name: (t, values)}.
        joints: (t, N x J rad); gripper (command, profile units); gripper_reported, gripper_load;
        cycle_ms; and with `fk` (joints -> TCP position, in the target's frame) tcp_error_mm:
        how far the commanded TCP was from the target, NaN while not engaged. Every n-th
        command for the joints (they are smooth); the largest of each bucket for the cycle
        time (a one-cycle spike is what the eye looks for)."""
        out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        a, b = np.searchsorted(self.command_t, [t0, t1])
        step = max(1, int(np.ceil((b - a) / max_points)))
        t, q = self.command_t[a:b:step], self.command_q[a:b:step]
        out["joints"] = (t, q)
        out["gripper"] = (t, self.command_gripper[a:b:step])
        if fk is not None:
            out["tcp_error_mm"] = (t, self._tcp_error_mm(t, q, self.command_engaged[a:b:step], fk))
        a, b = np.searchsorted(self.gripper_t, [t0, t1])
        out["gripper_reported"] = (self.gripper_t[a:b], self.gripper_position[a:b])
        out["gripper_load"] = (self.gripper_t[a:b], self.gripper_load[a:b])
        a, b = np.searchsorted(self.timing_t, [t0, t1])
        n = max(1, int(np.ceil((b - a) / max_points)))
        t, v = self.timing_t[a:b], self.cycle_s[a:b] * 1000
        if n > 1 and len(t) >= n:
            cut = len(t) - len(t) % n
            t, v = t[:cut][n - 1::n], v[:cut].reshape(-1, n).max(axis=1)
        out["cycle_ms"] = (t, v)
        return out

    def _tcp_error_mm(self, t: np.ndarray, q: np.ndarray, engaged: np.ndarray, fk) -> np.ndarray:
        """The distance from each command's TCP to the target it was released for (the last
        target recorded at or before it; the recorder writes one only when it changes)."""
        error = np.full(len(t), np.nan)
        which = np.searchsorted(self.target_t, t, side="right") - 1
        for k in np.flatnonzero(engaged & (which >= 0)):
            error[k] = np.linalg.norm(np.asarray(fk(q[k])) - self.target_p[which[k]]) * 1000
        return error
