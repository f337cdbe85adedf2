"""How an error of a run names an option: to a Python caller, as the
parameter it passes (``overwrite=True``); on the command line, as the flag
(``--overwrite``).

A message is written once, as a function of the option namer ``say``::

    raise named(ConfigError, lambda say: f"{out} holds a run: add {say('overwrite', True)}")

``str(err)`` then names the parameter, and :func:`command_line` (what
``cgda`` prints) the flag: ``say("out", path)`` is ``out='PATH'`` or
``--out PATH``, ``say("out")`` ``out`` or ``--out``, ``say("resume", path)``
``resume('PATH')`` or ``cgda execute --resume PATH``.
"""

from __future__ import annotations

import os
from collections.abc import Callable

__all__ = ["named", "command_line", "Say"]

_BARE = object()


class Say:
    """Names an option as a parameter, or with ``flags`` as a command-line flag."""

    def __init__(self, *, flags: bool):
        self.flags = flags

    def __call__(self, name: str, value=_BARE) -> str:
        if isinstance(value, os.PathLike):
            value = os.fspath(value)
        if self.flags:
            flag = "--" + name.replace("_", "-")
            if value is _BARE or value is True:
                return flag
            return f"cgda execute {flag} {value}" if name == "resume" else f"{flag} {value}"
        if name == "resume":   # a function of its own: resume(out)
            return "resume()" if value is _BARE else f"resume({value!r})"
        return name if value is _BARE else f"{name}={value!r}"

    def of(self, err: BaseException) -> str:
        """The message of ``err``, options named as this namer names them."""
        return command_line(err) if self.flags else str(err)


def named(error: Callable[[str], BaseException], message: Callable[[Say], str]) -> BaseException:
    """``error(message(...))`` naming parameters, with the message naming
    flags as its ``command_line``."""
    err = error(message(Say(flags=False)))
    err.command_line = message(Say(flags=True))
    return err


def command_line(err: BaseException) -> str:
    """What the command line says of ``err``: its message, options named as flags."""
    return getattr(err, "command_line", None) or str(err)
