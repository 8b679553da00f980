"""What rosbridge says about one of our ops, read from where it says it.

rosbridge_suite (ROS 1 0.11.x and ROS 2 1.x alike) refuses an op — a subscription whose type
conflicts with the topic's publisher, a type it cannot load or infer — by logging it, not by
answering on the websocket: the protocol's "status" op is documented but its Protocol.log()
only writes to the node's log. That log is published on /rosout like every node's, as
"[Client 3] [id: <our op id>] subscribe: Tried to register topic …", so the bridge subscribes
to /rosout and reads the lines that carry its own op ids. A bridge that does send "status"
messages (the protocol's experimental op) names the op in their "id", read the same way.

Op ids are `<tag>:<op>:<topic>`; the tag is unique to one connection of this process, so two
programs on one rosbridge never read each other's refusals.
"""

from __future__ import annotations

import itertools
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass

ROSOUT = "/rosout"
_counter = itertools.count(1)
# "[Client 3] [id: telesim-41-1:subscribe:/RightHand/pose] subscribe: Tried to register …"
_ROSOUT_LINE = re.compile(r"\[id: (?P<id>[^\]]+)\]\s*(?:\w+:\s*)?(?P<detail>.*)", re.DOTALL)


@dataclass(frozen=True)
class Refusal:
    op: str  # subscribe | advertise | publish | unsubscribe | unadvertise
    topic: str
    detail: str  # rosbridge's own words

    def sentence(self, address: str) -> str:
        what = {"subscribe": "subscription to", "advertise": "advertisement of"}.get(self.op, f"{self.op} on")
        return f"rosbridge at {address} refused the {what} {self.topic}: {self.detail}"


def new_tag() -> str:
    return f"telesim-{os.getpid()}-{next(_counter)}"


def op_id(tag: str, op: str, topic: str) -> str:
    return f"{tag}:{op}:{topic}"


def _from_id(tag: str, ident: object, detail: str) -> Refusal | None:
    if not isinstance(ident, str) or not ident.startswith(tag + ":"):
        return None
    op, _, topic = ident[len(tag) + 1:].partition(":")
    return Refusal(op, topic, detail.strip()) if topic else None


def from_rosout(tag: str, msg: object) -> Refusal | None:
    """A rosgraph_msgs/Log (ROS 1) or rcl_interfaces/Log (ROS 2) → our refused op, if it is one."""
    text = msg.get("msg") if isinstance(msg, Mapping) else None
    if not isinstance(text, str) or tag not in text:
        return None
    found = _ROSOUT_LINE.search(text)
    return _from_id(tag, found["id"], found["detail"]) if found else None


def from_status(tag: str, message: object) -> Refusal | None:
    """A rosbridge "status" op (roslibpy hands it over as a Message, a mapping) naming one of
    our ops by its id → that op, refused."""
    if not isinstance(message, Mapping) or message.get("level") not in ("error", "warning", "warn"):
        return None
    return _from_id(tag, message.get("id"), str(message.get("msg", "")))
