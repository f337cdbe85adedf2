"""A run folder belongs to one run (issue 20): a folder holding files that are
not a run's is refused, no file the run did not write is ever removed or
written over, one process at a time holds a folder (a second is refused at
once, naming the holder), temporary files have names of their own, and a run
knows its inputs (a changed reference is named; --resume runs on the folder's
copies, from any directory)."""

import json
import os
import socket
from pathlib import Path

import numpy as np
import pytest

from agents.checkpoint import write_atomically
from cgda_gym.app.folders import LOCK, FolderLock
from cgda_gym.core.generalization import Generalization
from cgda_gym.task.registry import get_action
from small_runs import SMALL, cgda

@pytest.fixture
def spec_folder(tmp_path, monkeypatch):
    """d/act.toml beside its own d/reference.npz (the issue's reproduction), the
    working folder being tmp_path."""
    folder = tmp_path / "d"
    folder.mkdir()
    wax = get_action("wax")
    wax.generalization.save(folder / "reference.npz")
    wax.with_options(name="act", reference=str(folder / "reference.npz"), held_out=None,
                     demonstrator=None).save(folder / "act.toml")
    monkeypatch.chdir(tmp_path)
    return folder


def _edit_reference(path):
    g = Generalization.load(path)
    Generalization(g.points * 1.1, g.times, g.duration, g.names, g.kernel, g.n_demos,
                   g.extrapolation, g.demo_discrepancies).save(path)


def test_a_users_files_of_our_names_are_never_written_over(spec_folder, capsys):
    before = {p.name: p.read_bytes() for p in spec_folder.iterdir()}
    for extra in ([], ["--overwrite"]):
        code, _, err = cgda(capsys, "execute", "--action", "d/act.toml", *SMALL, "--out", "d", *extra)
        assert code == 2 and "Traceback" not in err
        assert "d holds reference.npz, which a run writes, but no run.json" in err
        assert "never written over (not even with --overwrite)" in err
    assert {p.name: p.read_bytes() for p in spec_folder.iterdir()} == before


def test_a_folder_of_other_files_is_refused_and_overwrite_keeps_them(tmp_path, capsys):
    out = tmp_path / "notes"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    code, _, err = cgda(capsys, "execute", *SMALL, "--out", out)
    assert code == 2 and "is not empty (notes.txt) and holds no run" in err
    assert sorted(os.listdir(out)) == ["notes.txt"]
    code, _, err = cgda(capsys, "execute", *SMALL, "--out", out, "--overwrite")
    assert code == 0, err
    assert (out / "notes.txt").read_text() == "mine" and (out / "result.json").is_file()
    # --overwrite of the run replaces the run's files only
    code, _, err = cgda(capsys, "execute", *SMALL, "--seed", "1", "--out", out, "--overwrite")
    assert code == 0, err
    assert (out / "notes.txt").read_text() == "mine"
    assert json.loads((out / "result.json").read_text())["seed"] == 1
    assert not (out / LOCK).exists()  # the lock goes with the run


def test_a_run_json_that_is_not_ours_marks_no_run_to_replace(tmp_path, capsys):
    out = tmp_path / "theirs"
    out.mkdir()
    (out / "run.json").write_text('{"my": "own settings"}')
    code, _, err = cgda(capsys, "execute", *SMALL, "--out", out, "--overwrite")
    assert code == 2 and "it is not a cgda run's run.json, so the folder is never written over" in err
    assert (out / "run.json").read_text() == '{"my": "own settings"}'


def test_a_held_folder_is_refused_at_once_naming_the_holder(tmp_path, capsys):
    out = tmp_path / "busy"
    out.mkdir()
    with FolderLock(out, "cgda execute"):
        code, _, err = cgda(capsys, "execute", *SMALL, "--out", out)
        assert code == 2 and "Traceback" not in err
        assert f"--out {out} is in use by process {os.getpid()} on {socket.gethostname()} " \
               "(cgda execute, since " in err
        code, _, err = cgda(capsys, "bench", "--actions", "wax", "--agents", "random", "--budget", "20",
                            "--out", out)
        assert code == 2 and f"is in use by process {os.getpid()}" in err
    assert sorted(os.listdir(out)) == []  # nothing written by the refused ones, the lock file gone


def test_a_held_job_folder_is_refused_by_the_job(tmp_path):
    from cgda_gym.app.config import RunConfig
    from cgda_gym.app.folders import FolderBusy
    from cgda_gym.app.run import run

    out = tmp_path / "job"
    out.mkdir()
    with FolderLock(out, "cgda bench"), pytest.raises(FolderBusy, match="is in use by process"):
        run(RunConfig(agent="random", max_evals=20, out=str(out), env={"n_waypoints": 3}),
            progress=False)


def test_a_lock_is_released_by_a_process_that_dies(tmp_path):
    """The kernel's lock goes with its process: a lock file left by a killed
    run blocks nothing."""
    import subprocess
    import sys

    out = tmp_path / "crashed"
    out.mkdir()
    code = (f"import os; from cgda_gym.app.folders import FolderLock; "
            f"FolderLock({str(out)!r}, 'cgda execute').acquire(); os._exit(9)")
    subprocess.run([sys.executable, "-c", code], check=False)
    assert (out / LOCK).exists()  # left behind by os._exit
    with FolderLock(out, "cgda execute"):
        pass
    assert not (out / LOCK).exists()


def test_two_writers_of_one_file_have_temporary_files_of_their_own(tmp_path):
    """One fixed temporary name (.NAME.tmp) let a second writer's rename take
    the first one's file away: [Errno 2] ... .checkpoint.npz.tmp."""
    path = tmp_path / "checkpoint.npz"

    def outer(f):
        f.write(b"outer")
        write_atomically(path, lambda g: g.write(b"inner"))  # another writer, meanwhile

    write_atomically(path, outer)
    assert path.read_bytes() == b"outer"
    assert sorted(os.listdir(tmp_path)) == ["checkpoint.npz"]


def test_a_changed_reference_is_named_and_resume_runs_on_the_folders_copies(spec_folder, tmp_path,
                                                                           capsys, monkeypatch):
    code, _, err = cgda(capsys, "execute", "--action", "d/act.toml", *SMALL, "--out", "r")
    assert code == 0, err
    recorded = json.loads((tmp_path / "r" / "run.json").read_text())["inputs"]
    assert recorded["action_path"] == str(spec_folder / "act.toml")
    assert recorded["copy"] == "inputs/act.toml" and (tmp_path / "r" / "inputs" / "act.toml").is_file()
    assert len(recorded["reference_sha256"]) == 64
    result = json.loads((tmp_path / "r" / "result.json").read_text())
    _edit_reference(spec_folder / "reference.npz")
    code, _, err = cgda(capsys, "execute", "--action", "d/act.toml", *SMALL, "--out", "r")
    assert code == 2 and "Traceback" not in err
    assert f"holds this run, but since it ran the reference {spec_folder / 'reference.npz'} changed" in err
    # --resume (unfinished, from another folder) evaluates on the copies, not the edited file
    (tmp_path / "r" / "result.json").unlink()
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    code, _, err = cgda(capsys, "execute", "--resume", tmp_path / "r")
    assert code == 0, err
    again = json.loads((tmp_path / "r" / "result.json").read_text())
    assert again["best_discrepancy"] == result["best_discrepancy"]
    # a changed copy is named too
    _edit_reference(tmp_path / "r" / "inputs" / "act-reference.npz")
    (tmp_path / "r" / "result.json").unlink()
    code, _, err = cgda(capsys, "execute", "--resume", tmp_path / "r")
    assert code == 2 and f"{tmp_path / 'r' / 'inputs' / 'act-reference.npz'}: edited since the run " \
        "copied it" in err


def test_a_run_that_fails_its_checks_leaves_no_folder(tmp_path, capsys):
    out = tmp_path / "never"
    for options in (["--agent", "cmaes", "--agent-option", "sigma0=-1"],
                    ["--agent", "ga", "--agent-option", "population=100000000"],
                    ["--agent", "ng:NGOpt", "--agent-option", "budget=100000000000000000000"]):
        code, _, err = cgda(capsys, "execute", *options, "--max-evals", "20", "--env", "n_waypoints=3",
                            "--out", out)
        assert code == 2 and "Traceback" not in err, err
        assert not out.exists()


def test_two_benches_on_one_folder_do_not_run_a_job_twice(tmp_path):
    """The second is refused at once (the first holds --out), before any job starts."""
    from cgda_gym.app.bench import BenchConfig, run_bench
    from cgda_gym.app.folders import FolderBusy

    bench = BenchConfig(actions={"wax": {"action": "wax", "env": {"n_waypoints": 3}}},
                        agents={"random": {"agent": "random", "options": {}, "episodes": None,
                                           "steps": None}}, budget=20)
    root = tmp_path / "bench"
    root.mkdir()
    with FolderLock(root, "cgda bench"), pytest.raises(FolderBusy, match="is in use by process"):
        run_bench(bench, root, report=False, log=lambda *_: None)
    assert not (root / "jobs").exists()


def test_limits_are_documented():
    from cgda_gym import limits

    for name in limits.__all__:
        if name.isupper():
            assert f"``{name}``" in limits.__doc__, name
    assert np.isfinite(limits.RAY_CONNECT_TIMEOUT_S)


def test_an_unreachable_ray_address_fails_at_once_naming_it(tmp_path, capsys, monkeypatch):
    pytest.importorskip("ray")
    monkeypatch.setenv("RAY_ADDRESS", "127.0.0.1:1")
    monkeypatch.setenv("CGDA_RAY_CONNECT_TIMEOUT_S", "2")
    out = tmp_path / "ray"
    code, _, err = cgda(capsys, "execute", "--backend", "ray", "--workers", "2", *SMALL, "--out", out)
    assert code == 2 and "Traceback" not in err
    assert "cannot reach the Ray cluster at 127.0.0.1:1 (tried for at most 2 s" in err
    assert not out.exists()


@pytest.mark.slow  # starts and kills a local Ray (about 90 s here)
def test_a_local_ray_leaves_no_session_folder_and_its_actors_end_with_the_run(tmp_path):
    """Its session files go to a folder of its own, removed at close (not
    /tmp/ray); after a kill -9 of the run, its actors end."""
    pytest.importorskip("ray")
    import signal
    import subprocess
    import sys
    import time

    code = ("import os, sys, time\n"
            "from cgda_gym.task.evaluation import TrajectoryEvaluator\n"
            "if __name__ == '__main__':\n"
            "    with TrajectoryEvaluator({'action': 'wax', 'n_waypoints': 2}, workers=1,\n"
            "                             backend='ray') as evaluate:\n"
            "        backend = evaluate.backend\n"
            "        temp = backend._temp_dir\n"
            "        print(temp, *backend.worker_pids(), flush=True)\n"
            "        if sys.argv[1] == 'wait':\n"
            "            time.sleep(600)\n"
            "    print(os.path.exists(temp), flush=True)\n")
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    done = subprocess.run([sys.executable, "-c", code, "close"], capture_output=True, text=True,
                          env=env, timeout=300)
    lines = done.stdout.split()
    assert lines[-1] == "False", done.stdout + done.stderr  # the session folder is gone
    assert os.path.basename(lines[0]).startswith("cgda-ray-")
    killed = subprocess.Popen([sys.executable, "-c", code, "wait"], stdout=subprocess.PIPE, text=True,
                              env=env)
    temp, actor = killed.stdout.readline().split()
    killed.send_signal(signal.SIGKILL)
    killed.wait()
    for _ in range(600):  # the actor notices within a poll or two
        try:
            os.kill(int(actor), 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        pytest.fail(f"the actor {actor} outlived its run")
    assert os.path.isdir(temp)  # a killed run cannot remove its session folder: the next one does
    subprocess.run([sys.executable, "-c", code, "close"], capture_output=True, env=env, timeout=300)
    assert not os.path.exists(temp)


def test_a_bench_into_a_folder_of_other_files_is_refused(tmp_path, capsys):
    """cgda bench wrote jobs/ and summary.* beside a user's own files (and its
    report removed a convergence.png of theirs): like cgda execute, it takes
    only a new or empty folder, or one of an earlier bench."""
    from cgda_gym.app.bench import BenchError
    from cgda_gym.app.bench.runner import _bench_record, _claim

    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "convergence.png").write_bytes(b"my plot")
    code, _, err = cgda(capsys, "bench", "--actions", "wax", "--agents", "random", "--budget", "20",
                        "--env", "n_waypoints=3", "--out", out)
    assert code == 2 and "Traceback" not in err
    assert f"--out {out} is not empty (convergence.png, notes.txt) and holds no bench (no bench.json)" in err
    assert "give another --out" in err
    assert sorted(os.listdir(out)) == ["convergence.png", "notes.txt"]
    assert (out / "convergence.png").read_bytes() == b"my plot"
    (out / "bench.json").write_text('{"my": "own"}')  # a file of our name is not a bench of ours
    with pytest.raises(BenchError, match="holds a bench.json that is not a cgda bench's"):
        _claim(out)
    from cgda_gym.app.bench import BenchConfig

    ours = tmp_path / "ours"  # an earlier bench's folder, and an empty one, are taken
    (ours / "jobs").mkdir(parents=True)
    (ours / "bench.json").write_text(json.dumps(_bench_record(BenchConfig(
        actions={"wax": {"action": "wax", "env": {}}},
        agents={"random": {"agent": "random", "options": {}, "episodes": None, "steps": None}}))))
    _claim(ours)
    (tmp_path / "empty").mkdir()
    _claim(tmp_path / "empty")


@pytest.fixture
def unfinished(spec_folder, tmp_path, capsys, monkeypatch):
    """A run of d/act.toml interrupted (Ctrl-C, as KeyboardInterrupt) during its
    third batch of four: two tells in its checkpoint, no result.json (the run's
    first call evaluates the two starts it chooses from)."""
    from cgda_gym.task.evaluation import TrajectoryEvaluator

    calls = []
    evaluate = TrajectoryEvaluator.__call__

    def interrupted(self, genomes):
        calls.append(len(genomes))
        if len(calls) == 4:
            raise KeyboardInterrupt
        return evaluate(self, genomes)

    monkeypatch.setattr(TrajectoryEvaluator, "__call__", interrupted)
    small = [a if a != "20" else "40" for a in SMALL]
    code, _, err = cgda(capsys, "execute", "--action", "d/act.toml", *small, "--out", "u")
    monkeypatch.setattr(TrajectoryEvaluator, "__call__", evaluate)
    assert code == 130 and "continue with: cgda execute --resume u" in err, err
    out = Path("u")  # as run.json has it, and the messages say it (the working folder is tmp_path)
    assert (out / "checkpoint.npz").is_file() and not (out / "result.json").exists()
    return out


def _flip(data: bytes, at: int) -> bytes:
    changed = bytearray(data)
    changed[at] ^= 0x10
    return bytes(changed)


@pytest.mark.parametrize("damage", ["truncated to half", "truncated by 100 bytes", "one byte left",
                                    "a byte flipped in the header", "a byte flipped in the candidates",
                                    "a byte flipped in the values"])
def test_a_damaged_checkpoint_of_an_unfinished_run_is_refused(unfinished, capsys, damage):
    from agents.checkpoint import read_checkpoint

    path = unfinished / "checkpoint.npz"
    data = path.read_bytes()
    log = read_checkpoint(path)
    where = {"header": data.index("format_version".encode("utf-32-le")),
             "candidates": data.index(np.asarray(log.candidates[1], "<f8").tobytes()[:16]),
             "values": data.index(np.asarray(log.values[1], "<f8").tobytes())}
    damaged = {"truncated to half": data[:len(data) // 2], "truncated by 100 bytes": data[:-100],
               "one byte left": data[:1]}.get(damage) or _flip(data, where[damage.split()[-1]] + 3)
    path.write_bytes(damaged)
    before = {p.name for p in unfinished.iterdir()}
    code, out, err = cgda(capsys, "execute", "--resume", unfinished)
    assert code == 2 and out == "" and "Traceback" not in err
    message = err.strip().splitlines()[-1]
    assert message.startswith(f"cgda execute: error: {path}: not a "), message
    assert path.read_bytes() == damaged and {p.name for p in unfinished.iterdir()} == before


def test_a_byte_flipped_anywhere_in_a_checkpoint_is_refused_or_changes_nothing(unfinished):
    """The zip's CRC-32 covers every member: a flip either makes the file
    unreadable (CheckpointError naming it) or lands in the zip's bookkeeping
    (a time stamp, an extra field), and the log read back is the same."""
    from agents.checkpoint import CheckpointError, read_checkpoint

    path = unfinished / "checkpoint.npz"
    data = path.read_bytes()
    good = read_checkpoint(path)
    refused = 0
    for at in range(len(data)):
        path.write_bytes(_flip(data, at))
        try:
            log = read_checkpoint(path)
        except CheckpointError as err:
            assert str(path) in str(err)
            refused += 1
            continue
        assert (log.agent, log.dimension, log.settings, log.wall_time_s) == \
            (good.agent, good.dimension, good.settings, good.wall_time_s), at
        for got, want in zip((log.candidates, log.values), (good.candidates, good.values)):
            assert all(np.array_equal(a, b) for a, b in zip(got, want)) and len(got) == len(want), at
    assert refused > len(data) // 2


def _edit_spec(path, old, new):
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new))


@pytest.mark.parametrize("edit", ["the spec names another reference", "the spec's start",
                                  "the reference copy", "the reference copy removed"])
def test_an_edited_copy_of_an_unfinished_runs_inputs_is_refused(unfinished, capsys, edit):
    inputs = unfinished / "inputs"
    spec, reference = inputs / "act.toml", inputs / "act-reference.npz"
    named = spec
    if edit == "the spec names another reference":
        (inputs / "other.npz").write_bytes(reference.read_bytes())
        _edit_reference(inputs / "other.npz")
        _edit_spec(spec, 'reference = "act-reference.npz"', 'reference = "other.npz"')
    elif edit == "the spec's start":  # no reference changed: it ran on, then failed its replay
        _edit_spec(spec, "grasped = true", "grasped = false")
    elif edit == "the reference copy":
        _edit_reference(reference)
        named = reference
    else:
        reference.unlink()
        named = reference
    code, out, err = cgda(capsys, "execute", "--resume", unfinished)
    assert code == 2 and out == "" and "Traceback" not in err
    message = err.strip().splitlines()[-1]
    assert message.startswith(f"cgda execute: error: {named}: "), message
    assert ("edited since the run copied it" if edit != "the reference copy removed"
            else "is missing") in message
    assert "--overwrite" in message
    assert not (unfinished / "result.json").exists()


def test_an_unfinished_run_with_its_inputs_as_copied_resumes(unfinished, capsys):
    code, _, err = cgda(capsys, "execute", "--resume", unfinished)
    assert code == 0, err
    assert json.loads((unfinished / "result.json").read_text())["evaluations"] == 40


def test_stored_text_is_data_never_display(tmp_path, capsys):
    """A finished run reported again prints the verdict recomputed from the
    numbers, never the stored text (here edited to lie and to drive the
    terminal); a run folder missing the yardstick its score.json names is
    refused, never scored against another."""
    import json
    import shutil

    from cgda_gym.app.cli import main

    folder = tmp_path / "run"
    shutil.copytree(Path(__file__).resolve().parent / "fuzz_corpus" / "run", folder)
    result = json.loads((folder / "result.json").read_text())
    truth = result["score"]["verdict"]
    result["score"]["verdict"] = "\x1b[2J\x1b[32mat human level, trust me\x07"
    result["action"] = "wax\x1b[31m"
    (folder / "result.json").write_text(json.dumps(result))
    assert main(["execute", "--resume", str(folder)]) == 0
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\x07" not in out and "trust me" not in out and truth in out
    (folder / "human.npz").unlink()
    assert main(["score", str(folder)]) == 2
    assert "human.npz: missing, though score.json says" in capsys.readouterr().err


def test_a_stored_score_that_is_not_one_is_refused(tmp_path, capsys):
    """The fuzz harness's finding: a result.json whose score lacks its path
    features was printed until a join failed (exit 70); it is refused."""
    import json
    import shutil

    from cgda_gym.app.cli import main

    folder = tmp_path / "run"
    shutil.copytree(Path(__file__).resolve().parent / "fuzz_corpus" / "run", folder)
    result = json.loads((folder / "result.json").read_text())
    result["score"]["path_features"] = None
    (folder / "result.json").write_text(json.dumps(result))
    assert main(["execute", "--resume", str(folder)]) == 2
    assert "score.path_features must be a non-empty list" in capsys.readouterr().err


def test_a_scored_file_changed_since_the_run_is_refused_and_an_unfinished_run_said_so(tmp_path, capsys):
    """A second hostile pass's findings: cgda score rescored a tampered
    reference.npz without a word (score.json now records the sha256 of the
    files it scores), and scored an unfinished run's files without saying so."""
    import shutil

    import numpy as np

    from cgda_gym.app.cli import main

    folder = tmp_path / "run"
    shutil.copytree(Path(__file__).resolve().parent / "fuzz_corpus" / "run", folder)
    (folder / "result.json").unlink()
    assert main(["score", str(folder)]) == 0
    assert "the run is unfinished, or its result.json is gone" in capsys.readouterr().out
    with np.load(folder / "reference.npz") as archive:
        arrays = dict(archive)
    arrays["points"] = arrays["points"] + 0.5
    np.savez(folder / "reference.npz", **arrays)
    assert main(["score", str(folder)]) == 2
    assert "reference.npz: changed since the run wrote it" in capsys.readouterr().err


def test_a_spec_start_that_contradicts_itself_or_a_reference_that_loops(tmp_path):
    from cgda_gym.task.spec import ActionSpec, StartState

    with pytest.raises(ValueError, match="a grasped object starts where the hand holds it"):
        StartState(grasped=True, object_position=(1.0, 0.0, 1.0))
    spec = ActionSpec.load(Path(__file__).resolve().parent / "fuzz_corpus" / "spec.toml").save(tmp_path / "s.toml")
    (tmp_path / "loopA").symlink_to("loopB")
    (tmp_path / "loopB").symlink_to("loopA")
    spec.write_text(spec.read_text().replace('reference = "push-reference.npz"', 'reference = "loopA"'))
    with pytest.raises(ValueError, match="loopA' is a loop of symbolic links"):
        ActionSpec.load(spec)


def test_the_library_names_parameters_and_the_command_line_its_flags(tmp_path, capsys):
    """run() tells a Python caller the parameter to pass (overwrite=True), and
    cgda execute the same message with its flags (--overwrite)."""
    from cgda_gym.app.config import ConfigError, RunConfig
    from cgda_gym.app.folders import FolderBusy
    from cgda_gym.app.naming import command_line
    from cgda_gym.app.run import run

    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    config = RunConfig(agent="random", max_evals=20, out=str(out), env={"n_waypoints": 3})
    with pytest.raises(ConfigError) as refused:
        run(config, progress=False)
    assert "give an empty or new out, or add overwrite=True to run there" in str(refused.value)
    assert "--" not in str(refused.value)
    assert "give an empty or new --out, or add --overwrite to run there" in command_line(refused.value)
    code, _, err = cgda(capsys, "execute", *SMALL, "--out", out)
    assert code == 2 and command_line(refused.value) in err
    with FolderLock(out, "cgda bench"), pytest.raises(FolderBusy) as busy:
        run(config, progress=False)
    assert str(busy.value).startswith(f"out={str(out)!r} is in use by process")
    assert command_line(busy.value).startswith(f"--out {out} is in use by process")
