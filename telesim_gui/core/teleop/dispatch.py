"""Requests (core/teleop/requests.py) to what the controller does with them, by type.

One table, so the window's process and an in-process controller do the same for the same
request, and a request type the table lacks is refused with a message, not looked up by name.
"""

from __future__ import annotations

from collections.abc import Callable

from telesim_gui.core.teleop import requests as rq
from telesim_gui.core.teleop.pending import Pending


def _virtual(c, r: rq.Virtual):
    if r.action not in rq.VIRTUAL_ACTIONS:
        raise ValueError(f"the virtual controller has no action {r.action!r}")
    return getattr(c.virtual, r.action)(*r.args)


HANDLERS: dict[type, Callable] = {
    rq.UseSource: lambda c, r: c.use_source(r.spec, allow_real_robot=r.allow_real_robot),
    rq.UseOutput: lambda c, r: c.use_output(r.spec),
    rq.UseGripper: lambda c, r: c.use_gripper(r.spec),
    rq.StartRecording: lambda c, r: c.start_recording(r.path, r.metadata),
    rq.StopRecording: lambda c, r: c.stop_recording(),
    rq.SetEngaged: lambda c, r: c.set_engaged(r.on),
    rq.Post: lambda c, r: c.post(r.command),
    rq.ResetCubes: lambda c, r: c.reset_cubes(),
    rq.PlaceCube: lambda c, r: c.task.place_cube(r.name, r.position, r.orientation),
    rq.RecordStudyEvent: lambda c, r: c.record_study_event(r.event, r.t),
    rq.ResetEStop: lambda c, r: c.reset_estop(r.seq).wait(0),
    rq.CycleTimes: lambda c, r: c.cycle_times(r.last),
    rq.Virtual: _virtual,
}


def handle(controller, request):
    """Apply `request`; its value, or ValueError with a message for people."""
    handler = HANDLERS.get(type(request))
    if handler is None:
        raise ValueError(f"the pipeline does not take {type(request).__name__} requests")
    return handler(controller, request)


def submit(controller, request) -> Pending:
    """In-process: applied now, answered at once (a refusal is a failed Pending, not a raise)."""
    try:
        return Pending.resolved(handle(controller, request))
    except ValueError as exc:
        return Pending.failed(str(exc))
