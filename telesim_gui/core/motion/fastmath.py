"""Small numpy helpers for the 500 Hz loop, where a wrapper's microseconds add up."""

from __future__ import annotations

import numpy as np


def clip(x, lo, hi):
    """np.clip without its dispatch wrapper (~10 µs a call on this machine, several a cycle)."""
    return np.minimum(np.maximum(x, lo), hi)
