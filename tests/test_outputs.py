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
