"""What every output (robot or gripper) shares with the E-stop (core/devices/output_link.py):
stop() works at any time from any thread and at once — the E-stop calls it directly, so it must
never hang — and nothing is delivered after it until resume() or a new connect()."""

from __future__ import annotations

from telesim_gui.testing.conformance.base import CONNECTED, DISCONNECTED, DriverConformance
from telesim_gui.testing.conformance.waiting import returns_within

STOPPED = "stopped"


class OutputLinkConformance(DriverConformance):
    def settle(self, output) -> None:
        """After connect(): wait until the device is ready for commands, if it needs to (a real
        robot reports its joints first). Default: ready at once."""

    def stop_from_another_thread(self, output) -> None:
        returns_within(output.stop, self.WAIT_S, "stop()")  # on a thread of its own, as the E-stop's

    def test_stop_before_connect_and_after_close_is_harmless(self):
        output = self.open()
        self.stop_from_another_thread(output)
        assert output.status().state == DISCONNECTED and not output.delivering
        self.connect(output)
        returns_within(output.close, self.WAIT_S, "close()")
        self.stop_from_another_thread(output)
        assert output.status().state == DISCONNECTED and not output.delivering

    def test_stop_ends_delivery_until_resume(self):
        output = self.open()
        self.connect(output)
        self.settle(output)
        assert output.delivering and output.status().state == CONNECTED, output.status()
        self.stop_from_another_thread(output)
        assert not output.delivering, "after stop() the output still delivers"
        assert output.status().state == STOPPED, output.status()
        self.stop_from_another_thread(output)  # the E-stop may fire twice
        assert output.status().state == STOPPED
        output.resume()
        assert output.delivering and output.status().state == CONNECTED, output.status()

    def test_a_new_connect_after_a_stop_delivers_again(self):
        output = self.open()
        self.connect(output)
        self.stop_from_another_thread(output)
        returns_within(output.close, self.WAIT_S, "close() of a stopped output")
        assert output.status().state == DISCONNECTED and not output.delivering
        self.connect(output)
