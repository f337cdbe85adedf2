"""Argument checks shared by the public functions: one wording everywhere."""

from __future__ import annotations

import numbers


def check_int(value, name: str, minimum: int) -> int:
    """``value`` as an int, or ValueError naming ``name`` unless it is an
    integer (not a bool) of at least ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)
