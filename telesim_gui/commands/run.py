"""`telesim-gui run --headless`: a pose source drives the twin (and any robot output) through the
safety pipeline, with no window, for --duration seconds or until Ctrl+C / SIGTERM.

The rig (core/rig) opens every part on an ExitStack, so however the run ends — the duration, a
signal, the pipeline failing, a part that would not open — the same steps follow in order: the
loop stops (no command after that), every output is stopped (the robot halts at once) and
closed, the commands CSV gets its last row and the recording its MCAP summary; then the summary
line is printed.
"""

from __future__ import annotations

import sys
import time
from contextlib import ExitStack

from telesim_gui.commands.common import EXIT_FAILURE, EXIT_OK, bad, load_or_bad
from telesim_gui.commands.signals import StopRequest, stop_on_signals

POLL_S = 0.5  # how often the waiting main thread looks whether the pipeline's loop has died
FLAGS = {"source": "--source", "output": "--output", "gripper": "--gripper"}


def run(args) -> int:
    from telesim_gui.core.rig.build import open_rig
    from telesim_gui.core.rig.plan import RigError

    if not args.headless:
        return bad(["run: only --headless is available so far; the window is `telesim-gui` itself"])
    if not args.rate > 0 or (args.duration is not None and not args.duration > 0):
        return bad(["run: --rate and --duration must be positive"])
    with stop_on_signals() as stop:
        loaded, code = load_or_bad(args.run_robot)
        if loaded is None:
            return code
        with ExitStack() as stack:
            try:
                rig = open_rig(loaded, plan_for(args, loaded), stack)
            except RigError as exc:
                print(rig_error_line(exc), file=sys.stderr)
                return exc.exit_code
            said: set[str] = set()
            wait_for_end(rig.runner, args.duration, stop, lambda: say_never_connected(rig, said))
            silent = say_never_connected(rig, said)
        if stop.by:
            print(f"run: stopped by {stop.by}", file=sys.stderr)
        code = report(args, rig)
        # A device that never answered (a rosbridge not there, a subscription it refused, a
        # topic that never published) is a failed run, even though the loop ran.
        return EXIT_FAILURE if silent and code == EXIT_OK else code


def plan_for(args, loaded):
    from telesim_gui.core.rig.plan import RigPlan

    return RigPlan(rate_hz=args.rate, source=args.source, output=args.output, gripper=args.gripper,
                   commands_csv=args.commands_csv, record=args.record,
                   record_metadata={"robot": loaded.label, "source": args.source})


def rig_error_line(exc) -> str:
    """One line for a part that would not open: a wrong spec names its flag."""
    flag = FLAGS.get(exc.part)
    if flag is None:
        return exc.message
    return f"{flag}: {exc.message}" if exc.bad_input else f"{flag} {exc.message}"


def wait_for_end(runner, duration: float | None, stop: StopRequest, each_poll=lambda: None) -> None:
    """Run the loop until `duration` is up, a signal asks to stop, or the loop dies;
    `each_poll()` every POLL_S meanwhile."""
    if stop.is_set():  # told to stop while the twin was loading: nothing is commanded
        return
    runner.start()
    deadline = None if duration is None else time.monotonic() + duration
    while not stop.is_set():
        if runner.started_at is not None and runner.stopped_at is not None:
            return  # the loop ended by itself: runner.error says why
        each_poll()
        left = POLL_S if deadline is None else min(deadline - time.monotonic(), POLL_S)
        if deadline is not None and left <= 0:
            return
        stop.wait(left)


def say_never_connected(rig, said: set[str]) -> list[str]:
    """One stderr line per device that has never answered (a driver's `never_connected`: why,
    or empty), each said once; the lines, said before or now."""
    parts = [("--source", rig.runner.source), *zip(("--output", "--gripper"), rig.outputs, strict=False)]
    lines = [f"{flag} {device.name}: {why}" for flag, device in parts
             if (why := getattr(device, "never_connected", None))]
    for line in lines:
        if line not in said:
            said.add(line)
            print(line, file=sys.stderr)
    return lines


def report(args, rig) -> int:
    """The summary lines on stdout, and the exit status of the run."""
    runner, pipeline, writer, recorder = rig.runner, rig.pipeline, rig.writer, rig.recorder
    c = pipeline.counters
    rejected = {k: v for k, v in pipeline.guard.counts.items() if v and k != "jump"}
    print(f"{rig.loaded.label}: {runner.cycles} commands at {runner.rate_hz:.1f} Hz from {args.source}; "
          f"holds {c.holds}, jumps {c.jumps}, watchdog {c.watchdog_trips}, rejected {sum(rejected.values())}"
          + (f" ({', '.join(f'{k} {v}' for k, v in rejected.items())})" if rejected else "")
          + (f"; wrote {writer.rows} rows to {args.commands_csv}" if writer else ""))
    print(f"loop: {runner.scheduling}")
    if recorder:
        print(recorder.summary())
    if recorder and recorder.error:
        print(f"{args.record}: recording failed: {recorder.error}", file=sys.stderr)
        return EXIT_FAILURE
    if runner.error:
        print(f"the pipeline stopped: {runner.error}", file=sys.stderr)
        return EXIT_FAILURE
    return EXIT_OK
