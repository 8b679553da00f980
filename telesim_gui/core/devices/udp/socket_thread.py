"""A driver's thread that waits in select() on a UDP socket: the socket, a socketpair that
breaks the wait when the thread is asked to stop, and the closing of both."""

from __future__ import annotations

import contextlib
import select
import socket

from telesim_gui.core.devices.device_thread import DeviceThread


class SocketThread(DeviceThread):
    def __init__(self) -> None:
        super().__init__()
        self.sock: socket.socket | None = None
        self._wake_r: socket.socket | None = None
        self._wake_w: socket.socket | None = None

    def attach(self, sock: socket.socket) -> None:
        """The socket the thread will wait on (opened and configured by the driver)."""
        self.sock = sock
        self._wake_r, self._wake_w = socket.socketpair()

    def readable(self, timeout: float) -> bool:
        """Wait at most `timeout` s for a datagram; False on a timeout or a stop's wake-up."""
        ready, _, _ = select.select([self.sock, self._wake_r], [], [], timeout)
        return self.sock in ready

    def stop(self, timeout: float = 2.0, wake=None) -> bool:
        """Stop and join the thread, then close the socket and the wake-up pair."""
        started = super().stop(timeout, wake=self._wake)
        for sock in (self.sock, self._wake_r, self._wake_w):
            if sock is not None:
                sock.close()
        self.sock = self._wake_r = self._wake_w = None
        return started

    def _wake(self) -> None:
        if self._wake_w is not None:
            with contextlib.suppress(OSError):
                self._wake_w.send(b"x")
