"""cgda_gym's shared checks and bounds as the agents use them, imported on
first use: ``import agents`` loads neither cgda_gym nor gymnasium (importing
cgda_gym registers its environments with gymnasium). An agent module imports
this one as ``shared``, and calls ``shared.check_int(...)`` and reads
``shared.limits.MAX_BUDGET`` when it runs, never at import."""

from __future__ import annotations

#: the checks of :mod:`cgda_gym.validation` the agents call
VALIDATION = ("check_int", "check_float", "check_format_version", "check_regular_file", "differences",
              "read_npz")


def __getattr__(name: str):
    if name == "limits":
        from cgda_gym import limits
        return limits
    if name in VALIDATION:
        from cgda_gym import validation
        return getattr(validation, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
