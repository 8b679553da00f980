"""`telesim-gui bench`, `bench-gui` and `bench-estop`: the figures the README quotes."""

from __future__ import annotations

import json
import sys

from telesim_gui.commands.common import EXIT_FAILURE, EXIT_OK, bad, load_or_bad


def bench(args) -> int:
    from telesim_gui.core.bench.pipeline_bench import bench as bench_pipeline
    from telesim_gui.core.bench.pipeline_bench import format_bench
    from telesim_gui.core.devices.scripts.trajectories import SCRIPTS

    if not args.rate > 0 or not args.duration > 0:
        return bad(["bench: --rate and --duration must be positive"])
    if args.load < 0:
        return bad(["bench: --load is busy processes per core: 0 or more"])
    scripts = args.scripts.split(",") if args.scripts else None
    unknown = [s for s in scripts or [] if s not in SCRIPTS]
    if unknown:
        return bad([f"bench: --scripts: unknown script(s) {', '.join(unknown)} (built-in: {', '.join(SCRIPTS)})"])
    loaded, code = load_or_bad(args.bench_robot)
    if loaded is None:
        return code
    result = bench_pipeline(loaded, args.rate, args.duration, scripts,
                            progress=None if args.json else (lambda m: print(f"  running {m}…", file=sys.stderr)),
                            record=args.record, load=args.load)
    print(json.dumps(result, indent=2) if args.json else format_bench(result))
    return EXIT_OK


def bench_gui(args) -> int:
    """The window measured (ui/bench_gui.py); with --cameras N, N cameras in its dock recorded by
    the Record button: exit 1 if any of their pictures was not recorded."""
    from telesim_gui.core.devices.scripts.trajectories import SCRIPTS

    if not args.seconds > 0:
        return bad(["bench-gui: --seconds must be positive"])
    if args.cameras < 0:
        return bad(["bench-gui: --cameras must be 0 or more"])
    if args.script not in SCRIPTS:
        return bad([f"bench-gui: --script: unknown script '{args.script}' (built-in: {', '.join(SCRIPTS)})"])
    loaded, code = load_or_bad(args.bench_robot)
    if loaded is None:
        return code
    from telesim_gui.ui.bench_gui import bench_gui as bench_window
    from telesim_gui.ui.bench_gui import format_bench_gui

    ref = str(loaded.path) if loaded.origin == "file" else loaded.label
    try:
        result = bench_window(ref, args.seconds, args.renderer, args.script, cameras=args.cameras,
                              progress=None if args.json else (lambda m: print(f"  {m}…", file=sys.stderr)))
    except RuntimeError as exc:
        return bad([f"bench-gui: {exc}"])
    print(json.dumps(result, indent=2) if args.json else format_bench_gui(result))
    dropped = result.get("cameras", {}).get("dropped", 0)
    if dropped:
        print(f"bench-gui: {dropped} camera picture(s) were not recorded", file=sys.stderr)
    return EXIT_FAILURE if dropped else EXIT_OK


def bench_estop(args) -> int:
    """How fast the E-stop stops the robot, over `--trips` trips (core/bench/estop_bench.py, which
    checks the numbers). It is given .robot (a profile, default ur3_t42), .trips and .json."""
    from telesim_gui.core.config.registry import DEFAULT_PROFILE

    # `telesim-gui --robot R bench-estop` and `bench-estop --robot R` both name the robot; the
    # subcommand's own option wins.
    args.robot = args.estop_robot or args.robot or DEFAULT_PROFILE
    # Imported here, when the command runs: the rest of the command line does not depend on it.
    try:
        from telesim_gui.core.bench.estop_bench import main as bench_estop_main
    except ModuleNotFoundError as exc:
        if exc.name != "telesim_gui.core.bench.estop_bench":
            raise
        print("bench-estop: this build has no E-stop bench (telesim_gui/core/bench/estop_bench.py)",
              file=sys.stderr)
        return EXIT_FAILURE
    return bench_estop_main(args)


def bench_recorder(args) -> int:
    """Does the recorder keep up with a full-rate session (core/bench/recorder_bench.py)? JSON on
    stdout; exit 1 if anything was dropped or the recording failed."""
    import tempfile
    from pathlib import Path

    from telesim_gui.core.bench.recorder_bench import bench_recorder as run_bench

    if not args.seconds > 0 or not args.rate > 0 or args.speed < 0:
        return bad(["bench-recorder: --seconds and --rate must be positive, --speed not negative"])
    with tempfile.TemporaryDirectory() as tmp:
        result = run_bench(args.out or Path(tmp) / "bench.mcap", args.seconds, args.rate, args.speed)
    print(json.dumps(result, indent=2))
    return EXIT_OK if result["dropped"] == 0 and result["error"] is None else EXIT_FAILURE


def bench_record(args) -> int:
    """A recorded session with simulated cameras, and its replay (core/bench/record_bench.py).
    Exit 1 if any value or picture was dropped, or the recording failed."""
    from telesim_gui.core.bench.record_bench import bench_record as run_bench
    from telesim_gui.core.bench.record_bench import format_record_bench
    from telesim_gui.core.devices.camera.camera_set import MAX_CAMERAS
    from telesim_gui.core.rig.plan import RigError

    if not args.seconds > 0 or not args.rate > 0 or not 0 < args.fps <= 120:
        return bad(["bench-record: --seconds and --rate must be positive, --fps in (0, 120]"])
    if not 0 <= args.cameras <= MAX_CAMERAS:
        return bad([f"bench-record: --cameras must be 0 to {MAX_CAMERAS}"])
    if not 1 <= args.quality <= 100 or args.load < 0:
        return bad(["bench-record: --quality is 1 to 100, --load 0 or more busy processes per core"])
    loaded, code = load_or_bad(args.bench_robot)
    if loaded is None:
        return code
    try:
        result = run_bench(loaded, args.cameras, args.seconds, args.rate, args.fps, args.quality, args.load,
                           out=args.out, progress=None if args.json else (lambda m: print(f"  {m}…", file=sys.stderr)))
    except (RigError, RuntimeError, OSError) as exc:
        return bad([f"bench-record: {exc}"])
    print(json.dumps(result, indent=2) if args.json else format_record_bench(result))
    return EXIT_OK if result["dropped"] == 0 and result["recording_error"] is None else EXIT_FAILURE
