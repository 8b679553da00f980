"""Which condition a participant meets first: the order rules of a within-subject study.

Participant numbers count from 1; participant 1 always gets the protocol's own order.

- fixed: everyone the same order (a pilot, or an order effect the study wants).
- alternating: odd numbers the protocol's order, even numbers its reverse.
- latin_square: the balanced Latin square of Williams (1949). Over a full cycle of rows every
  condition sits in every position equally often, and every condition follows every other one
  equally often, so first-order carry-over (learning from the previous robot) is balanced too.
  An even number of conditions needs n rows; an odd number needs 2n (the square and its mirror).
  For two conditions it is the same as alternating.
"""

from __future__ import annotations

from typing import Literal

Order = Literal["fixed", "alternating", "latin_square"]
ORDERS: tuple[str, ...] = ("fixed", "alternating", "latin_square")


def williams_rows(n: int) -> list[list[int]]:
    """The rows of a Williams design for n conditions (indices 0 … n−1)."""
    if n < 1:
        raise ValueError("needs at least one condition")
    # First row 0, 1, n−1, 2, n−2, …: the differences between neighbours are all distinct mod n,
    # which is what makes each shifted copy contribute every ordered pair exactly once.
    first, low, high = [0], 1, n - 1
    while len(first) < n:
        first.append(low)
        low += 1
        if len(first) < n:
            first.append(high)
            high -= 1
    rows = [[(c + shift) % n for c in first] for shift in range(n)]
    if n % 2:
        rows += [row[::-1] for row in rows]
    return rows


def cycle_length(order: Order, n: int) -> int:
    """How many consecutive participants it takes for the order rule to balance."""
    if order == "fixed" or n == 1:
        return 1
    if order == "alternating":
        return 2
    return len(williams_rows(n))


def condition_indices(order: Order, n: int, participant_number: int) -> list[int]:
    """The condition indices, in the order participant `participant_number` meets them."""
    if order == "fixed":
        return list(range(n))
    if order == "alternating":
        forward = list(range(n))
        return forward if participant_number % 2 else forward[::-1]
    if order == "latin_square":
        rows = williams_rows(n)
        return rows[(participant_number - 1) % len(rows)]
    raise ValueError(f"unknown order '{order}' (use one of {', '.join(ORDERS)})")
