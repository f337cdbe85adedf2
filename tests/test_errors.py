"""The user's errors share one base class, :class:`cgda_gym.errors.UserError`;
the command line prints one as a plain line, and anything else as a bug of
ours (one line naming the command and where to report it; ``--debug`` the
traceback)."""

import pytest

from cgda_gym.app.cli import main
from cgda_gym.errors import UserError


def test_every_user_error_class_is_a_user_error():
    from agents.checkpoint import CheckpointError, ReplayError
    from cgda_gym.app.bench.config import BenchError
    from cgda_gym.app.config import ConfigError
    from cgda_gym.app.folders import FolderBusy
    from cgda_gym.app.results import ResultError
    from cgda_gym.core.dtw import DiscrepancyOverflow
    from cgda_gym.core.trajectory import TrajectoryError
    from cgda_gym.world.robot import RobotError

    for error in (CheckpointError, ReplayError, BenchError, ConfigError, FolderBusy, ResultError,
                  DiscrepancyOverflow, TrajectoryError, RobotError):
        assert issubclass(error, UserError) and issubclass(error, ValueError), error
    assert issubclass(DiscrepancyOverflow, OverflowError)


def test_the_shared_checks_raise_user_errors(monkeypatch):
    from cgda_gym import limits
    from cgda_gym.validation import check_choice, check_float, check_int

    with pytest.raises(UserError, match="seed must be an integer >= 0, got True"):
        check_int(True, "seed", 0)
    with pytest.raises(UserError, match="x must be a finite number"):
        check_float(float("nan"), "x")
    with pytest.raises(UserError, match="must be one of 'a', 'b'"):
        check_choice("c", "kind", ("a", "b"))
    monkeypatch.setenv("CGDA_RAY_CONNECT_TIMEOUT_S", "-1")
    with pytest.raises(UserError, match=r"\$CGDA_RAY_CONNECT_TIMEOUT_S must be a positive number"):
        limits.ray_connect_timeout_s()


def _raising(error):
    def command(args):
        raise error
    return command


def test_a_user_error_or_a_file_systems_error_is_one_plain_line(monkeypatch, capsys):
    from cgda_gym.app import cli

    assert cli.USER_ERRORS[:2] == (UserError, OSError)

    monkeypatch.setattr(cli, "cmd_variants", _raising(UserError("--thing 3: at most 2; give 2 or fewer")))
    assert main(["variants"]) == 2
    assert capsys.readouterr().err == "cgda variants: error: --thing 3: at most 2; give 2 or fewer\n"
    missing = FileNotFoundError(2, "No such file or directory", "demo.csv")
    monkeypatch.setattr(cli, "cmd_variants", _raising(missing))
    assert main(["variants"]) == 2
    assert capsys.readouterr().err == "cgda variants: error: [Errno 2] No such file or directory: 'demo.csv'\n"
    monkeypatch.setattr(cli, "cmd_variants", _raising(UserError("--thing 3")))
    with pytest.raises(UserError, match="--thing 3"):   # --debug: the traceback
        main(["variants", "--debug"])


@pytest.mark.parametrize("error", [ZeroDivisionError("division by zero"), TypeError("unsupported operand"),
                                   AttributeError("'NoneType' object has no attribute 'shape'")])
def test_any_other_error_is_a_bug_of_ours(monkeypatch, capsys, error):
    """A TypeError or AttributeError reaching the user is a bug: the internal
    error's one line, exit status 70 (EX_SOFTWARE), and --debug, before or
    after the command, lets it raise."""
    from cgda_gym.app import cli

    monkeypatch.setattr(cli, "cmd_variants", _raising(error))
    assert main(["variants"]) == 70
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith(f"cgda variants: internal error: {type(error).__name__}: {error}; please report it")
    assert "--debug shows the traceback" in err
    for argv in (["--debug", "variants"], ["variants", "--debug"]):
        with pytest.raises(type(error)):
            main(argv)


UNSTABLE = """
import mujoco, sys
if sys.argv[1] == "cli":
    from cgda_gym.app.cli import _check_environment
    _check_environment()
model = mujoco.MjModel.from_xml_string(
    '<mujoco><worldbody><body><freejoint/><geom size=".1"/></body></worldbody></mujoco>')
data = mujoco.MjData(model)
data.qvel[:] = float("nan")
mujoco.mj_step(model, data)
assert data.warning[mujoco.mjtWarning.mjWARN_BADQVEL].number == 1
"""


def test_the_command_line_leaves_no_mujoco_log_in_the_folder_it_runs_in(tmp_path):
    """An unstable simulation makes MuJoCo warn; by itself it also appends the
    warning to MUJOCO_LOG.TXT in the current folder, a file no user asked
    for: the command line keeps it to the console."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    for how, leaves_a_log in (("plain", True), ("cli", False)):
        folder = tmp_path / how
        folder.mkdir()
        done = subprocess.run([sys.executable, "-c", UNSTABLE, how], cwd=folder, env=env,
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        assert "The simulation is unstable" in done.stdout + done.stderr
        assert (folder / "MUJOCO_LOG.TXT").exists() is leaves_a_log, how
