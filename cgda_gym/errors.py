"""The one base class of the errors a user's input causes.

Every error of ours that says "your input is wrong" derives from
:class:`UserError`: a run's settings (``ConfigError``), a result file
(``ResultError``), a bench config (``BenchError``), a robot file
(``RobotError``), a trajectory file (``TrajectoryError``, here), a checkpoint
(``CheckpointError``), a busy folder (``FolderBusy``), a discrepancy beyond a
float's range (``DiscrepancyOverflow``), and the shared checks of
:mod:`cgda_gym.validation` and :mod:`cgda_gym.limits`. The command line
catches this class and prints its message as one line; any other exception
is a bug of ours, reported as one.

This module imports nothing; every layer and the agents may import it.
"""

__all__ = ["UserError", "TrajectoryError", "UnknownName"]


class UserError(ValueError):
    """An input of the user's is wrong: a file, an argument, a setting.

    The message names the input at fault (the file, line and column, or the
    argument) and the fix; the command line prints it as one line
    (``cgda COMMAND: error: ...``), without a traceback. A ValueError, so
    that callers catching ValueError still catch it.
    """


class TrajectoryError(UserError):
    """Malformed trajectory data. The message names the source and, where it
    applies, the line or sample at fault."""


class UnknownName(UserError, KeyError):
    """A name the user gave (a feature, an agent, a sampler) is not among the
    known ones; the message lists them. A KeyError too, so that ``except
    KeyError`` still catches it; printed as its message, unquoted."""

    __str__ = BaseException.__str__
