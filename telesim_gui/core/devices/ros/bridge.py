"""One rosbridge connection per (host, port), shared by every ROS driver that uses it.

A pose source, a robot output and Baxter's gripper usually talk to the same rosbridge; one
websocket for all of them is what rosbridge expects and halves nothing but trouble. The drivers
`acquire()` the bridge and `release()` it; the last release closes the connection.

roslibpy (twisted transport) runs its reactor in one background thread for the whole process
and that reactor cannot be restarted once stopped — so it is started once and never stopped
(`Ros.terminate()` is never called); a closed bridge only closes its websocket. roslibpy's
factory reconnects on its own after the bridge goes away; what it does not do well is restore
topics: its Topic re-subscribes a second after the loss (whether or not the bridge is back) and
its unsubscribe removes every listener of that topic name. So the bridge keeps its own registry
of subscriptions and advertisements and sends all of them the moment a connection is ready,
before it reports "connected" — then status is honest: connected means messages flow.

rosbridge refuses an op (a subscription whose type conflicts with the topic's publisher) only
in its log, which it publishes on /rosout: the bridge reads the lines naming its own op ids
there (bridge_word.py) and tells the drivers whose topic it was (add_refusal_listener).

Every message is written on the reactor thread, and dropped there if the websocket closed in
the meantime: roslibpy writes blindly, and a write racing a bridge restart made autobahn raise
Disconnected inside the reactor, which Twisted printed as a traceback on stderr. The close is
what the drivers' status reports; the lost message is counted (`unsent`).

Callbacks (incoming messages, state changes) run on the reactor thread and must be quick.
"""

from __future__ import annotations

import json
import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from telesim_gui.core.devices.ros import bridge_word
from telesim_gui.core.devices.ros.bridge_word import Refusal

LOG = logging.getLogger(__name__)

DEFAULT_PORT = 9090
CONNECT_TIMEOUT_S = 3.0  # no answer by then: status "error", while it keeps trying
RECONNECT_INITIAL_S = 0.5  # roslibpy's retry delay grows from this …
RECONNECT_MAX_S = 2.0  # … to at most this, so a bridge that comes back is found quickly

# state is "connected", "error" (message says what) or "note" (a rosbridge status message)
StateListener = Callable[[str, str | None], None]
MessageCallback = Callable[[Any], None]
RefusalListener = Callable[[Refusal, str], None]  # the refused op, and a sentence for people

_registry: dict[tuple[str, int], RosBridge] = {}
_registry_lock = threading.Lock()
_reactor_started = False


def acquire(host: str, port: int = DEFAULT_PORT) -> RosBridge:
    """The shared bridge for host:port, connecting in the background; release() it when done.
    Imports roslibpy (raises ImportError if it is missing)."""
    key = (host, int(port))
    with _registry_lock:
        bridge = _registry.get(key)
        if bridge is None:
            bridge = _registry[key] = RosBridge(host, int(port))
        bridge._users += 1
        return bridge


@dataclass(eq=False)
class _Subscription:
    topic: str
    msg_type: str | None
    callback: MessageCallback


class RosBridge:
    def __init__(self, host: str, port: int) -> None:
        import roslibpy  # only here: the drivers load without it

        self.host, self.port = host, port
        self.address = f"{f'[{host}]' if ':' in host else host}:{port}"
        self._users = 0
        self._lock = threading.Lock()
        self._subs: dict[str, list[_Subscription]] = {}
        self._advertised: dict[str, list[str]] = {}  # topic -> the type of each advertiser
        self._listeners: list[StateListener] = []
        self._refusal_listeners: list[RefusalListener] = []
        self._tag = bridge_word.new_tag()  # our op ids, so rosbridge's log names them to us
        self.unsent = 0  # messages a closing websocket did not take
        self._proto = None  # the open protocol, None while not connected
        self._closed = False
        self.connected = False
        self.error: str | None = None
        self._ever_ready = False
        try:
            self._ros = roslibpy.Ros(host, port, transport="twisted")
        except TypeError:  # roslibpy < 2.1 has only the twisted transport, and no keyword
            self._ros = roslibpy.Ros(host, port)
        factory = self._ros.factory
        # Per instance, not roslibpy's class-wide set_max_delay: other Ros objects keep theirs.
        factory.initialDelay, factory.delay, factory.maxDelay = (
            RECONNECT_INITIAL_S, RECONNECT_INITIAL_S, RECONNECT_MAX_S)
        self._ros.on("ready", self._on_ready)
        self._ros.on("close", self._on_close)
        _start_reactor(self._ros)
        # Ros() starts connecting at once, on the reactor thread: under load the connection can
        # be ready before the listener above was added. Look again from the reactor thread
        # (factory.on_ready calls back now if it is ready; _on_ready ignores a second call).
        # A lambda, not the method: the emitter keys listeners by function, and a once() under
        # the same key would replace the lasting listener above.
        self._ros.call_later(0, lambda: factory.on_ready(lambda proto: self._on_ready(proto)))
        self._ros.call_later(CONNECT_TIMEOUT_S, self._check_connected)
        self.subscribe(bridge_word.ROSOUT, None, self._on_rosout)  # untyped: ROS 1 and 2 differ

    @property
    def ever_connected(self) -> bool:
        return self._ever_ready

    # --- for drivers ---

    def add_listener(self, listener: StateListener) -> None:
        """Tell `listener` of every change from now on, and at once of the state now."""
        with self._lock:
            self._listeners.append(listener)
            connected, error = self.connected, self.error
        if connected:
            _safely(listener, "connected", None)
        elif error:
            _safely(listener, "error", error)

    def remove_listener(self, listener: StateListener) -> None:
        with self._lock:
            if listener in self._listeners:
                self._listeners.remove(listener)
            if listener in self._refusal_listeners:
                self._refusal_listeners.remove(listener)  # type: ignore[arg-type]

    def add_refusal_listener(self, listener: RefusalListener) -> None:
        """Tell `listener` of every op rosbridge refuses from now on (remove_listener undoes it)."""
        with self._lock:
            self._refusal_listeners.append(listener)

    def subscribe(self, topic: str, msg_type: str | None, callback: MessageCallback) -> object:
        """Call `callback(msg dict)` for every message on `topic`; `msg_type` None asks rosbridge
        to infer it. Returns a handle for unsubscribe()."""
        sub = _Subscription(topic, msg_type, callback)
        with self._lock:
            first = topic not in self._subs
            self._subs.setdefault(topic, []).append(sub)
            proto, op = self._proto, self._subscribe_op(topic)
        if first:
            self._ros.on(topic, lambda msg, topic=topic: self._dispatch(topic, msg))
            if proto is not None:
                self._send(proto, op)
        return sub

    def unsubscribe(self, handle: object) -> None:
        with self._lock:
            subs = self._subs.get(getattr(handle, "topic", ""), [])
            if handle not in subs:
                return
            subs.remove(handle)
            topic = handle.topic  # type: ignore[attr-defined]
            last = not subs
            if last:
                del self._subs[topic]
            proto = self._proto
        if last:
            self._ros.off(topic)
            if proto is not None:
                self._send(proto, {"op": "unsubscribe", "id": self._id("subscribe", topic), "topic": topic})

    def advertise(self, topic: str, msg_type: str) -> None:
        with self._lock:
            first = topic not in self._advertised
            self._advertised.setdefault(topic, []).append(msg_type)
            proto = self._proto
        if first and proto is not None:
            self._send(proto, self._advertise_op(topic, msg_type))

    def unadvertise(self, topic: str) -> None:
        with self._lock:
            types = self._advertised.get(topic)
            if not types:
                return
            types.pop()
            last = not types
            if last:
                del self._advertised[topic]
            proto = self._proto
        if last and proto is not None:
            self._send(proto, {"op": "unadvertise", "id": self._id("advertise", topic), "topic": topic})

    def publish(self, topic: str, msg: dict) -> bool:
        """Send one message now if connected (never queued for later: a command held back
        through an outage would move the robot when the bridge returns). False if not sent."""
        proto = self._proto
        if proto is None:
            return False
        return self._send(proto, {"op": "publish", "topic": topic, "msg": msg})

    def resubscribe(self, topic: str) -> None:
        """Send `topic`'s subscription again (rosbridge takes the same id as an update): an
        untyped one fails until the topic has a publisher rosbridge can infer the type from."""
        with self._lock:
            proto = self._proto
            op = self._subscribe_op(topic) if topic in self._subs else None
        if proto is not None and op is not None:
            self._send(proto, op)

    def call_later(self, delay_s: float, function: Callable[[], None]) -> None:
        """Run `function` on the reactor thread after `delay_s`."""
        self._ros.call_later(delay_s, lambda: _safely(function))

    def release(self) -> None:
        """One user fewer; the last one closes the connection (promptly, without waiting)."""
        with _registry_lock:
            self._users -= 1
            if self._users > 0:
                return
            if _registry.get((self.host, self.port)) is self:
                del _registry[(self.host, self.port)]
        with self._lock:
            self._closed = True
            self._listeners.clear()
            self._refusal_listeners.clear()
        self._ros.call_later(0, self._shut_down)

    # --- on the reactor thread ---

    def _on_ready(self, proto) -> None:
        with self._lock:
            if proto is None or proto is self._proto:
                return  # the catch-up look in __init__ and the event both saw this one
            if self._closed:
                proto.send_close()  # it opened after release(): close it rather than leak it
                return
            self._proto = proto
            ops = [self._advertise_op(t, types[0]) for t, types in self._advertised.items()]
            ops += [self._subscribe_op(t) for t in self._subs]
        _install_status_handler(proto, self._on_status)
        for op in ops:  # before "connected": a listener may publish the moment it hears it
            self._send(proto, op)
        self._set("connected", None)

    def _on_close(self, _proto) -> None:
        self._proto = None
        if not self._closed:
            self._set("error", f"lost the connection to rosbridge at {self.address}; reconnecting")

    def _check_connected(self) -> None:
        if not self._closed and not self.connected and not self._ever_ready:
            self._set("error", f"cannot reach rosbridge at {self.address} "
                               f"(no answer within {CONNECT_TIMEOUT_S:g} s); still trying")

    def _on_status(self, message) -> None:
        refusal = bridge_word.from_status(self._tag, message)
        if refusal is not None:
            self._refused(refusal)
            return
        text = f"rosbridge at {self.address}: {message.get('level', '')} {message.get('msg', '')}"
        self._notify("note", text.strip())

    def _on_rosout(self, msg) -> None:
        refusal = bridge_word.from_rosout(self._tag, msg)
        if refusal is not None:
            self._refused(refusal)

    def _refused(self, refusal: Refusal) -> None:
        sentence = refusal.sentence(self.address)
        LOG.info("%s", sentence)  # the drivers' status says it; a headless run prints it once
        with self._lock:
            listeners = list(self._refusal_listeners)
        for listener in listeners:
            _safely(listener, refusal, sentence)

    def _dispatch(self, topic: str, msg: Any) -> None:
        with self._lock:
            subs = list(self._subs.get(topic, ()))
        for sub in subs:
            _safely(sub.callback, msg)

    def _shut_down(self) -> None:
        factory = self._ros.factory
        try:
            factory.stopTrying()  # no reconnect, and abandon a connection attempt in progress
            proto = self._proto
            if proto is not None:
                proto.send_close()  # marks the close as ours: roslibpy does not reconnect
            manager = getattr(factory, "_manager", None)
            observer = getattr(manager, "_log_observer", None)
            if observer is not None:
                observer.stop()  # each Ros adds a log observer; do not let them pile up
        except Exception:  # noqa: BLE001 - shutting down must not fail on the reactor thread
            LOG.exception("closing the rosbridge connection to %s", self.address)
        self._proto = None
        self.connected = False

    # --- helpers ---

    def _set(self, state: str, error: str | None) -> None:
        with self._lock:
            self.connected = state == "connected"
            self._ever_ready = self._ever_ready or self.connected
            self.error = error
        self._notify(state, error)

    def _notify(self, state: str, message: str | None) -> None:
        with self._lock:
            listeners = list(self._listeners)
        for listener in listeners:
            _safely(listener, state, message)

    def _id(self, op: str, topic: str) -> str:
        return bridge_word.op_id(self._tag, op, topic)

    def _subscribe_op(self, topic: str) -> dict:
        types = [s.msg_type for s in self._subs.get(topic, ()) if s.msg_type]
        op = {"op": "subscribe", "id": self._id("subscribe", topic), "topic": topic}
        if types:
            op["type"] = types[0]
        return op

    def _advertise_op(self, topic: str, msg_type: str) -> dict:
        return {"op": "advertise", "id": self._id("advertise", topic), "topic": topic, "type": msg_type}

    def _send(self, proto, op: dict) -> bool:
        """Encode here, write on the reactor thread — or drop it there if the socket closed."""
        if not _is_open(proto):
            return False
        try:
            payload = json.dumps(op, allow_nan=False).encode("utf8")
        except (TypeError, ValueError):  # not JSON, or NaN (the builders keep that out)
            return False
        from twisted.internet import reactor  # roslibpy's transport here is always twisted

        reactor.callFromThread(self._write, proto, payload)
        return True

    def _write(self, proto, payload: bytes) -> None:
        # On the reactor thread: the state cannot change under us here.
        from autobahn.exception import Disconnected

        if not _is_open(proto):
            self.unsent += 1
            return
        try:
            proto.sendMessage(payload, isBinary=False)
        except Disconnected:  # closed between the look and the write: the status says so
            self.unsent += 1


def _is_open(proto) -> bool:
    return getattr(proto, "state", None) in (None, getattr(proto, "STATE_OPEN", None))


def _start_reactor(ros) -> None:
    """Start the reactor thread once per process. Called under the registry lock (bridges are
    only built in acquire()), so two bridges created at once cannot both start it."""
    global _reactor_started
    if not _reactor_started:
        ros.factory.manager.run()
        _reactor_started = True


def _install_status_handler(proto, handler) -> None:
    # roslibpy registers no handler for rosbridge's "status" op and logs each one as an error;
    # ours shows it in the driver's status instead (why a subscription failed, for instance).
    handlers = getattr(proto, "_message_handlers", None)
    if isinstance(handlers, dict) and handlers.get("status") is None:
        handlers["status"] = handler


def _safely(function, *args) -> None:
    try:
        function(*args)
    except Exception:  # noqa: BLE001 - one driver's bug must not silence the others
        LOG.exception("ROS bridge callback %r failed", function)
