"""A minimal observer: core models announce changes without knowing who listens (or that Qt exists).

The UI connects a callback that re-emits on the Qt thread; tests connect plain functions.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Generic, TypeVar

T = TypeVar("T")


class Emitter(Generic[T]):
    def __init__(self) -> None:
        self._listeners: list[Callable[[T], None]] = []

    def connect(self, listener: Callable[[T], None]) -> None:
        self._listeners.append(listener)

    def disconnect(self, listener: Callable[[T], None]) -> None:
        self._listeners.remove(listener)

    def is_connected(self, listener: Callable[[T], None]) -> bool:
        return listener in self._listeners

    def emit(self, value: T) -> None:
        for listener in list(self._listeners):
            listener(value)
