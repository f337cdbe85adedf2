import subprocess
import sys

import numpy as np
import pytest

from cgda_gym import FeatureTrajectory, Generalization, generalize
from cgda_gym.app.cli import main


def write_demos(folder, shape, count, rng, prefix):
    paths = []
    for k in range(count):
        n = int(rng.integers(30, 50))
        tau = np.linspace(0, 1, n)
        traj = FeatureTrajectory(tau * 5, np.column_stack([shape(tau), 0.5 * shape(tau)])
                                 + rng.normal(0, 0.02, (n, 2)), ["x", "y"])
        paths.append(str(traj.save(folder / f"{prefix}{k}.csv")))
    return paths


@pytest.fixture
def files(tmp_path):
    rng = np.random.default_rng(0)
    return {"up": write_demos(tmp_path, lambda t: t, 4, rng, "up"),
            "down": write_demos(tmp_path, lambda t: 1 - t, 4, rng, "down")}


def test_generalize_writes_a_generalization_and_plot(tmp_path, files, capsys):
    out, fig = tmp_path / "up.npz", tmp_path / "up.png"
    assert main(["generalize", *files["up"], "-o", str(out), "--n-intervals", "4",
                 "--plot", str(fig)]) == 0
    gen = Generalization.load(out)
    expected = generalize([FeatureTrajectory.load(f) for f in files["up"]], n_intervals=4)
    np.testing.assert_allclose(gen.points, expected.points)
    assert fig.stat().st_size > 10_000
    assert "K=4" in capsys.readouterr().out


def test_recognize_prints_labels_and_table(tmp_path, files, capsys):
    main(["generalize", *files["down"][:3], "-o", str(tmp_path / "down.npz")])
    capsys.readouterr()
    code = main(["recognize", "--reference", "up=" + ",".join(files["up"][:3]),
                 "--reference", f"down={tmp_path / 'down.npz'}",
                 files["up"][3], files["down"][3]])
    out = capsys.readouterr().out
    assert code == 0
    assert "up3.csv: up\n" in out and "down3.csv: down\n" in out
    assert "down3.csv " in out and "accuracy" not in out  # no true labels on the command line


@pytest.mark.parametrize("argv, message", [
    (["recognize", "--reference", "nonsense", "q.csv"], "action must be one of"),
    (["recognize", "--reference", "=x.csv", "q.csv"], "expected ACTION or NAME=FILE"),
    (["generalize", "missing.csv", "-o", "x.npz"], "no such trajectory file"),
])
def test_usage_errors_are_clear(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"cgda {argv[0]}: error:") and message in err


def test_bad_column_error_names_file(tmp_path, files, capsys):
    code = main(["generalize", files["up"][0], "-o", str(tmp_path / "g.npz"), "--columns", "9"])
    assert code == 2
    err = capsys.readouterr().err
    assert "up0.csv" in err and "column index 9 out of range" in err


def test_console_script_loo_on_real_data(xgnitive_root):
    result = subprocess.run([sys.executable, "-m", "cgda_gym", "loo", "--dataset", str(xgnitive_root),
                             "--sensor", "teo/rightArm", "--features", "x,y,z"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.count("accuracy: 8/8 = 100%") == 2
    assert "summary" in result.stdout


def test_an_interrupted_command_in_process_leaves_the_sigint_handler_as_it_was(monkeypatch, capsys):
    """cgda ignores a second Ctrl-C while it reports the first; called
    in-process (main), it puts the caller's handler back: else every later
    subprocess would inherit SIGINT ignored."""
    import signal

    import cgda_gym.app.cli as cli

    def interrupted(args):
        raise KeyboardInterrupt

    parser = cli.build_parser()
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    args = parser.parse_args(["score", "x"])
    monkeypatch.setattr(args, "run", interrupted, raising=False)
    monkeypatch.setattr(parser, "parse_args", lambda argv=None: args)
    before = signal.getsignal(signal.SIGINT)
    assert main(["score", "x"]) == cli.INTERRUPTED
    assert "interrupted" in capsys.readouterr().err
    assert signal.getsignal(signal.SIGINT) is before


def test_help_agents_lists_the_gas_options_and_the_advice_names_one_per_agent(capsys):
    """``cgda execute --help-agents`` lists each built-in agent's options with
    their defaults (the GA's waypoint_share among them); a run not at human
    level is told to double its budget and given an option of its own agent."""
    from cgda_gym.app.commands.summary import advice

    with pytest.raises(SystemExit) as stop:
        main(["execute", "--help-agents"])
    assert stop.value.code == 0
    listing = capsys.readouterr().out
    assert "waypoint_share (default 0.0): the share of mutations that move one" in listing
    assert "population: individuals (default 6" in listing
    ga, cmaes = advice({"agent": "ga", "budget": 3000}), advice({"agent": "cmaes", "budget": None})
    assert "--max-evals 6000" in ga and "ga waypoint_share=0.5" in ga and "--agent cmaes" in ga
    assert "a larger --max-evals" in cmaes and "cmaes sigma0=0.3" in cmaes and "--agent ga" in cmaes
    # from what the run measured: where it started, the reach, a folder to extend
    home = advice({"agent": "cmaes", "budget": 300, "start": {"init": "home", "source": "home"}}, "runs/x")
    assert "--init best (the default)" in home
    assert "cgda execute --resume runs/x --max-evals 600 goes on where this run stopped" in home
    far = advice({"agent": "ga", "budget": 300, "start": {"init": "best", "reach": "the reference leaves "
                                                           "the arm's reach at 2.0 s of 4.0 s"}})
    assert "demonstrations the arm can follow (the reference leaves the arm's reach at 2.0 s" in far
    assert "--init" not in far
    replayed = advice({"agent": "replay", "budget": 1})
    assert "a search from the replay: --agent cmaes" in replayed and "--max-evals" not in replayed
    using = advice({"agent": "ga", "budget": 3000, "config": {"agent_options": {"waypoint_share": 0.5}}})
    assert "ga waypoint_share=0, the default" in using and "waypoint_share=0.5" not in using


def test_an_unexpected_error_is_one_line_and_debug_shows_the_traceback(monkeypatch, capsys):
    """The last line of defence: a bug of ours (here a command that divides
    by zero) ends in one line naming the command and where to report it,
    exit status 70; --debug, before or after the command, lets it raise."""
    from cgda_gym.app import cli

    monkeypatch.setattr(cli, "cmd_variants", lambda args: 1 / 0)
    assert main(["variants"]) == 70
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("cgda variants: internal error: ZeroDivisionError")
    assert "report it" in err and "--debug" in err
    for argv in (["--debug", "variants"], ["variants", "--debug"]):
        with pytest.raises(ZeroDivisionError):
            main(argv)


def test_an_error_message_cannot_drive_the_terminal(tmp_path, capsys):
    """A file's name (or stored text) in a message is shown with its control
    characters escaped: no terminal escape reaches the user's terminal."""
    name = tmp_path / "demo\x1b[2J\x07.csv"
    assert main(["generalize", str(name), "-o", str(tmp_path / "g.npz")]) == 2
    err = capsys.readouterr().err
    assert "\x1b" not in err and "\x07" not in err and "\\x1b[2J\\x07" in err
