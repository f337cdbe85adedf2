"""What the ``cgda`` process (and each bench job's) sets for itself: MuJoCo's
warnings on the console alone, and a SIGTERM that winds down as a Ctrl-C."""

from __future__ import annotations

__all__ = ["keep_mujoco_log_on_console", "wind_down_on_sigterm"]


def wind_down_on_sigterm() -> None:
    """A SIGTERM raises KeyboardInterrupt, as a Ctrl-C does (the ``cgda``
    process and its bench jobs); a second one is ignored, so the wind-down
    is not cut short."""
    import signal

    def terminated(signum, frame):
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, terminated)


def keep_mujoco_log_on_console() -> None:
    """MuJoCo's warnings (an unstable simulation) to the console alone, not
    appended to MUJOCO_LOG.TXT in the current folder: a file no one asked
    for (the ``cgda`` process and its bench jobs). A MuJoCo without
    ``MjLogConfig`` keeps its own way."""
    import mujoco

    if not hasattr(mujoco, "MjLogConfig"):
        return
    log = mujoco.MjLogConfig.get()
    log.logto_file = False
    log.set()
