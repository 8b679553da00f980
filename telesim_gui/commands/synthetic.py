"""`telesim-gui synthetic-study DIR`: a synthetic study's CSV files, to try `analyze` on before
the first participant (core/study/analysis/synthetic.py; docs/study-metrics.md)."""

from __future__ import annotations

from telesim_gui.commands.common import EXIT_OK, bad


def synthetic_study(args) -> int:
    from telesim_gui.core.study.analysis.synthetic import write_synthetic_study

    if args.participants < 1:
        return bad(["synthetic-study: --participants must be at least 1"])
    try:
        written = write_synthetic_study(args.out, args.participants, args.seed)
    except OSError as exc:
        return bad([f"{args.out}: cannot be written ({exc.strerror})"])
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK
