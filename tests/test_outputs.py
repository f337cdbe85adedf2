"""Every output has an owner (cgda_gym.app.outputs): the files cgda generalize,
spec, select and demos write never go over an input, nor over a file cgda did
not write (or that was changed since) without --overwrite; a refused command
leaves nothing; a write is whole or absent, and the temporary file of a
killed one is removed by the next command writing into that folder."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from cgda_gym.app.cli import main
from cgda_gym.app.outputs import MANIFEST, Outputs

CORPUS = Path(__file__).resolve().parent / "fuzz_corpus"


@pytest.fixture
def demo(tmp_path):
    path = tmp_path / "demo.npz"
    path.write_bytes((CORPUS / "demo.npz").read_bytes())
    return path


def test_never_over_an_input(tmp_path, demo, capsys):
    before = demo.read_bytes()
    for argv in (["generalize", str(demo), "-o", str(demo)],
                 ["generalize", str(demo), "-o", str(demo), "--overwrite"],
                 ["generalize", str(demo), "-o", str(demo), "--plot", str(tmp_path / "g.png")]):
        assert main(argv) == 2
        assert "is one of the command's inputs" in capsys.readouterr().err
    assert demo.read_bytes() == before
    assert not (tmp_path / "g.png").exists()      # refused before any work: nothing written


def test_never_over_a_users_file_unless_asked(tmp_path, demo, capsys):
    mine = tmp_path / "g.npz"
    mine.write_bytes(b"my own notes")
    assert main(["generalize", str(demo), "-o", str(mine)]) == 2
    assert "cgda did not write it" in capsys.readouterr().err and mine.read_bytes() == b"my own notes"
    assert main(["generalize", str(demo), "-o", str(mine), "--overwrite"]) == 0
    assert mine.read_bytes()[:2] == b"PK"
    # what cgda wrote, it may write again; once edited, it is the user's
    assert main(["generalize", str(demo), "-o", str(mine)]) == 0
    mine.write_bytes(mine.read_bytes() + b"\0")
    assert main(["generalize", str(demo), "-o", str(mine)]) == 2
    assert "changed since" in capsys.readouterr().err


def test_demos_never_over_a_users_csv_or_plot(tmp_path, capsys):
    folder = tmp_path / "demos"
    folder.mkdir()
    (folder / "wax.png").write_bytes(b"my figure")
    assert main(["demos", "--action", "wax", "-n", "2", "-o", str(folder)]) == 2
    assert "wax.png: exists, and cgda did not write it" in capsys.readouterr().err
    assert sorted(p.name for p in folder.iterdir()) == ["wax.png"]     # refused before recording
    (folder / "wax.png").unlink()
    assert main(["demos", "--action", "wax", "-n", "2", "-o", str(folder)]) == 0
    written = {p.name for p in folder.iterdir()}
    assert {"wax-1.csv", "wax-2.csv", "wax.png", MANIFEST} == written


def test_a_killed_writes_temporary_file_is_removed_by_the_next_command(tmp_path, demo):
    # a process that is gone left its temporary file; one still running keeps its own
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True, check=True).stdout.strip()
    stale = tmp_path / f".g.cgda-tmp-{dead}.npz"
    stale.write_bytes(b"half a file")
    alive = tmp_path / f".h.cgda-tmp-{os.getpid()}.npz"
    alive.write_bytes(b"being written")
    assert main(["generalize", str(demo), "-o", str(tmp_path / "g.npz")]) == 0
    assert not stale.exists() and alive.exists()


def test_a_failed_write_leaves_neither_the_file_nor_its_temporary(tmp_path):
    outputs = Outputs("test")
    target = outputs.claim(tmp_path / "out.txt", "-o")

    def fails(path):
        path.write_text("half")
        raise RuntimeError("the disk is full")
    with pytest.raises(RuntimeError):
        outputs.write(target, fails)
    assert list(tmp_path.iterdir()) == []


def test_a_run_that_fails_before_its_first_tell_leaves_nothing(tmp_path, capsys):
    """random search never stops by itself: the refusal comes once the run
    has started; the folder then keeps nothing, and the retry the message
    advises is a fresh run."""
    out = tmp_path / "run"
    assert main(["execute", "--action", "wax", "--agent", "random", "--out", str(out)]) == 2
    assert "never stops by itself" in capsys.readouterr().err
    assert not out.exists()
    assert main(["execute", "--action", "wax", "--agent", "random", "--max-evals", "20", "--out", str(out)]) == 0


def test_the_temporary_file_of_a_killed_checkpoint_write_is_removed_when_the_run_goes_on(tmp_path):
    import shutil

    out = tmp_path / "run"
    shutil.copytree(CORPUS / "run", out)
    left = out / ".checkpoint.npz.k3j2h1g0.tmp"
    left.write_bytes(b"half a checkpoint")
    mine = out / ".notes.tmp"   # not a run's file: kept
    mine.write_bytes(b"mine")
    assert main(["execute", "--resume", str(out)]) == 0
    assert not left.exists() and mine.exists()


FILE_LIMIT = """
import resource, sys
from cgda_gym.app.cli import main
resource.setrlimit(resource.RLIMIT_FSIZE, (3000, 3000))   # Python ignores SIGXFSZ: writes fail with EFBIG
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("command", ["spec", "generalize"])
def test_a_write_past_the_file_size_limit_names_the_file_and_leaves_nothing(tmp_path, command):
    """A full disk or a file size limit (``ulimit -f``) fails the write: the
    message names the file, and neither it nor a temporary is left."""
    from cgda_gym.task.demos import record_demos

    files = [str(d.save(tmp_path / f"{d.source}.csv")) for d in record_demos("wax", 4, 0)]
    out = tmp_path / "out"
    target = out / ("w.toml" if command == "spec" else "w.npz")
    before = set(tmp_path.rglob("*"))
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    done = subprocess.run([sys.executable, "-c", FILE_LIMIT, command, *files, "-o", str(target)],
                          capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 2, done.stderr
    assert "cannot be written (File too large)" in done.stderr and "cgda-tmp" not in done.stderr
    assert ".writing" not in done.stderr
    left = {p for p in set(tmp_path.rglob("*")) - before if p.is_file()}
    assert left == set(), left


def test_writers_refuse_a_fifo_or_a_device_where_their_file_would_go(tmp_path):
    """Saving onto a FIFO would block forever, onto a device pour into it, and
    renaming a checkpoint over one replace it: each is refused, naming it."""
    import numpy as np

    import agents
    import cgda_gym as cg
    from cgda_gym.task.registry import get_action

    fifo = tmp_path / "f.csv"
    os.mkfifo(fifo)
    trajectory = cg.FeatureTrajectory(np.linspace(0, 1, 5), np.zeros((5, 1)), ["x"])
    with pytest.raises(cg.UserError, match=r"f.csv \(to be written\): is a FIFO, not a trajectory file"):
        trajectory.save(fifo)
    fifo_npz, fifo_toml = tmp_path / "g.npz", tmp_path / "s.toml"
    os.mkfifo(fifo_npz)
    os.mkfifo(fifo_toml)
    with pytest.raises(cg.UserError, match="is a FIFO, not a generalization file"):
        cg.generalize([trajectory]).save(fifo_npz)
    with pytest.raises(cg.UserError, match="is a FIFO, not a spec file"):
        get_action("wax").with_options(name="w", demonstrator=None).save(fifo_toml)
    with pytest.raises(cg.UserError, match="is a FIFO, not a checkpoint or result file"):
        agents.optimize(agents.make("cmaes", agents.Problem(dimension=3)), lambda x: (x ** 2).sum(1),
                        max_evals=10, checkpoint=fifo_npz)
    assert all(p.is_fifo() for p in (fifo, fifo_npz, fifo_toml))
    beside = tmp_path / "beside"   # a spec's companion file a FIFO: refused before it is read to compare
    beside.mkdir()
    os.mkfifo(beside / "move-reference.npz")
    with pytest.raises(cg.UserError, match=r"move-reference.npz \(to be written\): is a FIFO"):
        get_action("move").save(beside / "move.toml")
    assert sorted(p.name for p in beside.iterdir()) == ["move-reference.npz"]


def test_saving_through_a_symbolic_link_writes_its_target(tmp_path):
    import numpy as np

    import cgda_gym as cg

    target = tmp_path / "data" / "t.csv"
    target.parent.mkdir()
    link = tmp_path / "t.csv"
    link.symlink_to(target)
    trajectory = cg.FeatureTrajectory(np.linspace(0, 1, 5), np.arange(5.0)[:, None], ["x"])
    trajectory.save(link)
    assert link.is_symlink() and cg.FeatureTrajectory.load(target).values.tolist() == [[0.0], [1.0], [2.0], [3.0], [4.0]]


@pytest.mark.slow
def test_a_sigterm_winds_a_run_down_as_a_ctrl_c_does(tmp_path):
    """kill (SIGTERM) stops cgda execute as Ctrl-C does: a checkpoint to
    resume from, no lock left behind."""
    import signal
    import time

    out = tmp_path / "run"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]), MUJOCO_GL="egl")
    process = subprocess.Popen([sys.executable, "-m", "cgda_gym", "execute", "--agent", "random",
                                "--max-evals", "100000", "--env", "n_waypoints=2", "--out", str(out)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 120
    while not (out / "checkpoint.npz").is_file() and time.monotonic() < deadline:
        time.sleep(0.2)
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130 and "interrupted; continue with: cgda execute --resume" in err, err
    assert not (out / ".cgda-lock").exists() and (out / "checkpoint.npz").is_file()


def test_a_video_that_cannot_be_rendered_is_refused_before_the_search(tmp_path):
    """--video renders after the search: an OpenGL library that does not
    start (MUJOCO_GL=osmesa without libOSMesa) is said before it, and
    nothing is written."""
    out = tmp_path / "run"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]), MUJOCO_GL="osmesa")
    done = subprocess.run([sys.executable, "-m", "cgda_gym", "execute", "--agent", "cmaes", "--max-evals", "12",
                           "--env", "n_waypoints=2", "--video", "--out", str(out)],
                          capture_output=True, text=True, env=env, timeout=300)
    if done.returncode == 0:
        pytest.skip("this machine renders with OSMesa")
    assert done.returncode == 2 and "OpenGL rendering did not start with MUJOCO_GL=osmesa" in done.stderr
    assert not out.exists()
