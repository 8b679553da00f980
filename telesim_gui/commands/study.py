"""`telesim-gui autopilot`, `analyze` and `export`: a study's sessions and files."""

from __future__ import annotations

import sys

from telesim_gui.commands.common import EXIT_OK, bad


def autopilot(args) -> int:
    """Ctrl+C or SIGTERM ends the simulated session there: its journal, exports and recording
    are written out whole, and `autopilot: stopped by …` is said."""
    from telesim_gui.commands.signals import stop_on_signals
    from telesim_gui.core.task.autopilot_command import AutopilotOptions
    from telesim_gui.core.task.autopilot_command import run as run_autopilot

    options = AutopilotOptions(out=args.out, robot=args.autopilot_robot, minutes=args.minutes, speed=args.speed,
                               participant=args.participant, condition=args.condition, record=args.record)
    with stop_on_signals() as stop:
        code = run_autopilot(options, should_stop=stop.is_set)
    if stop.by:
        print(f"autopilot: stopped by {stop.by}", file=sys.stderr)
    return code


def analyze(args) -> int:
    from telesim_gui.core.study.analysis.command import run as run_analyze

    return run_analyze(args.paths, args.out, args.analyze_source)


def export(args) -> int:
    """The journal is only read (read-only media export too); a disk that refuses the files, or
    a journal that cannot be read, is one line naming the folder, and exit 2."""
    from telesim_gui.core.study.export_journal import export_from_journal
    from telesim_gui.core.study.journal import JournalUnreadable, StudyJournal, journal_path

    if not journal_path(args.study).is_file():
        return bad([f"{args.study}: no study journal here (journal.sqlite)"])
    try:
        with StudyJournal.open_to_read(args.study) as journal:
            written = export_from_journal(journal, args.out or args.study, args.export_source)
    except JournalUnreadable as exc:  # a StudyDiskFault is one: the journal's or the export's disk
        return bad([str(exc)])
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK
