"""UDP pose source: the datagram format of docs/pose-stream.md, on real loopback sockets.

Only 127.0.0.1 is ever bound or sent to. Every wait is bounded.
"""

from __future__ import annotations

import json
import math
import random
import socket
import threading
import time
from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from telesim_gui.core.devices.pose_source import RateMeter
from telesim_gui.core.devices.udp import udp_source
from telesim_gui.core.devices.udp.udp_source import (
    DROP_REASONS,
    MAX_DATAGRAM,
    SKIP_REASONS,
    UdpPoseSource,
    parse_datagram,
    parse_source_url,
)
from telesim_gui.core.messages.sample import PoseSample

LOOPBACK = "127.0.0.1"
REQUIRED = ("v", "id", "t", "p", "q", "grip", "engage", "valid", "frame")


def message(**changes) -> dict:
    obj = {
        "v": 1,
        "id": "right",
        "t": 12.345678,
        "p": [0.31, 1.02, -0.25],
        "q": [0, 0, 0, 1],
        "grip": 0.0,
        "engage": True,
        "valid": True,
        "frame": "steamvr",
    }
    obj.update(changes)
    return obj


def encode(obj) -> bytes:
    return json.dumps(obj).encode("utf-8")


def wait_until(predicate, timeout: float = 3.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.001)
    return predicate()


def accounted(source: UdpPoseSource) -> int:
    status = source.status()
    return status.received + status.dropped_total


@pytest.fixture
def source():
    src = UdpPoseSource(LOOPBACK, 0, device_id="right")
    src.connect()
    yield src
    src.close()


@pytest.fixture
def send(source):
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

    def _send(data: bytes) -> None:
        sock.sendto(data, source.address)

    yield _send
    sock.close()


# --- on the socket ---


def test_valid_datagram_becomes_a_sample_field_by_field(source, send):
    assert source.latest() is None
    before = time.monotonic()
    send(encode(message(p=[1, 2, -3], q=[0.0, 0.7071, 0, 0.7071], grip=0.25, engage=False)))
    assert wait_until(lambda: source.latest() is not None)
    after = time.monotonic()
    sample = source.latest()
    assert isinstance(sample, PoseSample)
    assert sample.t == 12.345678
    assert sample.position.dtype == float and sample.position.shape == (3,)
    assert sample.position.tolist() == [1.0, 2.0, -3.0]  # ints accepted where floats expected
    assert sample.orientation.dtype == float and sample.orientation.shape == (4,)
    assert sample.orientation.tolist() == [0.0, 0.7071, 0.0, 0.7071]
    assert sample.grip == 0.25 and isinstance(sample.grip, float)
    assert sample.engage is False and sample.valid is True
    assert sample.frame == "steamvr"
    assert before <= sample.received <= after
    assert sample.measured == sample.received  # the first sample of a sender dates its clock
    status = source.status()
    assert status.state == "connected" and status.received == 1 and status.dropped == {}
    assert status.rate_hz == pytest.approx(1.0)


def test_sample_arrays_are_read_only(source, send):
    send(encode(message()))
    assert wait_until(lambda: source.latest() is not None)
    with pytest.raises(ValueError):
        source.latest().position[0] = 5.0


def test_latest_is_the_newest_of_a_burst(source, send):
    t0 = time.monotonic()
    for i in range(50):
        # The sender's clock runs ahead of ours here, so however long the receiver takes, no
        # sample of the burst can be older than the first: none is stale, whatever the load.
        send(encode(message(t=t0 + i * 0.018)))
    assert wait_until(lambda: accounted(source) == 50)
    assert source.latest().t == t0 + 49 * 0.018
    status = source.status()
    # Datagrams read together with a newer one are never parsed: superseded, not errors.
    assert set(status.dropped) <= {"superseded"}
    assert status.received + status.dropped.get("superseded", 0) == 50


DROP_CASES = {
    "too_large": encode(message(pad="x" * 3000)),
    "not_utf8": b'{"v": 1, "id": "\xff\xfe"}',
    "not_json": b'{"v": 1, "id": "right",',
    "not_object": b"[1, 2, 3]",
    "missing_field": encode({k: v for k, v in message().items() if k != "grip"}),
    "wrong_type": encode(message(t="12.3")),
    "non_finite": encode(message(p=[float("nan"), 0.0, 0.0])),  # Python writes a NaN literal
    "bad_value": encode(message(grip=1.5)),
    "bad_version": encode(message(v=2)),
    "other_id": encode(message(id="left")),
}


@pytest.mark.parametrize("reason", sorted(DROP_CASES))
def test_each_drop_reason_is_counted(source, send, reason):
    send(DROP_CASES[reason])
    assert wait_until(lambda: source.status().dropped_total == 1)
    status = source.status()
    assert status.dropped == {reason: 1}
    assert status.received == 0 and source.latest() is None
    send(encode(message()))  # and the receiver carries on
    assert wait_until(lambda: source.latest() is not None)


def test_unknown_fields_are_ignored(source, send):
    send(encode(message(extra={"nested": [1, None, "x"]}, hand="right", seq=7)))
    assert wait_until(lambda: source.latest() is not None)
    assert source.status().dropped == {}


def test_only_the_chosen_id_is_listened_to(source, send):
    for n, (ident, t) in enumerate([("left", 1.0), ("right", 2.0), ("left", 3.0)], start=1):
        send(encode(message(id=ident, t=t)))
        assert wait_until(lambda n=n: accounted(source) == n)  # one by one: none superseded
    assert source.latest().t == 2.0
    assert source.status().dropped == {"other_id": 2}


def test_without_an_id_every_device_is_accepted():
    with UdpPoseSource(LOOPBACK, 0) as src, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        # The second t is 0.2 s ahead: a loaded machine delaying it cannot make it stale.
        s.sendto(encode(message(id="left", t=1.0)), src.address)
        assert wait_until(lambda: src.status().received == 1)
        s.sendto(encode(message(id="anything", t=1.2)), src.address)
        assert wait_until(lambda: src.status().received == 2)
        assert src.latest().t == 1.2


def test_a_parser_bug_does_not_kill_the_receiver(source, send, monkeypatch):
    real = udp_source.parse_datagram

    def buggy(data, device_id, received=None):
        if data == b"boom":
            raise RuntimeError("bug")
        return real(data, device_id, received)

    monkeypatch.setattr(udp_source, "parse_datagram", buggy)
    send(b"boom")
    assert wait_until(lambda: accounted(source) == 1)  # parsed, not superseded by the next
    send(encode(message()))
    assert wait_until(lambda: source.latest() is not None)
    status = source.status()
    assert status.dropped == {"internal_error": 1}
    assert "bug" in status.last_error and status.state == "connected"


@pytest.mark.parametrize("host", ["0.0.0.0", "", "::", "192.168.1.5", "tracker.example.org"])
def test_non_loopback_listening_needs_allow_remote(host):
    with pytest.raises(ValueError, match="remote=true"):
        UdpPoseSource(host, 9870)
    UdpPoseSource(host, 9870, allow_remote=True)  # constructing is allowed; never bound here


@pytest.mark.parametrize("host", ["127.0.0.1", "127.0.0.2", "::1", "localhost"])
def test_loopback_hosts_are_allowed(host):
    assert UdpPoseSource(host, 0).status().state == "disconnected"


@pytest.mark.parametrize("port", [-1, 65536, "9870", True, 1.5])
def test_bad_ports_are_refused(port):
    with pytest.raises(ValueError, match="port"):
        UdpPoseSource(LOOPBACK, port)


def test_close_is_prompt_and_frees_the_port():
    src = UdpPoseSource(LOOPBACK, 0, device_id="right")
    assert src.address is None
    src.connect()
    host, port = src.address
    assert host == LOOPBACK and port != 0
    (thread,) = [t for t in threading.enumerate() if t.name == f"pose {src.name}"]  # its receiver
    started = time.monotonic()
    src.close()
    assert time.monotonic() - started < 1.0
    assert not thread.is_alive()
    assert src.status().state == "disconnected" and src.address is None and src.latest() is None
    src.close()  # twice is fine
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind((LOOPBACK, port))  # raises if still bound
    again = UdpPoseSource(LOOPBACK, port)  # and the source itself can listen there again
    with again:
        assert again.address == (LOOPBACK, port)


def test_a_busy_port_is_an_error_status():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind((LOOPBACK, 0))
        src = UdpPoseSource(LOOPBACK, taken.getsockname()[1])
        with pytest.raises(OSError):
            src.connect()
        status = src.status()
        assert status.state == "error" and "cannot listen" in status.last_error
        src.close()
        assert src.status().state == "error"  # the failure stays visible


def test_rate_meter_counts_the_last_second():
    now = [0.0]
    meter = RateMeter(clock=lambda: now[0])
    for t in (0.0, 0.25, 0.5, 0.75):  # binary-exact times, so the window edge is unambiguous
        now[0] = t
        meter.record()
    now[0] = 0.9
    assert meter.rate() == 4.0
    now[0] = 1.1  # the event at 0.0 is now more than a second old
    assert meter.rate() == 3.0
    now[0] = 2.0
    assert meter.rate() == 0.0


# --- URLs ---


@pytest.mark.parametrize(
    ("url", "expected"),
    [
        ("udp://127.0.0.1:9870?id=right", ("127.0.0.1", 9870, "right")),
        ("udp://localhost:5005?id=left", ("localhost", 5005, "left")),
        ("udp://[::1]:9870?id=r", ("::1", 9870, "r")),
        ("udp://127.0.0.1:9870", ("127.0.0.1", 9870, None)),
        ("udp://127.0.0.1?id=right", ("127.0.0.1", 9870, "right")),
        ("udp://127.0.0.1:0/?id=a%20b", ("127.0.0.1", 0, "a b")),
    ],
)
def test_source_urls(url, expected):
    parsed = parse_source_url(url)
    assert (parsed["host"], parsed["port"], parsed["device_id"]) == expected


@pytest.mark.parametrize(
    ("url", "problem"),
    [
        ("tcp://127.0.0.1:9870?id=r", "udp://"),
        ("127.0.0.1:9870", "udp://"),
        ("udp://:9870?id=r", "missing host"),
        ("udp://127.0.0.1:port?id=r", "port"),
        ("udp://127.0.0.1:70000?id=r", "port"),
        ("udp://127.0.0.1:9870/topic?id=r", "path"),
        ("udp://127.0.0.1:9870?id=", "id"),
        ("udp://127.0.0.1:9870?id=a&id=b", "id"),
        ("udp://127.0.0.1:9870?ID=r", "unknown option"),
        ("udp://127.0.0.1:9870?id", "query"),
    ],
)
def test_bad_source_urls(url, problem):
    with pytest.raises(ValueError, match=problem):
        parse_source_url(url)


# --- the parser on its own ---


def text_with(field: str, literal: str) -> bytes:
    """A valid message whose `field` is replaced by raw JSON text (for literals dumps won't write)."""
    return encode(message(**{field: "@@"})).replace(b'"@@"', literal.encode())


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        (b"", "not_json"),
        (b"\xef\xbb\xbf" + encode(message()), "not_json"),  # a BOM is not JSON
        (b"\xed\xa0\x80", "not_utf8"),  # an encoded surrogate
        (b"null", "not_object"),
        (b'"text"', "not_object"),
        (b"[" * 1500 + b"]" * 500, "not_json"),
        (encode(message(v=1.0)), "wrong_type"),
        (encode(message(v=True)), "wrong_type"),
        (encode(message(v="1")), "wrong_type"),
        (encode(message(id=7)), "wrong_type"),
        (encode(message(t=True)), "wrong_type"),  # bools are not numbers
        (encode(message(p=[0, False, 0])), "wrong_type"),
        (encode(message(p=[0, 0])), "wrong_type"),
        (encode(message(q=[0, 0, 0, 1, 0])), "wrong_type"),
        (encode(message(q={"x": 0})), "wrong_type"),
        (encode(message(p=[[0], [0], [0]])), "wrong_type"),
        (encode(message(grip=None)), "wrong_type"),
        (encode(message(engage=1)), "wrong_type"),
        (encode(message(valid="true")), "wrong_type"),
        (encode(message(frame=1)), "wrong_type"),
        (encode(message(frame="world")), "bad_value"),
        (encode(message(grip=-0.01)), "bad_value"),
        (text_with("t", "NaN"), "non_finite"),
        (text_with("grip", "Infinity"), "non_finite"),
        (text_with("q", "[0, 0, 0, -Infinity]"), "non_finite"),
        (text_with("t", "1e999"), "non_finite"),
        (text_with("p", f"[{10**400}, 0, 0]"), "non_finite"),  # too big for a double
        (encode(message(v=2, bogus=None)), "bad_version"),
        (encode({"v": 1}), "missing_field"),
        (encode({"v": 2, "pose": [0, 0, 0]}), "bad_version"),  # a future format, not "missing"
        (encode({"id": "right"}), "missing_field"),
    ],
)
def test_parser_reasons(data, reason):
    assert parse_datagram(data, "right") == reason


def test_nan_literals_are_refused_even_in_unknown_fields():
    # NaN/Infinity are not JSON at all, so such a datagram is malformed wherever they appear;
    # a legal but huge number in an unknown field is simply ignored like the field.
    assert parse_datagram(text_with("extra", "NaN"), "right") == "non_finite"
    assert isinstance(parse_datagram(text_with("extra", "1e999"), "right"), PoseSample)


def test_the_size_limit_is_inclusive():
    base = encode(message(pad=""))
    exact = encode(message(pad="x" * (MAX_DATAGRAM - len(base))))
    assert len(exact) == MAX_DATAGRAM
    assert isinstance(parse_datagram(exact, "right"), PoseSample)
    assert parse_datagram(exact[:-1] + b" }", "right") == "too_large"


def test_parser_defaults_received_to_now():
    before = time.monotonic()
    sample = parse_datagram(encode(message()), None)
    assert before <= sample.received <= time.monotonic()
    assert parse_datagram(encode(message()), None, received=5.0).received == 5.0


finite = st.floats(allow_nan=False, allow_infinity=False, width=64) | st.integers(-(10**6), 10**6)
json_scalars = st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=20)
json_values = st.recursive(
    json_scalars,
    lambda inner: (
        st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=8), inner, max_size=5)
    ),
    max_leaves=30,
)
valid_messages = st.fixed_dictionaries(
    {
        "v": st.just(1),
        "id": st.text(max_size=16),
        "t": finite,
        "p": st.lists(finite, min_size=3, max_size=3),
        "q": st.lists(finite, min_size=4, max_size=4),
        "grip": st.floats(0.0, 1.0) | st.sampled_from([0, 1]),
        "engage": st.booleans(),
        "valid": st.booleans(),
        "frame": st.sampled_from(["steamvr", "robot"]),
    }
)
strict_json_values = st.recursive(  # what a real JSON encoder can write: no NaN/Infinity
    st.none() | st.booleans() | finite | st.text(max_size=20),
    lambda inner: (
        st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=8), inner, max_size=5)
    ),
    max_leaves=30,
)
extras = st.dictionaries(
    st.text(max_size=8).filter(lambda k: k not in REQUIRED), strict_json_values, max_size=4
)


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=MAX_DATAGRAM + 200))
def test_property_any_bytes_give_a_sample_or_a_known_reason(data):
    result = parse_datagram(data, "right")
    assert isinstance(result, PoseSample) or result in DROP_REASONS


@settings(max_examples=300, deadline=None)
@given(json_values, st.sampled_from([None, "right"]))
def test_property_any_json_gives_a_sample_or_a_known_reason(value, device_id):
    result = parse_datagram(json.dumps(value).encode(), device_id)
    assert isinstance(result, PoseSample) or result in DROP_REASONS


@settings(max_examples=300, deadline=None)
@given(valid_messages, extras)
def test_property_valid_messages_round_trip(obj, extra):
    data = encode({**extra, **obj})
    result = parse_datagram(data, obj["id"], received=1.0)
    if len(data) > MAX_DATAGRAM:
        assert result == "too_large"
        return
    assert isinstance(result, PoseSample)
    assert result.t == float(obj["t"]) and result.grip == float(obj["grip"])
    assert result.position.tolist() == [float(x) for x in obj["p"]]
    assert result.orientation.tolist() == [float(x) for x in obj["q"]]
    assert (result.engage, result.valid, result.frame) == (
        obj["engage"],
        obj["valid"],
        obj["frame"],
    )
    assert result.received == 1.0
    assert parse_datagram(data, obj["id"] + "x") == "other_id"


# --- fuzz: hostile traffic on the socket ---

WRONG = {
    "v": [None, "1", 1.0, True, [1], 2, 0],
    "id": [None, 5, True, ["right"], {}, "left"],
    "t": [None, "1", True, [1.0], {}],
    "p": [None, "x", [0, 0], [0, 0, 0, 0], [0, "0", 0], [0, True, 0], [[0], [0], [0]], {}],
    "q": [None, [0, 0, 0], [0, 0, 0, None], "q", [0, 0, 0, 1, 1]],
    "grip": [None, "0.5", True, [0.5], 2.0, -0.1],
    "engage": [None, 1, 0, "true", []],
    "valid": [None, 1, 0, "false", {}],
    "frame": [None, 1, "STEAMVR", "world", ["robot"]],
}
NON_FINITE = ["NaN", "Infinity", "-Infinity", "1e999", "-1e400", str(10**330)]


def random_valid(rng: random.Random, t: float) -> dict:
    def num():
        return rng.choice([rng.uniform(-5, 5), rng.randint(-5, 5)])

    return message(
        t=t,
        p=[num() for _ in range(3)],
        q=[num() for _ in range(4)],
        grip=rng.random(),
        engage=rng.random() < 0.5,
        valid=rng.random() < 0.8,
        frame=rng.choice(["steamvr", "robot"]),
    )


def hostile(rng: random.Random) -> bytes:
    kind = rng.randrange(10)
    valid = encode(random_valid(rng, rng.uniform(0, 100)))
    if kind == 0:  # random bytes
        return rng.randbytes(rng.randrange(0, 300))
    if kind == 1:  # truncated valid JSON: every proper prefix lacks the closing brace
        return valid[: rng.randrange(len(valid))]
    if kind == 2:  # huge
        return encode(random_valid(rng, 1.0) | {"pad": "x" * 4096})
    if kind == 3:  # NaN / Infinity literals and numbers that overflow a double
        field = rng.choice(["t", "grip", "p", "q"])
        literal = rng.choice(NON_FINITE)
        if field in ("p", "q"):
            items = ["0"] * (3 if field == "p" else 4)
            items[rng.randrange(len(items))] = literal
            literal = "[" + ", ".join(items) + "]"
        return text_with(field, literal)
    if kind == 4:  # nested garbage
        depth = rng.randrange(1, 1000)
        opener, closer = rng.choice([("[", "]"), ('{"a":', "}")])
        body = opener * depth + rng.choice(["", "1", "null"]) + closer * rng.randrange(depth + 1)
        return body.encode()
    if kind == 5:  # a required field replaced by a wrong value
        field = rng.choice(REQUIRED)
        return encode(random_valid(rng, 1.0) | {field: rng.choice(WRONG[field])})
    if kind == 6:  # a required field missing
        obj = random_valid(rng, 1.0)
        del obj[rng.choice(REQUIRED)]
        return encode(obj)
    if kind == 7:  # valid JSON that is not an object
        return encode(rng.choice([None, 1, "right", [], [message()], 2.5, True]))
    if kind == 8:  # printable text that is not JSON
        return "".join(
            rng.choice('{}[]":,abc01 \u00e9\u4e2d') for _ in range(rng.randrange(1, 80))
        ).encode()
    return rng.randbytes(rng.randrange(2049, 4096))  # oversized random bytes


def test_fuzz_hostile_traffic_never_becomes_a_sample(source, send):
    rng = random.Random(20240611)
    n_hostile, batch = 3000, 100
    traffic: list[bytes | dict] = []  # a dict is a valid message, stamped with t when sent
    expected_drops: Counter[str] = Counter()
    while len(traffic) - sum(isinstance(d, dict) for d in traffic) < n_hostile:
        if rng.random() < 0.25:
            traffic.append(random_valid(rng, 0.0))
        else:
            data = hostile(rng)
            reason = parse_datagram(data, "right")
            assert isinstance(reason, str), data  # the generator itself must only make hostiles
            expected_drops[reason] += 1
            traffic.append(data)

    valid_by_t: dict[float, dict] = {}
    seen, t = 0, 0.0
    for start in range(0, len(traffic), batch):
        for item in traffic[start : start + batch]:
            if isinstance(item, dict):
                # The sender's clock, unique, so a seen sample names its datagram.
                t = max(time.monotonic(), t + 1e-6)
                item = valid_by_t[t] = {**item, "t": t}
            send(encode(item) if isinstance(item, dict) else item)
        # Let the receiver catch up before the next batch, so the kernel never drops any.
        assert wait_until(lambda end=start + batch: accounted(source) >= min(end, len(traffic)))
        sample = source.latest()
        if sample is not None:
            obj = valid_by_t[sample.t]  # KeyError would mean a hostile datagram got through
            assert sample.position.tolist() == [float(x) for x in obj["p"]]
            assert sample.frame == obj["frame"] and sample.valid == obj["valid"]
            assert all(
                math.isfinite(x) for x in np.concatenate([sample.position, sample.orientation])
            )
            seen += 1

    status = source.status()
    assert any(t.name == f"pose {source.name}" for t in threading.enumerate()) and status.state == "connected"
    assert status.last_error is None
    # Every datagram is accounted for: followed, dropped for a reason, or skipped because a
    # newer one waited behind it (never parsed, so its own reason is not known).
    assert status.received + status.dropped_total == len(traffic)
    assert 0 < status.received <= len(valid_by_t)
    assert set(status.dropped) <= set(expected_drops) | set(SKIP_REASONS)
    assert all(status.dropped.get(reason, 0) <= n for reason, n in expected_drops.items())
    assert seen > 0
    assert set(expected_drops) >= {"too_large", "not_json", "not_utf8", "non_finite", "wrong_type"}
