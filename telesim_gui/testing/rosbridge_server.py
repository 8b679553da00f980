"""A stand-in for rosbridge_server (no ROS can run here): a websocket server speaking the
rosbridge v2 protocol's topic ops on 127.0.0.1, for testing the ROS drivers end to end.

It records every op a client sends (advertise, unadvertise, subscribe, unsubscribe, publish, …)
as the decoded JSON object, keeps who subscribes to what, and lets a test publish a message to
every subscriber of a topic — as rosbridge does when a ROS node publishes. A client's publish is
relayed to the other clients subscribed to that topic, as it would be through ROS. It can be
stopped and started again on the same port, so tests can take the bridge away and bring it back.

The asyncio loop runs in a thread of its own; every method is called from the test's thread.
"""

from __future__ import annotations

import asyncio
import json
import socket
import threading
import time
from collections.abc import Callable
from typing import Any

from websockets.asyncio.server import ServerConnection, serve


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class RosbridgeServer:
    def __init__(self, port: int | None = None) -> None:
        self.host = "127.0.0.1"
        self.port = port or _free_port()
        self._lock = threading.Lock()
        self._ops: list[dict[str, Any]] = []
        self._subscriptions: dict[ServerConnection, dict[str, set[str]]] = {}  # topic -> ids
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, name="rosbridge stand-in",
                                        daemon=True)
        self._thread.start()
        self._server = None

    # --- life cycle ---

    def start(self) -> RosbridgeServer:
        self._call(self._start())
        return self

    def stop(self) -> None:
        """Close the listening socket and every client connection (the bridge went away)."""
        self._call(self._stop())

    def shutdown(self) -> None:
        self.stop()
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(timeout=2.0)

    def __enter__(self) -> RosbridgeServer:
        return self.start()

    def __exit__(self, *exc_info) -> None:
        self.shutdown()

    # --- what the test looks at ---

    def ops(self, op: str | None = None, topic: str | None = None) -> list[dict[str, Any]]:
        """The ops received so far (optionally only one op and/or one topic), oldest first."""
        with self._lock:
            return [m for m in self._ops
                    if (op is None or m.get("op") == op) and (topic is None or m.get("topic") == topic)]

    def messages(self, topic: str) -> list[dict[str, Any]]:
        """The `msg` of every publish a client sent on `topic`, oldest first."""
        return [m.get("msg") for m in self.ops("publish", topic)]

    def clear(self) -> None:
        with self._lock:
            self._ops.clear()

    def subscribers(self, topic: str) -> int:
        with self._lock:
            return sum(1 for topics in self._subscriptions.values() if topics.get(topic))

    @property
    def clients(self) -> int:
        with self._lock:
            return len(self._subscriptions)

    def wait_for(self, condition: Callable[[], Any], timeout: float = 5.0) -> Any:
        """Poll `condition` until it is truthy (returned) or `timeout` s pass (AssertionError)."""
        deadline = time.monotonic() + timeout
        while True:
            value = condition()
            if value:
                return value
            if time.monotonic() > deadline:
                raise AssertionError(f"timed out waiting for {condition}")
            time.sleep(0.01)

    # --- what the test does ---

    def publish(self, topic: str, msg: Any, raw: str | None = None) -> int:
        """Send `msg` to every subscriber of `topic` (or `raw` text as it is); how many got it."""
        text = raw if raw is not None else json.dumps({"op": "publish", "topic": topic, "msg": msg})
        return self._call(self._send_to_subscribers(topic, text))

    # --- inside the loop ---

    def _call(self, coroutine):
        return asyncio.run_coroutine_threadsafe(coroutine, self._loop).result(timeout=5.0)

    async def _start(self) -> None:
        if self._server is None:
            self._server = await serve(self._handle, self.host, self.port)

    async def _stop(self) -> None:
        if self._server is not None:
            self._server.close(close_connections=True)
            await self._server.wait_closed()
            self._server = None

    async def _handle(self, connection: ServerConnection) -> None:
        with self._lock:
            self._subscriptions[connection] = {}
        try:
            async for text in connection:
                try:
                    message = json.loads(text)
                except ValueError:
                    continue  # rosbridge answers with a status message; nothing to record
                if isinstance(message, dict):
                    await self._on_op(connection, message)
        except Exception:  # noqa: BLE001 - a client going away mid-message is normal here
            pass
        finally:
            with self._lock:
                self._subscriptions.pop(connection, None)

    async def _on_op(self, connection: ServerConnection, message: dict[str, Any]) -> None:
        op, topic = message.get("op"), message.get("topic")
        with self._lock:
            self._ops.append(message)
            topics = self._subscriptions.get(connection, {})
            if op == "subscribe" and isinstance(topic, str):
                topics.setdefault(topic, set()).add(str(message.get("id")))
            elif op == "unsubscribe" and isinstance(topic, str):
                ids = topics.get(topic, set())
                if message.get("id") is None:
                    ids.clear()
                ids.discard(str(message.get("id")))
        if op == "publish" and isinstance(topic, str):
            relay = json.dumps({"op": "publish", "topic": topic, "msg": message.get("msg")})
            await self._send_to_subscribers(topic, relay, skip=connection)

    async def _send_to_subscribers(self, topic: str, text: str, skip=None) -> int:
        with self._lock:
            targets = [c for c, topics in self._subscriptions.items()
                       if topics.get(topic) and c is not skip]
        sent = 0
        for connection in targets:
            try:
                await connection.send(text)
                sent += 1
            except Exception:  # noqa: BLE001 - a closing client misses the message, as on ROS
                pass
        return sent
