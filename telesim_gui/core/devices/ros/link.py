"""A driver's side of the shared rosbridge connection (bridge.py): its link, which undoes what
it subscribed and advertised when it lets go, and the publishing thread the ROS output and
Baxter's gripper each run beside it."""

from __future__ import annotations

import threading

from telesim_gui.core.devices.device_thread import DeviceThread
from telesim_gui.core.devices.ros.bridge import MessageCallback, RosBridge, StateListener, acquire
from telesim_gui.core.devices.ros.bridge_word import Refusal


class BridgeLink:
    """One driver's hold on a shared bridge: what it subscribed and advertised, all undone by
    close() while the bridge stays up for the other drivers.

    rosbridge's refusals of this driver's own topics reach the driver as state "refused" with a
    sentence naming the topic (and are kept in `refused`, topic -> sentence)."""

    def __init__(self, host: str, port: int, on_state: StateListener) -> None:
        self.host, self.port = host, port
        self._on_state = on_state
        self.bridge: RosBridge | None = None
        self._subs: list[object] = []
        self._advertised: list[str] = []
        self._topics: set[str] = set()
        self.refused: dict[str, str] = {}

    @property
    def is_open(self) -> bool:
        return self.bridge is not None

    def open(self) -> None:
        """Acquire the bridge (ImportError if roslibpy is missing); state changes follow."""
        if self.bridge is None:
            self.refused = {}
            self.bridge = acquire(self.host, self.port)
            self.bridge.add_refusal_listener(self._on_refusal)
            self.bridge.add_listener(self._on_state)

    def _on_refusal(self, refusal: Refusal, sentence: str) -> None:
        if refusal.topic in self._topics:
            self.refused[refusal.topic] = sentence
            self._on_state("refused", sentence)

    def never_connected(self) -> str | None:
        """Why the bridge has not answered since open(), once its connect timeout has passed;
        None once it connected (or while it may still)."""
        bridge = self.bridge
        return None if bridge is None or bridge.ever_connected else bridge.error

    def first_failure(self) -> str | None:
        """The bridge that never answered, else the first topic it refused; None if neither."""
        return self.never_connected() or next(iter(self.refused.values()), None)

    def subscribe(self, topic: str, msg_type: str | None, callback: MessageCallback) -> None:
        assert self.bridge is not None
        self._topics.add(topic)
        self._subs.append(self.bridge.subscribe(topic, msg_type, callback))

    def advertise(self, topic: str, msg_type: str) -> None:
        assert self.bridge is not None
        self._topics.add(topic)
        self.bridge.advertise(topic, msg_type)
        self._advertised.append(topic)

    def publish(self, topic: str, msg: dict) -> bool:
        bridge = self.bridge
        return bridge is not None and bridge.publish(topic, msg)

    def close(self) -> None:
        bridge, self.bridge = self.bridge, None
        if bridge is None:
            return
        bridge.remove_listener(self._on_state)
        bridge.remove_listener(self._on_refusal)  # type: ignore[arg-type]
        for sub in self._subs:
            bridge.unsubscribe(sub)
        for topic in self._advertised:
            bridge.unadvertise(topic)
        self._subs.clear()
        self._advertised.clear()
        self._topics.clear()
        bridge.release()


def open_link(driver, host: str, port: int, on_bridge) -> BridgeLink:
    """A driver's link to the bridge, opened; `driver._link` is set before open(), because the
    bridge may report "connected" at once and the driver's callback checks it. Without roslibpy:
    status "error" saying what to install, and ImportError."""
    link = BridgeLink(host, port, on_bridge)
    driver._link = link
    try:
        link.open()
    except ImportError as exc:
        driver._link = None
        driver._set_state("error", f"needs roslibpy ({driver.INSTALL_HINT}): {exc}")
        raise
    return link


class Worker(DeviceThread):
    """A driver's own publishing thread: woken when there is work, stopped promptly. The ROS
    output and Baxter's gripper each run one beside their link to the bridge."""

    def __init__(self) -> None:
        super().__init__()
        self.wake = threading.Event()

    def stop(self, timeout: float = 1.0, wake=None) -> bool:
        return super().stop(timeout, wake=self.wake.set)


def close_link(driver) -> None:
    """Let go of the driver's link (the bridge closes once no driver holds it)."""
    link, driver._link = driver._link, None
    if link is not None:
        link.close()
