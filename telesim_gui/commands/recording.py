"""`telesim-gui recording repair FILE [--out FILE]`: give a recording whose process was killed
(SIGKILL, a crash, a power cut) a fresh summary, so every MCAP tool can seek in it
(core/recording/repair.py does the work; docs/recordings.md says when it is needed).

Exit status: 0 repaired or already complete, 2 a file that is not a recording, cannot be read,
is still being recorded, or cannot be written — one line on stderr naming the file.
"""

from __future__ import annotations

import sys

from telesim_gui.commands.common import EXIT_OK, bad


def recording(args) -> int:
    if args.recording_command == "repair":
        return repair(args.file, getattr(args, "repair_out", None))
    return bad([f"recording: unknown command {args.recording_command!r}"])


def repair(path, out=None) -> int:
    from telesim_gui.core.recording.durable import RecordingBusy
    from telesim_gui.core.recording.reader import RecordingUnreadable
    from telesim_gui.core.recording.repair import repair as repair_file

    try:
        result = repair_file(path, out)
    except RecordingUnreadable as exc:
        return bad([str(exc)])
    except RecordingBusy:
        return bad([f"{path}: is being recorded right now (another process holds it); "
                    "repair it once that recording has ended"])
    except OSError as exc:
        where = out if out is not None else path
        return bad([f"{where}: cannot be written ({exc.strerror or exc}); "
                    + ("write the repaired copy elsewhere with --out FILE" if out is None else "choose another --out")])
    print(result.line(), file=sys.stdout)
    return EXIT_OK
