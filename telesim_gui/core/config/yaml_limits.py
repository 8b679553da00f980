"""How big a YAML file the app agrees to read: its size, how deep it nests, how many values it
holds once its aliases are expanded. Each kind of file has its limits and its name for the message.

Why it matters: PyYAML builds the document tree recursively, so a file of `[[[[…` ends in a
RecursionError, and its pure-Python scanner takes tens of seconds over a few megabytes; an alias
repeated inside an alias ("billion laughs") makes a few hundred bytes into a billion values that
validation then walks. So the size is checked before anything is parsed, and the nesting and
the value count are counted over the parser's event stream, which is a loop (never a recursion)
and stops at the first event over a limit, before any tree is built.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import yaml

# libyaml's parser where PyYAML was built with it (the PyPI wheels are): ~30× the pure-Python one.
EventParser = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@dataclass(frozen=True)
class YamlLimits:
    """`what` names the kind of file in the message: '… is over the 1 MB a robot profile may be'."""

    what: str
    max_bytes: int
    max_depth: int
    max_values: int


# The shipped profiles are 4–7 kB, nest 7 levels deep and hold under 700 values (Baxter, with its
# two arms and variants); the paper's protocol is 1.3 kB. 1 MB, 32 levels and 20,000 values leave
# a person's largest honest file (dozens of variants, long descriptions, questionnaires written
# out) far inside, while the worst file within them still reads in well under a second.
PROFILE_LIMITS = YamlLimits("a robot profile", max_bytes=1_000_000, max_depth=32, max_values=20_000)
PROTOCOL_LIMITS = YamlLimits("a study protocol", max_bytes=1_000_000, max_depth=32, max_values=20_000)


class YamlSyntaxError(ValueError):
    """Why a YAML file cannot be read as data: bad syntax, not text, or over a limit."""

    def __init__(self, message: str, line: int | None):
        self.line = line
        super().__init__(message)


class YamlOverLimit(YamlSyntaxError):
    """A file over one of its YamlLimits; the message names the limit."""


def size_text(size: int) -> str:
    """Bytes as a person reads them: '10.5 MB', '1 MB', '640 kB', '900 bytes' (decimal, like ls --si)."""
    for unit, scale in (("MB", 1_000_000), ("kB", 1_000)):
        if size >= scale:
            value = size / scale
            return f"{value:.0f} {unit}" if value == round(value) else f"{value:.1f} {unit}"
    return f"{size} bytes"


def read_bounded_bytes(path: Path, limits: YamlLimits) -> bytes:
    """The file's bytes, refused unread past `max_bytes` (a FIFO or /dev/zero too: it reads one more)."""
    with Path(path).open("rb") as fh:
        data = fh.read(limits.max_bytes + 1)
        if len(data) > limits.max_bytes:
            limit = size_text(limits.max_bytes)
            size = os.fstat(fh.fileno()).st_size
            if size <= limits.max_bytes:  # not a regular file: its length is unknown
                raise YamlOverLimit(f"is longer than the {limit} {limits.what} may be", None)
            said = size_text(size) if size > limits.max_bytes * 1.1 else f"{size:,} bytes"  # not "1.0 MB"
            raise YamlOverLimit(f"{said} is over the {limit} {limits.what} may be", None)
    return data


def check_shape(text: str, limits: YamlLimits) -> None:
    """Raise YamlOverLimit at the first collection nested past `max_depth` or the first value past
    `max_values`, aliases counted as what they expand to. Syntax errors pass through as PyYAML's."""
    parser = EventParser(text)
    try:
        _walk_events(parser, limits)
    except yaml.MarkedYAMLError as exc:
        # libyaml stops at 1,000 levels on its own, while still scanning ahead of the first
        # event, before this walk sees the depth: over the limit all the same, so said as such.
        if "maximum nesting depth" not in str(exc.problem):
            raise
        raise YamlOverLimit(f"nests deeper than the {limits.max_depth} levels {limits.what} may have",
                            exc.problem_mark.line + 1 if exc.problem_mark else None) from None
    finally:
        parser.dispose()


def _walk_events(parser, limits: YamlLimits) -> None:
    # One entry per open collection: [values inside so far, tallest child's height, anchor].
    open_: list[list] = []
    anchored: dict[str, tuple[int, int]] = {}  # anchor -> (values, height) of what it names
    total = 0
    while parser.check_event():
        event = parser.get_event()
        if isinstance(event, yaml.CollectionStartEvent):
            open_.append([1, 0, event.anchor])
            _depth(len(open_), event, limits)
            total += 1
        elif isinstance(event, yaml.CollectionEndEvent):
            values, child_height, anchor = open_.pop()
            _add(open_, anchored, anchor, values, child_height + 1)
        elif isinstance(event, yaml.ScalarEvent):
            _add(open_, anchored, event.anchor, 1, 0)
            total += 1
        elif isinstance(event, yaml.AliasEvent) and event.anchor in anchored:
            values, height = anchored[event.anchor]
            _depth(len(open_) + height, event, limits)
            _add(open_, anchored, None, values, height)
            total += values
        if total > limits.max_values:
            raise YamlOverLimit(f"holds more than the {limits.max_values:,} values {limits.what} may have"
                                " (aliases count as what they repeat)", _line(event))


def _add(open_: list[list], anchored: dict, anchor: str | None, values: int, height: int) -> None:
    if anchor is not None:
        anchored[anchor] = (values, height)
    if open_:
        open_[-1][0] += values
        open_[-1][1] = max(open_[-1][1], height)


def _depth(depth: int, event, limits: YamlLimits) -> None:
    if depth > limits.max_depth:
        raise YamlOverLimit(f"nests deeper than the {limits.max_depth} levels {limits.what} may have",
                            _line(event))


def _line(event) -> int | None:
    mark = event.start_mark
    return mark.line + 1 if mark is not None else None
