"""The run pipeline's promises: a run folder belongs to one run, checkpoints
hold data and never code, they belong to their run.json, writes are atomic,
Ctrl-C says one line, and a budget says why fewer evaluations were run."""

import json
import os
import pickle
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import agents
import agents.checkpoint as checkpoint_module
from agents.checkpoint import CheckpointError, read_checkpoint, write_atomically
import cgda_gym
from small_runs import SMALL, as_a_terminal_starts_it, cgda

@pytest.fixture
def finished(tmp_path, capsys):
    """A finished small run's folder."""
    out = tmp_path / "run"
    code, _, err = cgda(capsys, "execute", *SMALL, "--out", out)
    assert code == 0, err
    return out


def test_the_same_run_twice_reports_its_result_without_running_again(finished, capsys):
    before = (finished / "result.json").read_bytes()
    code, out, _ = cgda(capsys, "execute", *SMALL, "--out", finished, "--workers", "1")
    assert code == 0
    assert "had finished: its result.json reported, nothing run again" in out
    assert (finished / "result.json").read_bytes() == before
    stored = json.loads(before)
    assert f"after {stored['evaluations']} evaluations" in out
    assert stored["config"]["agent"] == "random" and stored["config"]["max_evals"] == 20
    # every result records what made it: the package's version and the environment's id
    assert stored["provenance"]["cgda_gym"] == cgda_gym.__version__
    assert stored["provenance"]["env_id"] == "CGDA-v0"


def test_a_run_with_other_settings_is_refused_and_overwrite_replaces_it(finished, capsys):
    code, _, err = cgda(capsys, "execute", *SMALL[:-2], "--env", "n_waypoints=4", "--seed", "3",
                        "--out", finished)
    assert code == 2 and "Traceback" not in err
    assert "holds a run with other settings" in err
    assert "seed 0 there, 3 here" in err and "'n_waypoints': 3} there, {'objective': 'human-level+excess', 'n_waypoints': 4} here" in err
    assert "--overwrite" in err and "another --out" in err
    code, _, err = cgda(capsys, "execute", *SMALL, "--seed", "3", "--out", finished, "--overwrite")
    assert code == 0, err
    assert json.loads((finished / "result.json").read_text())["seed"] == 3
    assert json.loads((finished / "run.json").read_text())["seed"] == 3


def test_an_unfinished_run_asks_for_resume(finished, capsys):
    (finished / "result.json").unlink()
    code, _, err = cgda(capsys, "execute", *SMALL, "--out", finished)
    assert code == 2
    assert f"holds this run, unfinished: continue it with cgda execute --resume {finished}" in err
    code, out, err = cgda(capsys, "execute", "--resume", finished)  # all told: replays and reports
    assert code == 0, err
    assert json.loads((finished / "result.json").read_text())["evaluations"] == 20


@pytest.mark.parametrize("variant, resumes", [("blocked", False), ("nominal", True)])
def test_a_run_resumes_only_in_the_world_it_began_in(tmp_path, capsys, variant, resumes):
    """run.json records the sha256 of the run's scene variant: a resumed run
    whose world changed (another digest; or, from a run.json of before 0.9
    that records none, the blocked scene, whose box 0.9 changed) is refused
    with what changed; an older run in an unchanged scene resumes."""
    out = tmp_path / "run"
    code, _, err = cgda(capsys, "execute", *SMALL, "--variant", variant, "--out", out)
    assert code == 0, err
    (out / "result.json").unlink()
    settings = json.loads((out / "run.json").read_text())
    world = settings["inputs"]["world_sha256"]
    assert len(world) == 64
    del settings["inputs"]["world_sha256"]                 # as a run.json of cgda-gym 0.8 has it
    (out / "run.json").write_text(json.dumps(settings))
    code, _, err = cgda(capsys, "execute", "--resume", out)
    if resumes:
        assert code == 0, err
        settings["inputs"]["world_sha256"] = "0" * 64      # a world that changed under the run
        (out / "run.json").write_text(json.dumps(settings))
        (out / "result.json").unlink()
        code, _, err = cgda(capsys, "execute", "--resume", out)
    assert code == 2 and "Traceback" not in err
    assert f"since the run began, the world ({variant} scene) changed" in err and "--overwrite" in err


def test_the_gas_waypoint_share_reaches_it_through_execute_and_bench(tmp_path, capsys):
    """``cgda execute`` and ``cgda bench`` tell the agent the genome's
    waypoint size (the env's joints), which ``ga:waypoint_share`` needs: both
    run with it, and record it among the run's options."""
    from cgda_gym.task.evaluation import TrajectoryEvaluator

    with TrajectoryEvaluator({"action": "move", "n_waypoints": 3}) as evaluate:
        assert evaluate.waypoint_size == 3 and evaluate.genome_size == 9
    with TrajectoryEvaluator({"action": "move", "variant": "blocked"}) as evaluate:
        assert evaluate.waypoint_size == 4                  # the shoulder's yaw too
    small = ["--action", "move", "--agent", "ga", "--max-evals", "12", "--env", "n_waypoints=3"]
    code, _, err = cgda(capsys, "execute", *small, "--agent-option", "waypoint_share=0.5",
                        "--out", tmp_path / "run")
    assert code == 0, err
    assert json.loads((tmp_path / "run" / "run.json").read_text())["agent_options"]["waypoint_share"] == 0.5
    code, _, err = cgda(capsys, "bench", "--actions", "move", "--agents", "ga:waypoint_share=0.5",
                        "--budget", "12", "--seeds", "0", "--env", "n_waypoints=3",
                        "--out", tmp_path / "bench")
    assert code == 0, err
    assert len(list((tmp_path / "bench" / "jobs").glob("*/result.json"))) == 1


def _set(folder, **changes):
    settings = json.loads((folder / "run.json").read_text())
    settings.update(changes)
    (folder / "run.json").write_text(json.dumps(settings))


@pytest.mark.parametrize("changes, message", [
    ({"action": "rotate"}, "checkpoint.npz was written for action 'wax', run.json says 'rotate'"),
    ({"agent": "ga"}, "checkpoint.npz was written for agent 'random', run.json says 'ga'"),
    ({"seed": 4}, "checkpoint.npz was written for seed 0, run.json says 4"),
])
def test_a_checkpoint_of_another_run_is_refused(finished, capsys, changes, message):
    (finished / "result.json").unlink()
    _set(finished, **changes)
    before = (finished / "checkpoint.npz").read_bytes()
    code, _, err = cgda(capsys, "execute", "--resume", finished)
    assert code == 2 and message in err and "Traceback" not in err
    assert (finished / "checkpoint.npz").read_bytes() == before  # left as it was


def test_a_result_of_another_run_is_refused(finished, capsys):
    """A result.json of other settings than run.json's is refused (a larger
    budget in run.json is a run extended, which goes on: test_start.py)."""
    _set(finished, max_evals=10)
    code, _, err = cgda(capsys, "execute", "--resume", finished)
    assert code == 2 and "result.json was written for max_evals 20, run.json says 10" in err


class _Payload:
    """Unpickling this runs code: it creates the file ``marker``."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


@pytest.mark.parametrize("how", ["pickle as checkpoint.npz", "pickle as checkpoint.pkl",
                                 "object array in the npz"])
def test_a_crafted_checkpoint_cannot_run_code(finished, capsys, tmp_path, how):
    marker = tmp_path / "ran"
    (finished / "result.json").unlink()
    (finished / "checkpoint.npz").unlink()
    if how == "pickle as checkpoint.npz":
        (finished / "checkpoint.npz").write_bytes(pickle.dumps({"agent": _Payload(marker)}))
        message = "not a checkpoint archive (.npz); a pickled checkpoint"
    elif how == "pickle as checkpoint.pkl":
        (finished / "checkpoint.pkl").write_bytes(pickle.dumps({"agent": _Payload(marker)}))
        message = "checkpoint.pkl is a pickled checkpoint of cgda-gym 0.1, which is not read"
    else:
        np.savez(finished / "checkpoint.npz", header=np.array([_Payload(marker)], dtype=object),
                 candidates=np.zeros((0, 9)), values=np.zeros(0), sizes=np.zeros(0, int),
                 evaluations=np.zeros(0, int))
        message = "array 'header' holds Python objects (dtype object), which are refused"
    code, _, err = cgda(capsys, "execute", "--resume", finished)
    assert code == 2 and message in err and "Traceback" not in err
    assert not marker.exists()


@pytest.mark.parametrize("damage, message", [
    (lambda b: b[:len(b) // 2], "not a readable checkpoint"),
    (lambda b: b"", "not a checkpoint archive"),
])
def test_a_damaged_checkpoint_is_a_clear_error(finished, capsys, damage, message):
    (finished / "result.json").unlink()
    path = finished / "checkpoint.npz"
    path.write_bytes(damage(path.read_bytes()))
    code, _, err = cgda(capsys, "execute", "--resume", finished)
    assert code == 2 and message in err and str(path) in err and "Traceback" not in err


def test_a_moved_run_folder_resumes(finished, capsys, tmp_path):
    (finished / "result.json").unlink()
    moved = tmp_path / "elsewhere"
    finished.rename(moved)
    code, out, err = cgda(capsys, "execute", "--resume", moved)
    assert code == 0, err
    assert (moved / "result.json").is_file() and not finished.exists()


def test_long_logs_are_sealed_into_parts_and_read_back(tmp_path, monkeypatch):
    monkeypatch.setattr(checkpoint_module, "PART_BYTES", 2000)
    path = tmp_path / "ckpt.npz"

    def sphere(x):
        return ((np.asarray(x) - 0.3) ** 2).sum(axis=1)

    def fresh():
        return agents.make("cmaes", agents.Problem(dimension=5, seed=2))

    run = agents.optimize(fresh(), sphere, max_evals=200, checkpoint=path)
    parts = sorted(p.name for p in tmp_path.glob("ckpt-part*.npz"))
    assert len(parts) >= 3 and parts[0] == "ckpt-part0001.npz"
    log = read_checkpoint(path)
    assert log.evaluations == run.agent.result.evaluations and [p["file"] for p in log.parts] == parts
    assert log.replay(fresh()).result.history == run.agent.result.history
    second = tmp_path / parts[1]
    data = bytearray(second.read_bytes())
    data[-30] ^= 1
    second.write_bytes(bytes(data))
    with pytest.raises(CheckpointError, match="ckpt-part0002.npz: not the part ckpt.npz was written with"):
        read_checkpoint(path)
    second.unlink()
    with pytest.raises(CheckpointError, match="its part ckpt-part0002.npz is missing"):
        read_checkpoint(path)


class _Unseeded(agents.Agent):
    """A third-party agent that forgot its seed (and still says checkpointable)."""

    needs_budget = True

    def __init__(self, problem):
        super().__init__(problem)
        self.rng = np.random.default_rng()

    def ask(self):
        return self.rng.uniform(-1, 1, (4, self.dimension))

    def tell(self, candidates, values):
        self.result.update(*agents.base.check_told(self, candidates, values))


def test_an_agent_that_does_not_replay_is_named(tmp_path):
    path = tmp_path / "ckpt.npz"

    def evaluate(x):
        return np.abs(x).sum(axis=1)

    agents.optimize(_Unseeded(agents.Problem(dimension=3)), evaluate, max_evals=8, checkpoint=path)
    with pytest.raises(agents.ReplayError, match="the agent did not replay: is it deterministic"):
        agents.optimize(_Unseeded(agents.Problem(dimension=3)), evaluate, max_evals=16,
                        checkpoint=path, resume=True)
    with pytest.raises(agents.ReplayError, match="written by .*_Unseeded on 3 dimensions, not by "
                                                 "agents.random_search:RandomSearch"):
        read_checkpoint(path).replay(agents.make("random", agents.Problem(dimension=3)))
    agents.optimize(agents.make("random", agents.Problem(dimension=3)), evaluate, max_evals=40,
                    checkpoint=tmp_path / "b.npz", settings={"seed": 1})
    with pytest.raises(CheckpointError, match=r"b.npz was written for seed 1, not 2"):
        agents.optimize(agents.make("random", agents.Problem(dimension=3)), evaluate, max_evals=40,
                        checkpoint=tmp_path / "b.npz", settings={"seed": 2}, resume=True)


def test_an_atomic_write_killed_midway_leaves_the_previous_file(tmp_path):
    path = tmp_path / "result.json"
    write_atomically(path, lambda f: f.write(b'{"old": 1}'))

    def half_then_die(f):
        f.write(b'{"new": ')
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_atomically(path, half_then_die)
    assert path.read_bytes() == b'{"old": 1}'
    assert [p.name for p in tmp_path.iterdir()] == ["result.json"]  # no temporary file left


def test_a_budget_says_why_fewer_evaluations_were_run(tmp_path, capsys):
    code, out, err = cgda(capsys, "execute", "--agent", "cmaes", "--max-evals", "40", "--init", "home",
                          "--out", tmp_path / "c")   # from home: pycma's own population
    assert code == 0, err
    result = json.loads((tmp_path / "c" / "result.json").read_text())
    popsize, run = 14, 28  # pycma's 4 + 3 ln 30 for wax's 10 waypoints of 3 joints: two asks fit
    assert agents.make("cmaes", agents.Problem(dimension=30)).population == popsize
    assert result["evaluations"] == run
    assert result["stop"] == {"max_evaluations": f"40 (the next batch of {popsize} would exceed it; "
                                                 f"{run} run)"}
    assert f"after {run} evaluations of 40 (the next batch of {popsize} would exceed it)" in out
    # the numbers stored beside the text, which the summary is made from (a finished run's too)
    assert result["budget_stop"] == {"max_evals": 40, "evaluations": run, "next_batch": popsize}
    code, again, err = cgda(capsys, "execute", "--agent", "cmaes", "--max-evals", "40", "--init", "home",
                            "--out", tmp_path / "c")
    assert code == 0 and "this run had finished" in again, err
    assert f"after {run} evaluations of 40 (the next batch of {popsize} would exceed it)" in again


def _interrupt_at_the_first_checkpoint(argv, out):
    """Start ``cgda execute ARGV --out OUT`` in a process group of its own, send
    it SIGINT (a terminal's Ctrl-C) as soon as its checkpoint appears; (exit
    status, stdout, stderr)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "cgda_gym", "execute", *argv, "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=as_a_terminal_starts_it)
    try:
        deadline = time.time() + 120
        while not (out / "checkpoint.npz").is_file() and time.time() < deadline:
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    return proc.returncode, stdout, stderr


def test_ctrl_c_prints_one_line_and_the_resume_hint(tmp_path):
    out = tmp_path / "run"
    code, stdout, stderr = _interrupt_at_the_first_checkpoint(
        ["--agent", "random", "--max-evals", "100000", "--batch", "4", "--env", "n_waypoints=3"], out)
    assert code == 130 and stdout == ""
    assert "Traceback" not in stderr
    after_bar = stderr.rstrip("\n").split("\n")[-1]
    assert after_bar == f"interrupted; continue with: cgda execute --resume {out}"


@pytest.mark.slow
def test_ctrl_c_then_resume_finishes_the_run_as_if_never_interrupted(tmp_path, capsys):
    """CMA-ES (its ask depends on what it was told) stopped by SIGINT at its
    first checkpoint, then --resume: the best genome and history of the run
    that was never interrupted."""
    argv = ["--agent", "cmaes", "--max-evals", "300", "--env", "n_waypoints=3", "--init", "home"]
    out = tmp_path / "interrupted"
    code, stdout, stderr = _interrupt_at_the_first_checkpoint(argv, out)
    assert code == 130 and stdout == "" and "Traceback" not in stderr
    assert stderr.rstrip("\n").split("\n")[-1] == f"interrupted; continue with: cgda execute --resume {out}"
    assert read_checkpoint(out / "checkpoint.npz").evaluations < 300 and not (out / "result.json").exists()
    code, _, err = cgda(capsys, "execute", "--resume", out)
    assert code == 0, err
    code, _, err = cgda(capsys, "execute", *argv, "--out", tmp_path / "whole")
    assert code == 0, err
    resumed, whole = (json.loads((tmp_path / name / "result.json").read_text())
                      for name in ("interrupted", "whole"))
    for key in ("best_genome", "history", "evaluations", "best_objective", "best_discrepancy", "stop"):
        assert resumed[key] == whole[key], key
    assert resumed["evaluations"] == 300  # 30 batches of pycma's 10 for 9 dimensions


def test_demo_recognition_labels_its_tables_whole(capsys):
    from cgda_gym.app.commands.recognition import table_name
    assert table_name("Table III (x, y, z), raw features, seed 0") == "Table III (x, y, z)"
    assert table_name("Table II (all features)") == "Table II (all features)"
    code, out, err = cgda(capsys, "demo-recognition", "-n", "2", "--seeds", "0", "--resolution", "80x60")
    assert code == 0, err
    summary = out[out.index("summary"):]
    assert "  Table III (x, y, z) " in summary and "  Table II (all features) " in summary
    assert "Table III (x\n" not in summary and "(x " not in summary.replace("(x, y, z)", "")


def test_demo_recognition_with_features_auto_adds_the_table_of_what_the_selection_keeps(capsys):
    """--features auto: a third table, on the features cgda select keeps for
    every action and the repetitions it keeps, named in its title; the
    queries are recognized on those features."""
    from cgda_gym.core.selection import select_for_actions
    from cgda_gym.task.actions import BUILTIN
    from cgda_gym.task.demos import record_demos

    code, out, err = cgda(capsys, "demo-recognition", "-n", "3", "--seeds", "0", "--features", "auto")
    assert code == 0, err
    expected = select_for_actions({s.name: record_demos(s, 3, 0)[:-1] for s in BUILTIN})
    dropped = [s for c in expected.selections.values() for s, k in zip(c.sources, c.demo_kept) if not k]
    title = (f"Table II (the object's features), those cgda select keeps ({', '.join(expected.features)}; "
             f"repetitions dropped: {', '.join(dropped) or 'none'}), ")
    tables = out[:out.index("summary")]
    assert tables.count(title) == 2   # raw and standardized
    assert "  Table II (the object's features) raw " in out[out.index("summary"):]
    assert cgda(capsys, "demo-recognition", "-n", "3", "--alpha", "1")[0] == 2


@pytest.mark.slow
def test_demos_and_demo_recognition_with_the_arm(capsys, tmp_path):
    """``cgda demos --arm`` writes NAME-arm.csv beside each NAME.csv, loadable as a
    FeatureTrajectory; ``cgda demo-recognition --arm`` prints Table IV beside
    Table II, with the margins."""
    from cgda_gym import FeatureTrajectory
    from cgda_gym.task.demos import ARM_FEATURES

    code, out, err = cgda(capsys, "demos", "--action", "move", "-n", "2", "--arm", "-o", tmp_path,
                          "--resolution", "80x60")
    assert code == 0, err
    for k in (1, 2):
        objects = FeatureTrajectory.load(tmp_path / f"move-{k}.csv")
        arm = FeatureTrajectory.load(tmp_path / f"move-{k}-arm.csv")
        assert arm.names == ARM_FEATURES and np.array_equal(arm.times, objects.times)
    assert (tmp_path / "move-arm.png").is_file() and "move-1-arm.csv" in out
    code, out, err = cgda(capsys, "demo-recognition", "--arm", "-n", "2", "--seeds", "0",
                          "--resolution", "80x60")
    assert code == 0, err
    tables, summary = out[:out.index("summary")], out[out.index("summary"):]
    assert tables.count("Table IV (the arm: shoulder, elbow, wrist, hand), ") == 2  # raw, standardized
    assert tables.count("Table II (all features, the arm's demonstrations), ") == 2
    for block in tables.strip().split("\n\n"):   # four actions, recognized, with their margins
        lines = block.splitlines()
        assert lines[1].split()[-1] == "margin" and len(lines) == 4 + 4, block
        assert lines[-1].startswith("accuracy: ")
    assert "Table IV (the arm: shoulder, elbow, wrist, hand)" in summary and "margin" in summary


def test_the_evaluation_settings_reach_the_run_but_not_its_identity():
    from cgda_gym.app.cli import build_parser
    from cgda_gym.app.config import RunConfig

    args = build_parser().parse_args(["execute", "--backend", "ray", "--ray-address", "10.0.0.1:6379",
                                      "--workers", "2"])
    assert (args.backend, args.ray_address, args.workers) == ("ray", "10.0.0.1:6379", 2)
    config = RunConfig(backend="ray", ray_address="10.0.0.1:6379", workers=2, out="elsewhere")
    assert RunConfig.from_json(config.to_json()) == config
    assert config.differences(RunConfig().settings()) == []  # where and how: not what is computed
    assert [d[0] for d in RunConfig(seed=1).differences(RunConfig().settings())] == ["seed"]
    assert "ray_address" not in config.settings() and "seed" in config.settings()
    assert "a Ray cluster's address" in RunConfig.help()["ray_address"]


@pytest.mark.slow
def test_video_is_the_best_episode_at_the_cameras_rate_from_the_chosen_camera(tmp_path, capsys):
    from moviepy.video.io.VideoFileClip import VideoFileClip

    from cgda_gym.task.env import CGDAEnv

    code, _, err = cgda(capsys, "execute", *SMALL, "--video", "--env", "camera_name=closeup",
                        "--env", "render_resolution=[96,64]", "--out", tmp_path / "v")
    assert code == 0, err
    video = tmp_path / "v" / "video" / "best.mp4"
    clip = VideoFileClip(str(video))
    try:
        assert clip.fps == pytest.approx(10.0)
        assert tuple(clip.size) == (96, 64)
        # every camera frame of the episode (3 waypoints of wax's 6 s), played at 10 per second
        frames = len(CGDAEnv(action="wax", n_waypoints=3).sample_times)
        assert clip.duration == pytest.approx(frames / 10.0, abs=0.15)
    finally:
        clip.close()
    assert "best.mp4" in (tmp_path / "v" / "index.md").read_text()
