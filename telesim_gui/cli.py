"""The `telesim-gui` command line (shared/specs/interfaces.md).

Exit status: 0 success, 1 a failure while running, 2 bad input — one line per problem on
stderr, naming the file and the field, and never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from telesim_gui import __version__

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT = 0, 1, 2


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="telesim-gui", description="Teleoperate a robot arm through its digital twin.")
    parser.add_argument("--version", action="version", version=f"telesim-gui {__version__}")
    parser.add_argument("--robot", default=None, help="profile name (ur3_t42, baxter, baxter:left) or YAML file")
    parser.add_argument("--renderer", choices=("auto", "gl", "egl", "tiny"), default="auto",
                        help="twin renderer: OpenGL, else the EGL plugin, else TinyRenderer (auto), or force one")
    parser.add_argument("--screenshot", type=Path, metavar="PNG",
                        help="open the window, save a screenshot once the twin is drawn, and exit")
    parser.add_argument("--quit-after", type=float, metavar="S", help="close the window after S seconds")
    parser.add_argument("--source", dest="gui_source", metavar="SRC",
                        help="pose source to connect at start (default: the virtual controller)")
    parser.add_argument("--output", dest="gui_output", metavar="OUT", help="robot output (default: twin only)")
    parser.add_argument("--gripper", dest="gui_gripper", metavar="G", help="gripper (default: simulated)")
    sub = parser.add_subparsers(dest="command")

    sub.add_parser("robots", help="list robot profiles")
    run = sub.add_parser("run", help="drive the twin from a pose source through the safety pipeline")
    run.add_argument("--headless", action="store_true", help="no window (the only mode of `run` so far)")
    run.add_argument("--robot", dest="run_robot", default=None, help="profile name or YAML file")
    run.add_argument("--source", required=True, help="script:NAME, udp://HOST:PORT?id=ID or replay:FILE (a recording)")
    run.add_argument("--output", default="twin", help="twin (default), ros://HOST:PORT?… or ur-rtde://HOST")
    run.add_argument("--gripper", default="sim", help="sim (default), t42:PORT, t42:auto or ros://HOST:PORT")
    run.add_argument("--duration", type=float, help="seconds (default: until Ctrl+C)")
    run.add_argument("--rate", type=float, default=500.0, help="pipeline rate, Hz")
    run.add_argument("--commands-csv", type=Path, help="write every released command here")
    run.add_argument("--record", type=Path, metavar="FILE",
                     help="record samples, target, commands and timing to this MCAP file")
    bench = sub.add_parser("bench", help="benchmark the pipeline on every built-in script")
    bench.add_argument("--robot", dest="bench_robot", default=None)
    bench.add_argument("--rate", type=float, default=500.0)
    bench.add_argument("--duration", type=float, default=10.0, help="seconds per script")
    bench.add_argument("--scripts", help="comma-separated subset of the built-in scripts")
    bench.add_argument("--json", action="store_true")
    bench_gui = sub.add_parser("bench-gui", help="benchmark the window, renderer and pipeline running together")
    bench_gui.add_argument("--robot", dest="bench_robot", default=None)
    bench_gui.add_argument("--seconds", type=float, default=20.0)
    bench_gui.add_argument("--script", default="figure8", help="built-in script driving the pipeline")
    bench_gui.add_argument("--json", action="store_true")
    from telesim_gui.core.study.analysis import command as analyze_command
    from telesim_gui.core.task import autopilot_command

    autopilot_command.add_arguments(sub.add_parser(
        "autopilot", help="a simulated study session: a scripted operator builds towers, headless"))
    analyze_command.add_arguments(sub.add_parser(
        "analyze", help="the study's tables and figures (Table I, towers, SEQ, Wilcoxon) from its CSV files"))
    export = sub.add_parser("export", help="write events.csv, sessions.csv, questionnaire.csv from a study journal")
    export.add_argument("study", type=Path, metavar="STUDY_DIR", help="the study folder (holds journal.sqlite)")
    export.add_argument("--out", type=Path, metavar="DIR", help="where to write (default: the study folder)")
    export.add_argument("--source", dest="export_source", choices=("manual", "auto", "any"), default="manual",
                        help="whose events sessions.csv counts (events.csv always has both)")
    replay = sub.add_parser("replay", help="look back at a recorded session: the twin, a timeline, events, plots")
    replay.add_argument("recording", type=Path, metavar="FILE", help="a session recording (.mcap)")
    replay.add_argument("--quit-after", dest="replay_quit_after", type=float, metavar="S",
                        help="close the window after S seconds")
    replay.add_argument("--screenshot", dest="replay_screenshot", type=Path, metavar="PNG",
                        help="save a screenshot once the twin is drawn, and exit")
    replay.add_argument("--play", action="store_true", help="start playing at once")
    replay.add_argument("--robot", dest="replay_robot", help="show it on this profile, not the one it names")
    robot = sub.add_parser("robot", help="check or create a robot profile")
    robot_sub = robot.add_subparsers(dest="robot_command", required=True)
    check = robot_sub.add_parser("check", help="validate a profile and report what the arm can reach")
    check.add_argument("ref", metavar="NAME|FILE")
    check.add_argument("--json", action="store_true")
    new = robot_sub.add_parser("new", help="draft a working profile for a fixed-base arm URDF")
    new.add_argument("--urdf", required=True, type=Path)
    new.add_argument("--tcp-link", required=True)
    new.add_argument("--base-link")
    new.add_argument("--name")
    new.add_argument("--out", type=Path, help="where to write it (default: your user profile folder)")
    return parser


def _bad(lines) -> int:
    for line in lines:
        print(line, file=sys.stderr)
    return EXIT_BAD_INPUT


def cmd_robots(_args) -> int:
    from telesim_gui.core.config.loader import parse_profile
    from telesim_gui.core.config.problems import ProfileInvalid
    from telesim_gui.core.config.registry import list_profiles

    rows = []
    for entry in list_profiles():
        for variant in (None, *entry.variants):
            label = entry.name if variant is None else f"{entry.name}:{variant}"
            try:
                prof = parse_profile(entry.path, variant)
                dof, model = str(prof.dof), prof.model.urdf
            except ProfileInvalid as exc:
                dof, model = "-", f"invalid: {len(exc.problems)} problem(s), see `telesim-gui robot check {label}`"
            origin = entry.origin + (" (overrides built-in)" if entry.shadows_builtin else "")
            rows.append((label, dof, model, f"{entry.path} [{origin}]"))
    header = ("NAME", "DOF", "MODEL", "FILE")
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(3)]
    for row in [header, *rows]:
        print(f"{row[0]:{widths[0]}}  {row[1]:{widths[1]}}  {row[2]:{widths[2]}}  {row[3]}")
    return EXIT_OK


def cmd_robot_check(args) -> int:
    from telesim_gui.core.onboarding.check import check_profile, format_report

    report = check_profile(args.ref)
    if args.json:
        print(json.dumps(report.to_dict(), indent=2))
    if not report.valid:
        return _bad(report.problems)
    if not args.json:
        print(format_report(report))
    return EXIT_OK


def cmd_robot_new(args) -> int:
    from telesim_gui.core import paths
    from telesim_gui.core.config.problems import ProfileInvalid
    from telesim_gui.core.config.yaml_io import dump_yaml
    from telesim_gui.core.onboarding.new_profile import new_profile

    try:
        draft = new_profile(args.urdf.expanduser(), args.tcp_link, args.base_link, args.name)
    except ProfileInvalid as exc:
        return _bad(str(p) for p in exc.problems)
    except ValueError as exc:
        return _bad([f"{args.urdf}: {exc}"])
    out = args.out or paths.user_robots_dir() / f"{draft['name']}.yaml"
    header = (f"# Drafted by telesim-gui {__version__} from {args.urdf.name}; check it with\n"
              f"#   telesim-gui robot check {out}\n")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(dump_yaml(draft, header), encoding="utf-8")
    except OSError as exc:
        return _bad([f"{out}: cannot be written ({exc.strerror})"])
    print(f"wrote {out}")
    return EXIT_OK


def _load_or_bad(ref):
    from telesim_gui.core.config.problems import ProfileInvalid
    from telesim_gui.core.config.registry import DEFAULT_PROFILE, load_profile

    try:
        return load_profile(ref or DEFAULT_PROFILE, deep=False), None
    except ProfileInvalid as exc:
        return None, _bad(str(p) for p in exc.problems)


def cmd_run(args) -> int:
    if not args.headless:
        return _bad(["run: only --headless is available so far; the window is `telesim-gui` itself"])
    if not args.rate > 0 or (args.duration is not None and not args.duration > 0):
        return _bad(["run: --rate and --duration must be positive"])
    loaded, code = _load_or_bad(args.run_robot)
    if loaded is None:
        return code
    from telesim_gui.core.devices.sources import open_source
    from telesim_gui.core.motion.command_log import CommandCsvWriter
    from telesim_gui.core.motion.pipeline import MotionPipeline, PipelineSettings
    from telesim_gui.core.motion.runner import PipelineRunner

    pipeline = MotionPipeline(loaded, PipelineSettings(rate_hz=args.rate))
    try:
        source = open_source(args.source, loaded.profile, pipeline.kin.tcp_pose(pipeline.kin.home))
    except ValueError as exc:
        pipeline.close()
        return _bad([f"--source: {exc}"])
    outputs, code = _open_outputs(args, loaded, pipeline)
    if outputs is None:
        pipeline.close()
        return code
    from telesim_gui.core.teleop.robot_feed import RobotFeed

    sinks, writer = [RobotFeed(pipeline, *outputs)], None
    if args.commands_csv:
        try:
            writer = CommandCsvWriter(args.commands_csv, loaded.profile.arm.joint_names)
        except OSError as exc:
            pipeline.close()
            return _bad([f"{args.commands_csv}: cannot be written ({exc.strerror})"])
        sinks.append(writer)
    recorder = None
    if args.record:
        from telesim_gui.core.recording.recorder import SessionRecorder
        from telesim_gui.core.recording.taps import runner_sink

        try:
            recorder = SessionRecorder(args.record, {"robot": loaded.label, "source": args.source})
        except OSError as exc:
            pipeline.close()
            if writer:
                writer.close()
            return _bad([f"{args.record}: cannot be written ({exc.strerror})"])
    runner = PipelineRunner(pipeline, source, sinks)
    if recorder:
        runner.sinks.append(runner_sink(recorder, pipeline, lambda: runner.source.latest(), feed=sinks[0]))
    try:
        source.connect()
    except OSError as exc:
        pipeline.close()
        if recorder:
            recorder.close()
        print(f"{args.source}: cannot be opened ({exc})", file=sys.stderr)
        return EXIT_FAILURE
    try:
        runner.run_for(args.duration if args.duration else float("inf"))
    except KeyboardInterrupt:
        runner.stop()
    finally:
        source.close()
        for device in outputs:
            device.close()
        if writer:
            writer.close()
        if recorder:
            recorder.close()
    c = pipeline.counters
    rejected = {k: v for k, v in pipeline.guard.counts.items() if v and k != "jump"}
    print(f"{loaded.label}: {runner.cycles} commands at {runner.rate_hz:.1f} Hz from {args.source}; "
          f"holds {c.holds}, jumps {c.jumps}, watchdog {c.watchdog_trips}, rejected {sum(rejected.values())}"
          + (f" ({', '.join(f'{k} {v}' for k, v in rejected.items())})" if rejected else "")
          + (f"; wrote {writer.rows} rows to {args.commands_csv}" if writer else ""))
    print(f"loop: {runner.scheduling}")
    if recorder:
        print(recorder.summary())
    pipeline.close()
    if recorder and recorder.error:
        print(f"{args.record}: recording failed: {recorder.error}", file=sys.stderr)
        return EXIT_FAILURE
    if runner.error:
        print(f"the pipeline stopped: {runner.error}", file=sys.stderr)
        return EXIT_FAILURE
    return EXIT_OK


def _open_outputs(args, loaded, pipeline):
    """(robot, gripper), built from --output and --gripper and connected; or (None, exit code)."""
    from telesim_gui.core.devices.driver import DriverContext
    from telesim_gui.core.devices.registry import open_driver

    context = DriverContext(loaded.profile, pipeline.kin.tcp_pose(pipeline.kin.home))
    opened = []
    for kind, flag, spec in (("output", "--output", args.output), ("gripper", "--gripper", args.gripper)):
        try:
            device = open_driver(kind, spec, context)
        except ValueError as exc:
            for d in opened:
                d.close()
            return None, _bad([f"{flag}: {exc}"])
        try:
            device.connect()
        except Exception as exc:  # noqa: BLE001 - a device that cannot open is a message
            for d in (*opened, device):
                d.close()
            print(f"{flag} {spec}: cannot be opened ({device.status().last_error or exc})", file=sys.stderr)
            return None, EXIT_FAILURE
        opened.append(device)
    return tuple(opened), None


def cmd_bench(args) -> int:
    from telesim_gui.core.bench.pipeline_bench import bench, format_bench
    from telesim_gui.core.motion.scripts import SCRIPTS

    if not args.rate > 0 or not args.duration > 0:
        return _bad(["bench: --rate and --duration must be positive"])
    scripts = args.scripts.split(",") if args.scripts else None
    unknown = [s for s in scripts or [] if s not in SCRIPTS]
    if unknown:
        return _bad([f"bench: --scripts: unknown script(s) {', '.join(unknown)} (built-in: {', '.join(SCRIPTS)})"])
    loaded, code = _load_or_bad(args.bench_robot)
    if loaded is None:
        return code
    result = bench(loaded, args.rate, args.duration, scripts,
                   progress=None if args.json else (lambda m: print(f"  running {m}…", file=sys.stderr)))
    print(json.dumps(result, indent=2) if args.json else format_bench(result))
    return EXIT_OK


def cmd_bench_gui(args) -> int:
    from telesim_gui.core.motion.scripts import SCRIPTS

    if not args.seconds > 0:
        return _bad(["bench-gui: --seconds must be positive"])
    if args.script not in SCRIPTS:
        return _bad([f"bench-gui: --script: unknown script '{args.script}' (built-in: {', '.join(SCRIPTS)})"])
    loaded, code = _load_or_bad(args.bench_robot)
    if loaded is None:
        return code
    from telesim_gui.ui.bench_gui import bench_gui, format_bench_gui

    ref = str(loaded.path) if loaded.origin == "file" else loaded.label
    try:
        result = bench_gui(ref, args.seconds, args.renderer, args.script,
                           progress=None if args.json else (lambda m: print(f"  {m}…", file=sys.stderr)))
    except RuntimeError as exc:
        return _bad([f"bench-gui: {exc}"])
    print(json.dumps(result, indent=2) if args.json else format_bench_gui(result))
    return EXIT_OK


def cmd_export(args) -> int:
    from telesim_gui.core.study.export_journal import export_from_journal
    from telesim_gui.core.study.journal import FILENAME, JournalUnreadable, StudyJournal

    if not (args.study / FILENAME).is_file():
        return _bad([f"{args.study}: no study journal here (journal.sqlite)"])
    try:
        with StudyJournal.open(args.study) as journal:
            written = export_from_journal(journal, args.out or args.study, args.export_source)
    except JournalUnreadable as exc:
        return _bad([str(exc)])
    except OSError as exc:
        return _bad([f"{exc.filename or args.out}: cannot be written ({exc.strerror})"])
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK


def cmd_gui(args) -> int:
    from telesim_gui.ui.app import run_gui

    devices = {kind: spec for kind, spec in (("source", args.gui_source), ("output", args.gui_output),
                                              ("gripper", args.gui_gripper)) if spec}
    return run_gui(robot=args.robot, renderer=args.renderer, screenshot=args.screenshot, quit_after=args.quit_after,
                   devices=devices)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "robots":
            return cmd_robots(args)
        if args.command == "run":
            return cmd_run(args)
        if args.command == "bench":
            return cmd_bench(args)
        if args.command == "bench-gui":
            return cmd_bench_gui(args)
        if args.command == "autopilot":
            from telesim_gui.core.task import autopilot_command

            return autopilot_command.run(args)
        if args.command == "analyze":
            from telesim_gui.core.study.analysis import command as analyze_command

            return analyze_command.run(args)
        if args.command == "export":
            return cmd_export(args)
        if args.command == "replay":
            from telesim_gui.ui.replay.app import run_replay

            return run_replay(args.recording, quit_after=args.replay_quit_after or args.quit_after,
                              screenshot=args.replay_screenshot or args.screenshot,
                              robot=args.replay_robot or args.robot, renderer=args.renderer, play=args.play)
        if args.command == "robot":
            return cmd_robot_check(args) if args.robot_command == "check" else cmd_robot_new(args)
        return cmd_gui(args)
    except KeyboardInterrupt:
        return EXIT_FAILURE
    except BrokenPipeError:  # `telesim-gui robots | head`: the reader left, nothing is wrong
        sys.stdout = None
        return EXIT_OK
    except Exception as exc:  # a bug, not bad input: keep the details, say one line
        return _internal_error(exc)


def _internal_error(exc: BaseException) -> int:
    import traceback

    from telesim_gui.core import paths

    log = paths.user_cache_dir() / "crash.log"
    try:
        log.parent.mkdir(parents=True, exist_ok=True)
        with log.open("a", encoding="utf-8") as fh:
            traceback.print_exception(exc, file=fh)
        where = f"; details in {log}"
    except OSError:
        where = ""
    print(f"telesim-gui: internal error: {type(exc).__name__}: {exc}{where}", file=sys.stderr)
    return EXIT_FAILURE
