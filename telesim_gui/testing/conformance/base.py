"""The checks every driver kind shares, as methods of a class a plug-in's pytest file subclasses.

Modelled on PyMoDAQ's plugin-template tests and ophyd-async's `testing` module: the suite is
code the plug-in runs against itself, so a driver that passes it behaves in the app the way the
built-in drivers do. A subclass names its driver by the spec a user would type (SPEC, or spec()
when it depends on a stand-in, say a port) and, where the device needs one, a stand-in entered
around every test (stand_in()); every test method is then inherited.

xunit-style setup/teardown (not fixtures) so the package imports without pytest; pytest is
imported only by the checks that skip.
"""

from __future__ import annotations

import contextlib
from collections.abc import Mapping
from contextlib import AbstractContextManager, ExitStack
from importlib.metadata import entry_points
from typing import Any, ClassVar

from telesim_gui.core.devices import registry
from telesim_gui.core.devices.driver import DriverContext, split_scheme
from telesim_gui.testing.conformance.bad_specs import mistyped_specs
from telesim_gui.testing.conformance.context import driver_context
from telesim_gui.testing.conformance.declarations import declaration_problems
from telesim_gui.testing.conformance.waiting import returns_within, wait_until

CONNECTED, DISCONNECTED = "connected", "disconnected"


class DriverConformance:
    KIND: ClassVar[registry.Kind]
    BASE: ClassVar[type]  # the class every driver of KIND derives from
    SPEC: ClassVar[str] = ""  # the spec a user types, e.g. "circle?radius=0.2"
    # Specs the driver's own checks must refuse (a radius of 0, a port out of range), each with a
    # word its message must contain. The mistakes any declaration allows are generated.
    BAD_SPECS: ClassVar[Mapping[str, str]] = {}
    # The limit on every wait: generous, because a loaded machine is slow, never a speed claim.
    WAIT_S: ClassVar[float] = 10.0

    # --- what a subclass may override ---

    def spec(self) -> str:
        """The spec to build the driver from; override when it depends on the stand-in."""
        assert self.SPEC, f"{type(self).__name__}: set SPEC (or override spec())"
        return self.SPEC

    def stand_in(self) -> AbstractContextManager[Any]:
        """Entered around every test: what the device needs here (a stand-in, a free port).
        Its value is `self.device` during the test."""
        return contextlib.nullcontext()

    def context(self) -> DriverContext:
        """What the registry builds the driver with; default the UR3's profile and home TCP."""
        return driver_context()

    def unreachable_spec(self) -> str | None:
        """A spec whose device is not there (no server on a port, no such serial port), to check
        that a failed connect says why; None skips that check."""
        return None

    # --- set-up ---

    def setup_method(self, method=None) -> None:
        self._stack = ExitStack()
        self._opened: list[Any] = []
        self.device = self._stack.enter_context(self.stand_in())

    def teardown_method(self, method=None) -> None:
        try:
            for driver in reversed(self._opened):
                with contextlib.suppress(Exception):
                    driver.close()
        finally:
            self._stack.close()

    def open(self, spec: str | None = None):
        """The driver for `spec` (default spec()), built as the app builds it: by the registry.
        Closed at teardown."""
        driver = registry.open_driver(self.KIND, spec or self.spec(), self.context())
        self._opened.append(driver)
        return driver

    def entry(self) -> registry.DriverEntry:
        return registry.find(self.KIND, self.spec())

    def poke(self, driver) -> None:
        """Called while waiting on a driver: make the device do something (a pose source is
        fed here). Default: nothing."""

    def connect(self, driver) -> None:
        """connect(), then wait until status() says "connected": a driver that reaches its
        device on a thread of its own (rosbridge) may say so a little later."""
        returns_within(driver.connect, self.WAIT_S, "connect()")
        state = wait_until(lambda: driver.status().state == CONNECTED, self.WAIT_S, poke=lambda: self.poke(driver))
        assert state, f"not connected {self.WAIT_S:.0f} s after connect(): {driver.status()}"

    # --- the checks ---

    def test_it_is_declared_by_an_entry_point_the_registry_finds(self):
        scheme = split_scheme(self.spec())
        group = registry.GROUPS[self.KIND]
        declared = {ep.name: ep.value for ep in entry_points(group=group)}
        assert scheme in declared, f"no entry point '{scheme}' in the group {group!r}"
        found = {e.scheme: e for e in registry.drivers(self.KIND, refresh=True, session_parts=True)}
        entry = found.get(scheme)
        assert entry is not None, f"the registry does not list '{scheme}'"
        assert entry.cls is not None, f"'{scheme}': {entry.unavailable}"
        assert entry.unavailable is None, f"'{scheme}' is unavailable here: {entry.unavailable}"
        assert scheme == entry.cls.SCHEME, (
            f"the entry point is named '{scheme}' but {entry.cls.__name__}.SCHEME is "
            f"'{entry.cls.SCHEME}': its specs would be refused")
        assert issubclass(entry.cls, self.BASE), f"{entry.cls.__name__} is not a {self.BASE.__name__}"

    def test_its_declarations_are_what_the_panel_and_the_command_line_read(self):
        cls = self.entry().cls
        assert cls is not None
        problems = declaration_problems(cls)
        assert not problems, f"{cls.__name__}: " + "; ".join(problems)
        assert isinstance(cls.SIMULATED, bool) and isinstance(cls.REQUIRES, tuple)
        unavailable = cls.unavailable()
        assert unavailable is None or isinstance(unavailable, str)

    def test_the_registry_builds_it_from_its_spec_unconnected(self):
        cls = self.entry().cls
        driver = self.open()
        assert isinstance(driver, cls)
        assert driver.status().state == DISCONNECTED, "a driver is built unconnected"
        values = cls.parse_spec(self.spec())
        again = cls.format_spec(values)  # the panel's form writes specs this way
        assert cls.parse_spec(again) == values, f"'{self.spec()}' → '{again}' reads back differently"

    def test_bad_parameters_are_refused_with_a_message_naming_them(self):
        cls = self.entry().cls
        cases = {**mistyped_specs(cls, self.spec()), **self.BAD_SPECS}
        for spec, word in cases.items():
            try:
                driver = self.open(spec)
            except ValueError as exc:
                message = str(exc)
                assert word.lower() in message.lower(), f"'{spec}' is refused with {message!r}, not naming {word!r}"
                assert "Traceback" not in message and message.strip(), f"'{spec}': {message!r}"
                continue
            except Exception as exc:  # noqa: BLE001 - the point: anything but ValueError is a crash
                raise AssertionError(f"'{spec}' raised {type(exc).__name__}: {exc} — "
                                     "bad input must be a ValueError with a message") from exc
            driver.close()
            raise AssertionError(f"'{spec}' was accepted (it should say what is wrong with {word!r})")

    def test_close_before_connect_and_twice_is_harmless(self):
        driver = self.open()
        returns_within(driver.close, self.WAIT_S, "close() before connect()")
        returns_within(driver.close, self.WAIT_S, "a second close()")
        assert driver.status().state == DISCONNECTED

    def test_connect_then_close_then_connect_again(self):
        driver = self.open()
        self.connect(driver)
        returns_within(driver.close, self.WAIT_S, "close()")
        assert driver.status().state == DISCONNECTED, driver.status()
        returns_within(driver.close, self.WAIT_S, "close() on a closed driver")
        # The app reconnects a device by building it anew, but the session's own sources are
        # connected again in place: a driver must come back from close().
        self.connect(driver)

    def test_a_failed_connect_says_why_and_closes(self):
        spec = self.unreachable_spec()
        if spec is None:
            import pytest

            pytest.skip(f"{type(self).__name__} names no unreachable device (unreachable_spec)")
        driver = self.open(spec)
        try:
            returns_within(driver.connect, self.WAIT_S, "connect() to a device that is not there")
        except Exception as exc:  # noqa: BLE001 - what the app shows: last_error, else the exception
            status = driver.status()
            assert status.state != CONNECTED, status
            why = status.last_error or str(exc)
        else:
            # A driver that reaches its device on a thread of its own says so in status().
            status = wait_until(lambda: driver.status().last_error and driver.status(), self.WAIT_S)
            assert status, f"connect() to '{spec}' neither failed nor said why: {driver.status()}"
            assert status.state != CONNECTED, status
            why = status.last_error
        assert why.strip(), "a failed connect must say why (status().last_error or the exception)"
        returns_within(driver.close, self.WAIT_S, "close() after a failed connect()")
