"""Putting a stand-in library where `import` finds it, for the length of a `with`: what the
stand-ins of pyopenvr, pyspacemouse and ur_rtde use outside pytest's monkeypatch (the
conformance suite enters them around each check)."""

from __future__ import annotations

import contextlib
import sys
import types
from collections.abc import Iterator, Mapping

_ABSENT = object()


@contextlib.contextmanager
def patched_modules(modules: Mapping[str, types.ModuleType]) -> Iterator[None]:
    """sys.modules[name] = module for each; what was there before (or nothing) comes back."""
    before = {name: sys.modules.get(name, _ABSENT) for name in modules}
    sys.modules.update(modules)
    try:
        yield
    finally:
        for name, old in before.items():
            if old is _ABSENT:
                sys.modules.pop(name, None)
            else:
                sys.modules[name] = old
