"""`telesim-gui calibrate PATH... [--source manual|auto|any] [--csv FILE]`: a study's rates beside
the paper's Table I (core/study/analysis/paper_table.py; docs/assistance.md, "The novice,
calibrated"). Reads the same study files as `analyze`; status 2 for files it cannot read, one
line per problem, never a traceback."""

from __future__ import annotations

from telesim_gui.commands.common import EXIT_OK, bad


def calibrate(args) -> int:
    from telesim_gui.core.study.analysis.paper_table import (
        PAPER_TABLE_COLUMNS,
        format_paper_table,
        paper_rows,
    )
    from telesim_gui.core.study.analysis.scores import participant_scores
    from telesim_gui.core.study.exports import StudyFileError, read_study, write_csv

    try:
        study = read_study(args.paths)
    except StudyFileError as exc:
        return bad(exc.problems)
    scores = participant_scores(study, args.calibrate_source)
    if not scores:
        return bad([f"{', '.join(map(str, args.paths))}: no task phase to compare with the paper"])
    rows, notes = paper_rows(scores)
    for note in notes:
        print(f"note: {note}")
    if not rows:
        return bad(["calibrate: no condition under direct control on baxter or ur3_t42, the paper's robots"])
    print(format_paper_table(rows))
    within = [r.within for r in rows if r.within is not None]
    print(f"within the target: {sum(within)} of {len(within)} (a rate's mean within one of the paper's "
          f"sd of its mean; the share with >= 1 tower within 15 points)")
    if args.calibrate_csv is not None:
        try:
            print(f"wrote {write_csv(args.calibrate_csv, PAPER_TABLE_COLUMNS, (r.cells() for r in rows))}")
        except OSError as exc:
            return bad([f"{args.calibrate_csv}: cannot be written ({exc.strerror})"])
    return EXIT_OK
