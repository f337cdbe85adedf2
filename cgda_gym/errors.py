"""The errors a user's input raises, in one place below every layer."""

from __future__ import annotations

__all__ = ["TrajectoryError"]


class TrajectoryError(ValueError):
    """Malformed trajectory data. The message names the source and, where it
    applies, the line or sample at fault."""
