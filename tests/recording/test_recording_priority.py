"""The recording's writer process (and `run`'s cameras' process) above ordinary work and below
the loop (core/recording/process_priority.py): the setting read, applied to the thread that
asks and the threads it starts, and the writer process really scheduled so."""

from __future__ import annotations

import os
import threading
import time

import pytest

from telesim_gui.core.recording.process_priority import ENV, LOOP_PRIORITY, parse, raise_priority
from telesim_gui.core.recording.recorder_process import RecorderProcess

linux = pytest.mark.skipif(not hasattr(os, "sched_getscheduler"), reason="Linux scheduling calls")


@pytest.mark.parametrize("spec, parsed", [("rr:10", ("rr", 10)), ("nice:-10", ("nice", -10)), ("NICE:5", ("nice", 5)),
                                          ("off", ("off", 0)), ("0", ("off", 0)), ("", ("off", 0))])
def test_a_setting_is_read(spec, parsed):
    assert parse(spec) == parsed


@pytest.mark.parametrize("spec", ["rr:40", "rr:0", "nice:-21", "nice:20", "fifo:10", "rr", "nice:ten"])
def test_a_bad_setting_is_one_sentence_and_ordinary_priority(spec):
    said = parse(spec)
    assert isinstance(said, str) and ENV in said and f"below the loop's SCHED_FIFO {LOOP_PRIORITY}" in said
    assert raise_priority(spec).startswith("ordinary priority: ")


@linux
def test_the_calling_thread_and_those_it_starts_get_it():
    seen: dict[str, object] = {}

    def asks():
        seen["said"] = raise_priority("nice:7")  # raising nice is always permitted
        seen["own"] = os.getpriority(os.PRIO_PROCESS, 0)
        child = threading.Thread(target=lambda: seen.setdefault("child", os.getpriority(os.PRIO_PROCESS, 0)))
        child.start()
        child.join()

    before = os.getpriority(os.PRIO_PROCESS, 0)
    thread = threading.Thread(target=asks)
    thread.start()
    thread.join()
    assert seen == {"said": "nice 7", "own": 7, "child": 7}
    assert os.getpriority(os.PRIO_PROCESS, 0) == before, "only the thread that asked (and its own)"


@linux
def test_the_writer_process_runs_as_set(tmp_path, monkeypatch):
    monkeypatch.setenv(ENV, "nice:3")  # the child reads it when it starts
    with RecorderProcess(tmp_path / "nice.mcap", t0_monotonic=time.monotonic()) as recorder:
        pid = recorder._writer.process.pid
        assert recorder.writer_priority == "nice 3"
        assert os.getpriority(os.PRIO_PROCESS, pid) == 3


@linux
def test_by_default_the_writer_is_below_the_loop_where_permitted(tmp_path, monkeypatch):
    monkeypatch.delenv(ENV, raising=False)
    with RecorderProcess(tmp_path / "default.mcap", t0_monotonic=time.monotonic()) as recorder:
        pid, said = recorder._writer.process.pid, recorder.writer_priority
        if said == "SCHED_RR 10":
            assert os.sched_getscheduler(pid) == os.SCHED_RR and os.sched_getparam(pid).sched_priority == 10
        elif said == "nice -10":  # SCHED_RR not permitted here
            assert os.getpriority(os.PRIO_PROCESS, pid) == -10
        else:
            assert said.startswith("ordinary priority")
