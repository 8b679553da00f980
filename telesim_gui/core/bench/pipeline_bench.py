"""`telesim-gui bench`: every built-in script through the real pipeline at its rate, then the
same through the naive baseline, each audited independently (docs/bench-json.md)."""

from __future__ import annotations

import tempfile
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from telesim_gui.core.bench.audit import CommandAudit
from telesim_gui.core.bench.baseline import NaiveBaseline
from telesim_gui.core.bench.load import busy_load, load_average
from telesim_gui.core.config.registry import LoadedProfile
from telesim_gui.core.devices.scripts.source import ScriptedSource
from telesim_gui.core.devices.scripts.trajectories import SCRIPTS
from telesim_gui.core.motion.runner import PipelineRunner
from telesim_gui.core.rig.build import open_rig
from telesim_gui.core.rig.plan import RigPlan
from telesim_gui.core.twin.transforms import angle_between

SETTLE_S = 1.0  # tracking figures start after the first second of a reachable script
LAG_SEARCH_S = 0.3


@dataclass
class Run:
    name: str
    runner: PipelineRunner
    source: ScriptedSource
    commands: list
    rejected: int
    holds: int
    recorded: dict | None = None  # with --record: what the session recording received and wrote
    source_start: float = 0.0  # when the script started (a closed source forgets it)


def run_script(loaded: LoadedProfile, name: str, duration: float, rate_hz: float, baseline: bool,
               record: Path | None = None) -> Run:
    """One script through the pipeline (or the baseline); `record`: the session recording to
    write beside it, as a study session does (the pipeline only)."""
    commands: list = []
    plan = RigPlan(rate_hz=rate_hz, source=f"script:{name}", output=None, gripper=None,
                   record=None if baseline else record, record_metadata={"source": f"bench script:{name}"})
    with ExitStack() as stack:
        engine = NaiveBaseline(loaded, rate_hz) if baseline else None
        if engine is not None:
            stack.callback(engine.close)
        rig = open_rig(loaded, plan, stack, engine=engine, release=commands.append)
        runner, engine = rig.runner, rig.pipeline
        runner.run_for(duration)
        source_start = rig.source.start
        rejected = 0 if baseline else sum(v for k, v in engine.guard.counts.items() if k != "jump")
        holds = 0 if baseline else engine.counters.holds
    if runner.error:
        raise RuntimeError(f"the {'baseline' if baseline else 'pipeline'} stopped on {name}: {runner.error}")
    recorded = None
    if rig.recorder is not None:  # closed by the stack: its totals are final
        total = rig.recorder.totals()
        recorded = {"received": total.received, "written": total.written, "dropped": total.dropped,
                    "error": rig.recorder.error}
    return Run(name, runner, rig.source, commands, rejected, holds, recorded, source_start)


def _pct(values, q) -> float:
    return float(np.percentile(values, q)) if len(values) else float("nan")


def tracking(run: Run, audit: CommandAudit) -> dict | None:
    """Error of the released TCP against the script's clean target, at the lag that fits best."""
    start = run.runner.started_at - run.source_start
    picked = [c for c in run.commands if c.engaged and not c.hold_reason and c.t + start > SETTLE_S]
    if len(picked) < 50:
        return None
    tcp = [audit.tcp(c.q) for c in picked]
    pos = np.array([t[0] for t in tcp])
    times = np.array([c.t + start for c in picked])
    best = None
    for shift in np.arange(0.0, LAG_SEARCH_S, 0.002):
        target = np.array([run.source.clean_target(t - shift)[0] for t in times])
        rms = float(np.sqrt(np.mean(np.sum((pos - target) ** 2, axis=1))))
        if best is None or rms < best[1]:
            best = (shift, rms, target)
    shift, rms, target = best
    err = np.linalg.norm(pos - target, axis=1)
    ang = [angle_between(t[1], run.source.clean_target(tm - shift)[1]) for t, tm in zip(tcp, times, strict=True)]
    return {"tracking_mm": {"rms": rms * 1000, "max": float(err.max() * 1000)},
            "tracking_deg": {"rms": float(np.degrees(np.sqrt(np.mean(np.square(ang)))))},
            "lag_ms": float(shift * 1000)}


def summarize(run: Run, audit: CommandAudit, reachable: bool) -> dict:
    report = audit.audit(run.commands)
    cycle = np.array(run.runner.cycle_s) * 1e6
    latency = np.array(run.runner.latency_s) * 1e3
    out = {
        "rate_hz": run.runner.rate_hz,
        "cycle_us": {"p50": _pct(cycle, 50), "p99": _pct(cycle, 99), "max": float(cycle.max()) if len(cycle) else None},
        "latency_ms": {"p50": _pct(latency, 50), "p99": _pct(latency, 99)},
        "tracking_mm": None, "tracking_deg": None, "lag_ms": None,
        "violations": report.violations, "violation_kinds": dict(report.by_kind),
        "rejected_samples": run.rejected, "holds": run.holds, "commands": len(run.commands),
    }
    if run.recorded is not None:
        out["recording"] = run.recorded
    if reachable:
        fit = tracking(run, audit)
        if fit:
            out.update(fit)
    return out, cycle, latency


def _overall(results: dict, cycles, latencies) -> dict:
    cycle = np.concatenate(cycles) if cycles else np.array([])
    latency = np.concatenate(latencies) if latencies else np.array([])
    tracked = [r for r in results.values() if r["tracking_mm"]]
    return {
        "rate_hz": min(r["rate_hz"] for r in results.values()),
        "cycle_us": {"p50": _pct(cycle, 50), "p99": _pct(cycle, 99), "max": float(cycle.max()) if len(cycle) else None},
        "latency_ms": {"p50": _pct(latency, 50), "p99": _pct(latency, 99)},
        "tracking_mm": {"rms": max(r["tracking_mm"]["rms"] for r in tracked),
                        "max": max(r["tracking_mm"]["max"] for r in tracked)} if tracked else None,
        "tracking_deg": {"rms": max(r["tracking_deg"]["rms"] for r in tracked)} if tracked else None,
        "lag_ms": max(r["lag_ms"] for r in tracked) if tracked else None,
        "violations": sum(r["violations"] for r in results.values()),
        "rejected_samples": sum(r["rejected_samples"] for r in results.values()),
        "holds": sum(r["holds"] for r in results.values()),
    }


def bench(loaded: LoadedProfile, rate_hz: float = 500.0, duration: float = 10.0, scripts=None,
          progress=None, record: bool = False, load: int = 0) -> dict:
    """Every script through the pipeline, then the baseline. `record`: each pipeline run also
    writes a session recording (to a temporary file); `load`: this many busy processes per core
    run beside it all (core/bench/load.py)."""
    names = list(scripts or SCRIPTS)
    audit = CommandAudit(loaded, rate_hz)
    result = {"robot": loaded.label, "rate_hz": rate_hz, "duration_s": duration, "record": record,
              "load_per_core": load}
    sections = {}
    scheduling = set()
    with tempfile.TemporaryDirectory() as tmp, busy_load(load) as busy:
        result["load_processes"] = busy
        for baseline in (False, True):
            per, cycles, latencies = {}, [], []
            for name in names:
                if progress:
                    progress(f"{'baseline' if baseline else 'pipeline'} {name}")
                run = run_script(loaded, name, duration, rate_hz, baseline,
                                 record=Path(tmp) / f"{name}.mcap" if record else None)
                scheduling.add(run.runner.scheduling)
                per[name], cycle, latency = summarize(run, audit, SCRIPTS[name].reachable)
                cycles.append(cycle)
                latencies.append(latency)
            sections[baseline] = {**_overall(per, cycles, latencies), "trajectories": per}
        result["load_average"] = load_average()  # the 1-minute figure, at the end of the runs
    audit.close()
    result["scheduling"] = "; ".join(sorted(scheduling))  # the same for every run, unless it changed
    result.update(sections[False])
    result["baseline"] = sections[True]
    return result


def format_bench(result: dict) -> str:
    def row(name, r):
        track = (f"{r['tracking_mm']['rms']:6.2f} mm {r['tracking_deg']['rms']:5.2f}° lag {r['lag_ms']:4.0f} ms"
                 if r.get("tracking_mm") else " " * 30)
        return (f"  {name:18} {r['rate_hz']:6.1f} Hz  cycle p50/p99/max {r['cycle_us']['p50']:5.0f}/"
                f"{r['cycle_us']['p99']:5.0f}/{r['cycle_us']['max']:5.0f} µs  latency p50/p99 "
                f"{r['latency_ms']['p50']:4.2f}/{r['latency_ms']['p99']:4.2f} ms  {track}  "
                f"violations {r['violations']:5d}  rejected {r['rejected_samples']:4d}  holds {r['holds']:3d}"
                + (f"  recorded {r['recording']['written']} dropped {r['recording']['dropped']}"
                   if r.get("recording") else ""))

    lines = [f"{result['robot']}: {result['rate_hz']:.0f} Hz, {result['duration_s']:.0f} s per script, "
             f"loop at {result.get('scheduling', 'unknown priority')}"
             + (", recording each run" if result.get("record") else "")
             + (f", {result['load_processes']} busy processes beside it (load average {result['load_average']})"
                if result.get("load_processes") else "")]
    for label, section in (("pipeline", result), ("baseline (calculateInverseKinematics, no safety)", result["baseline"])):
        lines.append(label)
        for name, r in section["trajectories"].items():
            lines.append(row(name, r))
        lines.append(row("overall", section))
    return "\n".join(lines)
