"""`telesim-gui autopilot --robot R --out DIR [--minutes M] [--speed X] [--participant ID]
[--condition NAME] [--record FILE]`: a simulated study session, headless, faster than real time
(the command line is read in telesim_gui/cli.py; this is what it does then).

The scripted operator builds towers through the pipeline; the twin's detector logs what happens
(source `auto`) in a study journal in DIR, as the window would; the autopilot's own record of
what it meant to do goes to ground_truth.csv beside the study files, and the two are compared.
With --record, the session also goes to an MCAP file (core/recording), thinned to a modest rate
since the run may go faster than real time: every sample the operator gives, the target, command
and timing at 50 Hz, the cubes at 10 Hz, every logged event.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT = 0, 1, 2
CONTROLLER = "autopilot (scripted operator)"


@dataclass(frozen=True)
class AutopilotOptions:
    """What `telesim-gui autopilot` was asked for (telesim_gui/cli.py reads the command line)."""

    out: Path  # the study folder (journal and exports)
    robot: str | None = None  # a profile name or YAML file; None: the default profile
    minutes: float = 10.0  # simulated task minutes
    speed: float | None = None  # at most this many times real time; None: as fast as it goes
    participant: str = "AUTOPILOT"  # pseudonymous participant ID
    condition: str | None = None  # the condition's name; None: the robot's
    record: Path | None = None  # an MCAP file to record the session to


def _participant(journal, participant_id: str):
    from telesim_gui.core.study.records import Participant

    known = journal.participant(participant_id)
    if known is not None:
        return known
    number = max((p.number for p in journal.participants()), default=0) + 1
    return Participant(participant_id=participant_id, number=number, consent=True)


def run(options: AutopilotOptions, should_stop: Callable[[], bool] = lambda: False) -> int:
    """`should_stop()` True (a SIGTERM, say): the session ends there, its files written out whole."""
    from telesim_gui.core.config.problems import ProfileInvalid
    from telesim_gui.core.config.registry import DEFAULT_PROFILE, load_profile
    from telesim_gui.core.rig.build import open_recorder
    from telesim_gui.core.rig.plan import RigError
    from telesim_gui.core.study.journal import JournalUnreadable, StudyJournal
    from telesim_gui.core.study.journal_faults import from_os_error
    from telesim_gui.core.study.protocol import Condition, Protocol

    if not options.minutes > 0 or (options.speed is not None and not options.speed > 0):
        print("autopilot: --minutes and --speed must be positive", file=sys.stderr)
        return EXIT_BAD_INPUT
    ref = options.robot or DEFAULT_PROFILE
    try:
        loaded = load_profile(ref, deep=False)
    except ProfileInvalid as exc:
        for problem in exc.problems:
            print(problem, file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        options.out.mkdir(parents=True, exist_ok=True)
        journal = StudyJournal.open(options.out)
    except JournalUnreadable as exc:
        print(exc, file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # making the folder: its disk refused (read-only, not there)
        print(from_os_error(exc, options.out), file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        protocol = Protocol(name="autopilot", order="fixed", training_s=0.0, task_s=options.minutes * 60.0,
                            conditions=[Condition(name=options.condition or loaded.label, robot=ref,
                                                  controller=CONTROLLER, source="autopilot")])
        participant = _participant(journal, options.participant)
    except ValueError as exc:
        print(f"autopilot: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    with ExitStack() as stack:  # the recording closes (with its summary) after the journal
        recorder = None
        if options.record:
            try:
                recorder = open_recorder(options.record, {"robot": loaded.label, "source": "autopilot",
                                                          "participant_id": participant.participant_id}, stack)
            except RigError as exc:
                journal.close()
                print(exc.message, file=sys.stderr)
                return EXIT_BAD_INPUT
        with journal:
            try:
                code = _simulate(options, loaded, journal, protocol, participant, recorder, should_stop)
            except JournalUnreadable as exc:  # the study folder's disk failed mid-run (a StudyDiskFault)
                print(exc, file=sys.stderr)
                code = EXIT_BAD_INPUT
    if recorder:
        print(recorder.summary())
        if recorder.error:
            print(f"{options.record}: recording failed: {recorder.error}", file=sys.stderr)
            return EXIT_FAILURE
    return code


def _simulate(options, loaded, journal, protocol, participant, recorder=None, should_stop=lambda: False) -> int:
    from telesim_gui.core.recording.taps import TaskTap, record_study_event
    from telesim_gui.core.study.export_journal import export_fault, export_from_journal
    from telesim_gui.core.study.exports import write_csv
    from telesim_gui.core.study.session import SessionStateError, StudySession
    from telesim_gui.core.task.headless import run_headless

    now = [0.0]
    try:
        session = StudySession(journal, protocol, participant, clock=lambda: now[0])
    except ValueError as exc:
        print(f"autopilot: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    session.start()
    late = [0]

    def log(kind: str, cube: str = "") -> None:
        try:
            event = session.log(kind, cube=cube, source="auto")
        except SessionStateError:
            late[0] += 1  # detected after the phase's time ran out: not part of the task
            return
        if recorder:
            record_study_event(recorder, now[0], event)

    def tick(t: float) -> None:
        now[0] = t
        if int(t * 10) != int((t - 0.01) * 10):
            session.tick()

    print(f"autopilot on {loaded.label}: {options.minutes:g} simulated minute(s)…", file=sys.stderr)
    tap = TaskTap(recorder, loaded.profile.arm.joint_names) if recorder else None
    run = run_headless(loaded, options.minutes * 60.0, speed=options.speed, on_time=tick,
                       on_event=lambda e: log(e.kind, e.cube),
                       on_intent=lambda i: log("reset") if i.kind == "reset" else None, on_step=tap,
                       should_stop=should_stop)
    stopped = should_stop()
    if not stopped:
        now[0] = options.minutes * 60.0
    session.tick()  # the phase ends by itself at zero
    session.close("autopilot run stopped" if stopped else "autopilot run complete")
    written = export_from_journal(journal, options.out, source="auto", session_ids=[session.session_id])
    truth = options.out / "sessions" / session.session_id / "ground_truth.csv"
    try:
        write_csv(truth, ("t_s", "event", "cube"), [(f"{i.t:.3f}", i.kind, i.cube) for i in run.intended])
    except OSError as exc:
        raise export_fault(exc, truth.parent) from None
    for path in [*written, truth]:
        print(f"wrote {path}")
    return _report(loaded, run, late[0])


def _report(loaded, run, late: int) -> int:
    """The summary line; the events that differ from the script, if any (status 1)."""
    from telesim_gui.core.task.headless import compare

    problems = compare(run)
    counts = {k: sum(1 for e in run.detected if e.kind == k) for k in ("pick", "place", "drop", "collapse", "tower")}
    print(f"{loaded.label}: {run.simulated_s / 60:.1f} simulated min in {run.wall_s:.0f} s ({run.speedup:.1f}× real time); "
          f"towers {counts['tower']}, picks {counts['pick']}, places {counts['place']}, drops {counts['drop']}, "
          f"collapses {counts['collapse']}; moves given up {run.gave_up}, holds {run.holds}"
          + (f"; {late} event(s) after the phase ended" if late else ""))
    if problems:
        print("detected events differ from the script:", file=sys.stderr)
        for line in problems:
            print(f"  {line}", file=sys.stderr)
        return EXIT_FAILURE
    print("detected events match the script (every pick, place and tower)")
    return EXIT_OK
