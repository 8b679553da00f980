"""The conformance suite is no decoration: each driver here breaks one rule, and the check for
that rule fails on it, with a message naming what is wrong, while the healthy driver it derives
from passes the same check. The checks are run as pytest would run them: set up, the test
method, torn down."""

from __future__ import annotations

from importlib.metadata import EntryPoint

import pytest

from telesim_gui.core.devices import registry
from telesim_gui.testing.conformance import PoseSourceConformance, RobotOutputConformance
from telesim_gui.testing.conformance import base as conformance_base

from . import broken_drivers

PLUGINS = {"source": ["SteadySource", "BadQuaternionSource", "StickySource", "CrashingSource",
                      "UndocumentedSource"],
           "output": ["HangingStopOutput", "LeakyOutput"]}


@pytest.fixture(autouse=True)
def plugged_in(monkeypatch):
    """The drivers above declared as plug-ins, as entry points would declare them."""
    declared, real_entry_points = registry._declared, conformance_base.entry_points

    def targets(kind):
        return {getattr(broken_drivers, name).SCHEME: f"{broken_drivers.__name__}:{name}"
                for name in PLUGINS.get(kind, [])}

    def with_plugins(kind):
        return declared(kind) | targets(kind)

    def entry_points(group):
        kind = next(k for k, g in registry.GROUPS.items() if g == group)
        extra = [EntryPoint(scheme, target, group) for scheme, target in targets(kind).items()]
        return [*real_entry_points(group=group), *extra]

    monkeypatch.setattr(registry, "_declared", with_plugins)
    monkeypatch.setattr(conformance_base, "entry_points", entry_points)
    registry._cache.clear()
    yield
    registry._cache.clear()


def run(suite: type, check: str) -> None:
    instance = suite()
    instance.setup_method()
    try:
        getattr(instance, check)()
    finally:
        instance.teardown_method()


def source_suite(spec: str, **attributes) -> type:
    return type(f"Suite_{spec}", (PoseSourceConformance,), {"SPEC": spec, **attributes})


def output_suite(spec: str, **attributes) -> type:
    return type(f"Suite_{spec}", (RobotOutputConformance,), {"SPEC": spec, **attributes})


@pytest.mark.parametrize(("suite", "check", "problem"), [
    (source_suite("bad-quaternion"), "test_its_samples_are_well_formed", "is not a unit quaternion"),
    (source_suite("sticky"), "test_after_close_there_is_no_newest_sample", "still hands out its last sample"),
    (source_suite("crashing", BAD_SPECS={"crashing?ratio=0": "ratio"}),
     "test_bad_parameters_are_refused_with_a_message_naming_them", "raised ZeroDivisionError"),
    (source_suite("undocumented"), "test_its_declarations_are_what_the_panel_and_the_command_line_read",
     "ratio: an option needs its help"),
    (output_suite("hanging-stop", WAIT_S=1.0), "test_stop_ends_delivery_until_resume", "stop() had not returned"),
    (output_suite("leaky"), "test_nothing_is_delivered_once_stopped_or_closed", "delivered after stop()"),
], ids=["quaternion", "sticky", "crash", "undocumented", "hanging-stop", "leaky"])
def test_a_broken_driver_fails_the_check_for_what_it_breaks(suite, check, problem):
    with pytest.raises(AssertionError, match=problem.replace("(", r"\(").replace(")", r"\)")):
        run(suite, check)


@pytest.mark.parametrize(("suite", "check"), [
    (source_suite("steady"), "test_its_samples_are_well_formed"),
    (source_suite("steady"), "test_after_close_there_is_no_newest_sample"),
    (source_suite("steady", BAD_SPECS={"steady?ratio=0": "ratio"}),
     "test_bad_parameters_are_refused_with_a_message_naming_them"),
    (source_suite("steady"), "test_its_declarations_are_what_the_panel_and_the_command_line_read"),
    (output_suite("twin", WAIT_S=1.0), "test_stop_ends_delivery_until_resume"),
    (output_suite("twin"), "test_nothing_is_delivered_once_stopped_or_closed"),
], ids=["quaternion", "sticky", "crash", "undocumented", "hanging-stop", "leaky"])
def test_the_healthy_driver_passes_the_same_check(suite, check):
    run(suite, check)


def test_an_entry_point_named_other_than_its_scheme_is_caught(monkeypatch):
    declared = registry._declared
    monkeypatch.setattr(registry, "_declared",
                        lambda kind: declared(kind) | ({"renamed": f"{broken_drivers.__name__}:SteadySource"}
                                                       if kind == "source" else {}))
    real = conformance_base.entry_points
    monkeypatch.setattr(conformance_base, "entry_points", lambda group: [
        *real(group=group), EntryPoint("renamed", f"{broken_drivers.__name__}:SteadySource", group)])
    with pytest.raises(AssertionError, match="named 'renamed' but SteadySource.SCHEME is 'steady'"):
        run(source_suite("renamed"), "test_it_is_declared_by_an_entry_point_the_registry_finds")
    run(source_suite("steady"), "test_it_is_declared_by_an_entry_point_the_registry_finds")
