"""Helpers of the tests that run ``cgda`` in their own process."""

from cgda_gym.app.cli import main

#: a short run: random search, two batches of 10 short episodes
SMALL = ["--agent", "random", "--max-evals", "20", "--batch", "10", "--env", "n_waypoints=3"]


def cgda(capsys, *argv):
    """(exit status, stdout, stderr) of ``cgda ARGV`` run in this process."""
    capsys.readouterr()
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err
