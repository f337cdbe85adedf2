"""Helpers of the tests that run ``cgda`` in their own process."""

import os
import signal

from cgda_gym.app.cli import main

#: a short run: random search, two batches of 10 short episodes
SMALL = ["--agent", "random", "--max-evals", "20", "--batch", "10", "--env", "n_waypoints=3"]


def cgda(capsys, *argv):
    """(exit status, stdout, stderr) of ``cgda ARGV`` run in this process."""
    capsys.readouterr()
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def as_a_terminal_starts_it() -> None:
    """A child's ``preexec_fn``: SIGINT handled by default and not blocked,
    in a session of its own, as a shell starts a foreground command (a test
    worker's SIGINT may be ignored or blocked: pytest-xdist and Ray leave it
    so, and a child inherits both); ``os.killpg(child.pid, SIGINT)`` is then a
    terminal's Ctrl-C."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    os.setsid()
