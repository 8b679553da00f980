"""`telesim-gui autopilot --robot R --out DIR [--minutes M] [--speed X] [--participant ID]
[--condition NAME] [--record FILE]`: a simulated study session, headless, faster than real time.

The scripted operator builds towers through the pipeline; the twin's detector logs what happens
(source `auto`) in a study journal in DIR, as the window would; the autopilot's own record of
what it meant to do goes to ground_truth.csv beside the study files, and the two are compared.
With --record, the session also goes to an MCAP file (core/recording), thinned to a modest rate
since the run may go faster than real time: every sample the operator gives, the target, command
and timing at 50 Hz, the cubes at 10 Hz, every logged event.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT = 0, 1, 2
CONTROLLER = "autopilot (scripted operator)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", dest="autopilot_robot", default=None, help="profile name or YAML file")
    parser.add_argument("--out", required=True, type=Path, metavar="DIR", help="study folder (journal and exports)")
    parser.add_argument("--minutes", type=float, default=10.0, help="simulated task minutes (default 10)")
    parser.add_argument("--speed", type=float, default=None,
                        help="at most this many times real time (default: as fast as the machine goes)")
    parser.add_argument("--participant", default="AUTOPILOT", help="pseudonymous participant ID")
    parser.add_argument("--condition", default=None, help="condition name (default: the robot's)")
    parser.add_argument("--record", type=Path, metavar="FILE",
                        help="record samples, commands, target, events and cubes to this MCAP file")


def _participant(journal, participant_id: str):
    from telesim_gui.core.study.records import Participant

    known = journal.participant(participant_id)
    if known is not None:
        return known
    number = max((p.number for p in journal.participants()), default=0) + 1
    return Participant(participant_id=participant_id, number=number, consent=True)


def run(args: argparse.Namespace) -> int:
    from telesim_gui.core.config.problems import ProfileInvalid
    from telesim_gui.core.config.registry import DEFAULT_PROFILE, load_profile
    from telesim_gui.core.study.journal import JournalUnreadable, StudyJournal
    from telesim_gui.core.study.protocol import Condition, Protocol

    if not args.minutes > 0 or (args.speed is not None and not args.speed > 0):
        print("autopilot: --minutes and --speed must be positive", file=sys.stderr)
        return EXIT_BAD_INPUT
    ref = args.autopilot_robot or DEFAULT_PROFILE
    try:
        loaded = load_profile(ref, deep=False)
    except ProfileInvalid as exc:
        for problem in exc.problems:
            print(problem, file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        journal = StudyJournal.open(args.out)
    except JournalUnreadable as exc:
        print(exc, file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        print(f"{args.out}: cannot be written ({exc.strerror})", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        protocol = Protocol(name="autopilot", order="fixed", training_s=0.0, task_s=args.minutes * 60.0,
                            conditions=[Condition(name=args.condition or loaded.label, robot=ref,
                                                  controller=CONTROLLER, source="autopilot")])
        participant = _participant(journal, args.participant)
    except ValueError as exc:
        print(f"autopilot: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    recorder = None
    if args.record:
        from telesim_gui.core.recording.recorder import SessionRecorder

        try:
            recorder = SessionRecorder(args.record, {"robot": loaded.label, "source": "autopilot",
                                                     "participant_id": participant.participant_id})
        except OSError as exc:
            journal.close()
            print(f"{args.record}: cannot be written ({exc.strerror})", file=sys.stderr)
            return EXIT_BAD_INPUT
    with journal:
        try:
            code = _simulate(args, loaded, journal, protocol, participant, recorder)
        finally:
            if recorder:
                recorder.close()
    if recorder:
        print(recorder.summary())
        if recorder.error:
            print(f"{args.record}: recording failed: {recorder.error}", file=sys.stderr)
            return EXIT_FAILURE
    return code


def _simulate(args, loaded, journal, protocol, participant, recorder=None) -> int:
    from telesim_gui.core.recording.taps import TaskTap, record_study_event
    from telesim_gui.core.study.export_journal import export_from_journal
    from telesim_gui.core.study.exports import write_csv
    from telesim_gui.core.study.session import SessionStateError, StudySession
    from telesim_gui.core.task.headless import compare, run_headless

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

    print(f"autopilot on {loaded.label}: {args.minutes:g} simulated minute(s)…", file=sys.stderr)
    tap = TaskTap(recorder, loaded.profile.arm.joint_names) if recorder else None
    run = run_headless(loaded, args.minutes * 60.0, speed=args.speed, on_time=tick,
                       on_event=lambda e: log(e.kind, e.cube),
                       on_intent=lambda i: log("reset") if i.kind == "reset" else None, on_step=tap)
    now[0] = args.minutes * 60.0
    session.tick()  # the phase ends by itself at zero
    session.close("autopilot run complete")
    written = export_from_journal(journal, args.out, source="auto", session_ids=[session.session_id])
    truth = args.out / "sessions" / session.session_id / "ground_truth.csv"
    write_csv(truth, ("t_s", "event", "cube"), [(f"{i.t:.3f}", i.kind, i.cube) for i in run.intended])
    problems = compare(run)
    counts = {k: sum(1 for e in run.detected if e.kind == k) for k in ("pick", "place", "drop", "collapse", "tower")}
    for path in [*written, truth]:
        print(f"wrote {path}")
    print(f"{loaded.label}: {run.simulated_s / 60:.1f} simulated min in {run.wall_s:.0f} s ({run.speedup:.1f}× real time); "
          f"towers {counts['tower']}, picks {counts['pick']}, places {counts['place']}, drops {counts['drop']}, "
          f"collapses {counts['collapse']}; moves given up {run.gave_up}, holds {run.holds}"
          + (f"; {late[0]} event(s) after the phase ended" if late[0] else ""))
    if problems:
        print("detected events differ from the script:", file=sys.stderr)
        for line in problems:
            print(f"  {line}", file=sys.stderr)
        return EXIT_FAILURE
    print("detected events match the script (every pick, place and tower)")
    return EXIT_OK
