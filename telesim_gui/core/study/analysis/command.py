"""`telesim-gui analyze PATH... --out DIR [--source manual|auto|any]` (shared/specs/interfaces.md).

Exit 0 when every table and figure is written; 2 for bad input (unreadable or inconsistent
study files, an output folder that cannot be written), one line per problem on stderr, naming
the file, and never a traceback.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

EXIT_OK, EXIT_BAD_INPUT = 0, 2


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("paths", nargs="+", type=Path, metavar="PATH",
                        help="export folders (searched below for events.csv, sessions.csv, "
                             "questionnaire.csv) or those CSV files themselves")
    parser.add_argument("--out", required=True, type=Path, metavar="DIR", help="folder for tables and figures")
    # dest of its own: the top-level parser has a --source too (the pose source of the GUI).
    parser.add_argument("--source", dest="analyze_source", choices=("manual", "auto", "any"), default="manual",
                        help="whose events count: the experimenter's where a phase has any, else the "
                             "twin's (manual, default); only the twin's (auto); both (any)")


def run(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    # Imported here: `telesim-gui --help` should not pay for numpy and the study code.
    from telesim_gui.core.study.analysis.run import run_analysis
    from telesim_gui.core.study.exports import StudyFileError
    from telesim_gui.core.study.metrics import FORMULAS_TEXT

    try:
        result = run_analysis(args.paths, args.out, args.analyze_source)
    except StudyFileError as exc:
        for line in exc.problems:
            print(line, file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # the output side: a read-only or full disk, a file where a folder should be
        print(f"{exc.filename or args.out}: cannot be written ({exc.strerror})", file=sys.stderr)
        return EXIT_BAD_INPUT
    for note in result.notes:
        print(f"note: {note}")
    for path in result.written:
        print(f"wrote {path}")
    print(f"rates: {FORMULAS_TEXT}")
    print(f"analyzed {len(result.participants)} participant(s) × {len(result.conditions)} condition(s) "
          f"({', '.join(result.conditions)}) from {len(result.inputs)} file(s), source {result.source}, "
          f"in {time.perf_counter() - started:.2f} s")
    return EXIT_OK
