"""The loop's thread asks for real-time scheduling, and says plainly when it may not have it."""

from __future__ import annotations

import os
import sys
import threading

import pytest

from telesim_gui.core.devices.sources import open_source
from telesim_gui.core.motion import realtime
from telesim_gui.core.motion.runner import PipelineRunner

linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SCHED_FIFO is Linux's")


def _in_thread(fn):
    """Run fn on a thread of its own (promotion is per thread) and return (its result, policy)."""
    out = {}

    def body():
        out["result"] = fn()
        out["policy"] = os.sched_getscheduler(0) if hasattr(os, "sched_getscheduler") else None

    t = threading.Thread(target=body)
    t.start()
    t.join()
    return out["result"], out["policy"]


def _may_promote() -> bool:
    (done, _), _ = _in_thread(lambda: realtime.promote_current_thread(1))
    return done


@linux_only
def test_the_calling_thread_alone_is_promoted():
    if not _may_promote():
        pytest.skip("this account may not use SCHED_FIFO (the refusal is tested below)")
    (done, text), policy = _in_thread(lambda: realtime.promote_current_thread(10))
    assert done and policy == os.SCHED_FIFO
    assert "SCHED_FIFO 10" in text
    assert os.sched_getscheduler(0) == os.SCHED_OTHER  # the test's own thread is untouched


def test_turned_off_by_the_environment(monkeypatch):
    monkeypatch.setenv(realtime.ENV_PRIORITY, "0")
    (done, text), policy = _in_thread(realtime.promote_current_thread)
    assert not done and "turned off" in text
    if policy is not None:
        assert policy == os.SCHED_OTHER


def test_a_garbled_setting_falls_back_to_the_default(monkeypatch):
    monkeypatch.setenv(realtime.ENV_PRIORITY, "high")
    assert realtime.wanted_priority() == realtime.DEFAULT_PRIORITY
    monkeypatch.setenv(realtime.ENV_PRIORITY, "25")
    assert realtime.wanted_priority() == 25


@linux_only
def test_a_refusal_says_how_to_allow_it(monkeypatch):
    def refuse(*_args):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    done, text = realtime.promote_current_thread(40)
    assert not done
    assert "not permitted" in text and "rtprio" in text and realtime.ENV_PRIORITY in text


def test_the_runner_reports_how_its_loop_is_scheduled(pipeline):
    pipeline.reset()
    home = pipeline.kin.tcp_pose(pipeline.kin.home)
    source = open_source("script:figure8", pipeline.profile, home)
    policies = []
    runner = PipelineRunner(pipeline, source,
                            sinks=[lambda _c: policies.append(os.sched_getscheduler(0))
                                   if hasattr(os, "sched_getscheduler") else None])
    assert runner.scheduling == "not started"
    source.connect()
    runner.run_for(0.2)
    assert runner.error is None and runner.cycles > 10
    assert runner.scheduling.startswith(("real-time priority", "ordinary priority"))
    if runner.realtime:
        assert set(policies) == {os.SCHED_FIFO}  # the sinks run on the promoted loop thread
