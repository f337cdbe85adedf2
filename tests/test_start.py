"""A run that starts from the demonstration: --init, the time to human
level, --until human-level, and the action's data held against the scene
(millimetres, another frame) before anything runs."""

import json

import gymnasium as gym
import numpy as np
import pytest

import cgda_gym as cg
from cgda_gym.app.run import execute
from small_runs import cgda

JOINTS = ("shoulder_pitch", "shoulder_roll", "elbow_pitch")


def _push(folder, *, scale=1.0, offset=(0.0, 0.0, 0.0), n=5):
    """A user's push built here: the block carried 10 cm along +x in about
    3 s by a minimum-jerk profile, five repetitions with 2 mm of noise, the
    fifth held out; in metres from where the camera sees the block at reset
    (``scale`` 1000: millimetres; ``offset``: another origin). The spec file's path."""
    start = gym.make("CGDA-v0").reset(seed=0)[1]["features"][:3]
    rng = np.random.default_rng(7)
    demos = []
    for i in range(n):
        t = np.linspace(0.0, rng.uniform(2.7, 3.3), 45)
        s = t / t[-1]
        xyz = start + np.asarray(offset) + np.outer(0.10 * (10 * s**3 - 15 * s**4 + 6 * s**5), [1.0, 0, 0]) \
            + rng.normal(0.0, 0.002, (len(t), 3))
        path = folder / f"push-{i}.csv"
        np.savetxt(path, np.column_stack([t, scale * xyz]), fmt="%.6f", delimiter=",",
                   header="time,x,y,z", comments="")
        demos.append(cg.FeatureTrajectory.load(path))
    reference = cg.generalize(demos[:-1], interval=1.0, anchor_ends=True)
    spec = cg.ActionSpec(name="push", reference=reference, features=("x", "y", "z"),
                         held_out=folder / f"push-{n - 1}.csv", joints=JOINTS)
    return spec.save(folder / "push.toml")


def test_a_push_of_our_own_reaches_human_level_from_the_replay_within_300_evaluations(tmp_path):
    """The default start (the better of home and the replayed demonstration)
    takes the replay for a push, and CMA-ES and the GA both reach human level
    on every measure within 300 episodes, where from home neither does."""
    spec = _push(tmp_path)
    for agent in ("cmaes", "ga"):
        result = execute(action=spec, agent=agent, max_evals=300, out=tmp_path / agent, progress=False,
                         until="human-level")
        assert result["start"]["source"] == "replay" and result["start"]["episodes"] == 2
        assert result["start"]["objectives"]["replay"] < result["start"]["objectives"]["home"]
        first = result["first_at_human_level"]
        assert first is not None and first["evaluations"] + 2 <= 300, (agent, first)
        assert result["score"]["at_human_level"] and "human_level" in result["stop"]
        # stopped where it got there: the agent's evaluations, in the unit of its history
        assert result["evaluations"] == first["evaluations"] == result["history"][-1][0]
        stored = json.loads((tmp_path / agent / "milestones.json").read_text())
        assert stored["first_at_human_level"] == first
    home = execute(action=spec, agent="cmaes", max_evals=300, out=tmp_path / "home", progress=False,
                   init="home")
    assert home["start"] == {"init": "home", "source": "home", "objectives": {}, "episodes": 0,
                             "note": None, "reach": None, "refine": None}
    assert home["first_at_human_level"] is None and not home["score"]["at_human_level"]


def test_millimetre_demonstrations_are_refused_naming_millimetres(tmp_path, capsys):
    (tmp_path / "mm").mkdir()
    spec = _push(tmp_path / "mm", scale=1000.0)
    code, _, err = cgda(capsys, "execute", "--action", spec, "--agent", "cmaes", "--max-evals", "10",
                        "--out", tmp_path / "run")
    assert code != 0 and "millimetres" in err and "push-reference.npz" in err, err
    assert not (tmp_path / "run").exists()   # refused before anything was written


def test_demonstrations_in_another_frame_are_refused_naming_both_positions(tmp_path, capsys):
    """Demonstrations relative to their start, (0, 0, 0), are 60 cm and more
    from where the camera sees the block: refused, both positions named."""
    start = gym.make("CGDA-v0").reset(seed=0)[1]["features"][:3]
    spec = _push(tmp_path, offset=-start)
    code, _, err = cgda(capsys, "execute", "--action", spec, "--agent", "cmaes", "--max-evals", "10",
                        "--out", tmp_path / "run")
    assert code != 0 and "starts at x, y, z = (" in err, err
    assert "from where the camera sees the object" in err and f"{start[0]:.3f}" in err
    assert not (tmp_path / "run").exists()


def test_a_start_offset_that_alone_rules_out_human_level_is_refused(tmp_path, capsys):
    """Demonstrations 1 cm off the object's start, all alike (2 mm of
    noise): the object cannot start where they do, so even the reference
    moved to start where the object does is above the held-out repetition.
    Refused, with the offset to move them by; 3 mm off is still reachable."""
    import gymnasium as gym

    from cgda_gym.task.checks import check_start
    from cgda_gym.task.measures import spatial_columns

    (tmp_path / "far").mkdir()
    spec = _push(tmp_path / "far", offset=(0.01, 0.0, 0.0))
    code, _, err = cgda(capsys, "execute", "--action", spec, "--agent", "cmaes", "--max-evals", "10",
                        "--out", tmp_path / "run")
    assert code != 0 and "that offset alone puts every execution above the held-out repetition" in err, err
    assert "Move the demonstrations by (-0.010, " in err and "not at human level" in err
    assert not (tmp_path / "run").exists()
    (tmp_path / "near").mkdir()
    near = cg.get_action(str(_push(tmp_path / "near", offset=(0.003, 0.0, 0.0))))
    env = gym.make("CGDA-v0", action=near, objective="human-level+excess")
    features = env.reset(seed=0)[1]["features"]
    check_start(near, features, env.unwrapped.features, env.unwrapped.judge)   # no error
    # the rule itself: the moved reference is what decides
    judge = env.unwrapped.judge
    cols = spatial_columns(judge.features)
    moved = judge.reference_samples.copy()
    moved[:, cols] += features[:3] - moved[0, cols]
    assert judge.score(moved).at_human_level


def test_a_resumed_run_keeps_its_first_time_at_human_level(tmp_path):
    """first_at_human_level is written as soon as it is found, so a run that
    goes on after it (interrupted or not) reports the same one."""
    spec = _push(tmp_path)
    whole = execute(action=spec, agent="ga", max_evals=120, out=tmp_path / "whole", progress=False)
    first = whole["first_at_human_level"]
    assert first is not None and first["evaluations"] <= whole["evaluations"]
    assert (tmp_path / "whole" / "milestones.json").is_file()
    again = execute(action=spec, agent="ga", max_evals=120, out=tmp_path / "whole", progress=False)
    assert again["first_at_human_level"] == first   # the finished run reported, as stored


def test_init_and_until_are_checked_where_they_enter():
    from cgda_gym.app.config import ConfigError, RunConfig

    with pytest.raises(ConfigError, match="init must be one of 'best', 'replay', 'home'"):
        RunConfig(init="demo")
    with pytest.raises(ConfigError, match="until must be one of 'human-level'"):
        RunConfig(until="forever")
    # a run.json of 0.9 has neither: it searched from home, and resumes as it was
    old = RunConfig.from_json(json.dumps({"format_version": 1, "action": "wax"}))
    assert old.init == "home" and old.until is None
    assert RunConfig(init="home").differences({"action": "wax", "agent": "ga", "seed": 0, "max_evals": None,
                                                "batch": None, "video": False, "agent_options": {},
                                                "env": {"objective": "human-level+excess"}}) == []


def test_the_problem_checks_the_demonstration_and_the_refining_step():
    import agents

    with pytest.raises(ValueError, match="Problem.demonstration must have shape"):
        agents.Problem(dimension=3, demonstration=[0.0, 0.0])
    with pytest.raises(ValueError, match="Problem.demonstration must lie within the bounds"):
        agents.Problem(dimension=2, demonstration=[0.0, 2.0])
    with pytest.raises(ValueError, match="Problem.refine needs an x0"):
        agents.Problem(dimension=2, refine=0.01)
    with pytest.raises(ValueError, match=r"Problem.refine must be None or a step in \(0, 1\]"):
        agents.Problem(dimension=2, x0=[0.0, 0.0], refine=float("nan"))
    problem = agents.Problem(dimension=2, x0=[0.1, 0.2], refine=0.005, seed=1)
    cmaes = agents.make("cmaes", problem)
    assert cmaes.es.sigma0 == pytest.approx(0.01)     # the step, times the box's width of 2
    assert agents.make("cmaes", agents.Problem(dimension=2, x0=[0.1, 0.2])).es.sigma0 == pytest.approx(0.3)
    from agents.cmaes import REFINE_POPULATION

    genes = agents.Problem(dimension=30, x0=np.zeros(30), refine=0.005)
    assert agents.make("cmaes", genes).population == REFINE_POPULATION       # near: more generations
    far = agents.Problem(dimension=30, x0=np.zeros(30), refine=0.025)
    assert agents.make("cmaes", far).population == 14                        # pycma's 4 + 3 ln 30
    assert agents.make("cmaes", genes, population=20).population == 20
    from agents.ga import SIGMA

    ga = agents.make("ga", problem)
    assert (ga.sigma, ga.init_sigma) == pytest.approx((0.03, 0.03))   # 6 times the step
    far = agents.make("ga", agents.Problem(dimension=2, x0=[0.1, 0.2], refine=0.025))
    assert (far.sigma, far.init_sigma) == (SIGMA, SIGMA)                # never above exploring's
    assert agents.make("ga", agents.Problem(dimension=2, x0=[0.1, 0.2])).sigma == SIGMA


def test_resume_with_a_larger_budget_extends_a_finished_run(tmp_path, capsys):
    """--resume DIR --max-evals N goes on where the run stopped: the log is
    replayed, the search continues to N, and the run ends as one run of N
    from the start would (same history, same best)."""
    spec = _push(tmp_path)
    small = ["--action", str(spec), "--agent", "ga", "--seed", "3", "--init", "home"]
    code, _, err = cgda(capsys, "execute", *small, "--max-evals", "30", "--out", tmp_path / "short")
    assert code == 0, err
    code, out, err = cgda(capsys, "execute", "--resume", tmp_path / "short", "--max-evals", "60")
    assert code == 0, err
    extended = json.loads((tmp_path / "short" / "result.json").read_text())
    assert extended["evaluations"] == 60 and extended["config"]["max_evals"] == 60
    assert json.loads((tmp_path / "short" / "run.json").read_text())["max_evals"] == 60
    code, _, err = cgda(capsys, "execute", *small, "--max-evals", "60", "--out", tmp_path / "whole")
    whole = json.loads((tmp_path / "whole" / "result.json").read_text())
    assert extended["history"] == whole["history"] and extended["best_genome"] == whole["best_genome"]
    # a budget that does not grow, and other options, are refused
    code, _, err = cgda(capsys, "execute", "--resume", tmp_path / "short", "--max-evals", "40")
    assert code != 0 and "must be above the run's 60" in err
    code, _, err = cgda(capsys, "execute", "--resume", tmp_path / "short", "--seed", "1")
    assert code != 0 and "takes no other run options but a larger --max-evals (got --seed)" in err


def test_cgda_spec_makes_an_action_from_csv_files_one_held_out(tmp_path, capsys):
    _push(tmp_path)
    files = [str(tmp_path / f"push-{i}.csv") for i in range(5)]
    code, out, err = cgda(capsys, "spec", *files, "-o", tmp_path / "made" / "shove.toml")
    assert code == 0, err
    spec = cg.get_action(tmp_path / "made" / "shove.toml")
    assert spec.name == "shove" and spec.features == ("x", "y", "z") and spec.human is not None
    held = cg.FeatureTrajectory.load(files[-1])
    np.testing.assert_allclose(spec.human.values, held.values)     # the last file, held out
    expected = cg.generalize([cg.FeatureTrajectory.load(f) for f in files[:-1]], interval=1.0,
                             anchor_ends=True)
    np.testing.assert_allclose(spec.generalization.points, expected.points)
    code, _, err = cgda(capsys, "spec", *files, "-o", tmp_path / "made" / "shove.toml")
    assert code == 0, err                                         # over what it wrote itself
    edited = tmp_path / "made" / "shove.toml"
    edited.write_text(edited.read_text().replace('description = ""', 'description = "mine"'))
    code, _, err = cgda(capsys, "spec", *files, "-o", edited)
    assert code != 0 and "cgda did not write it (or it was changed since)" in err   # never over an edit
    mm = tmp_path / "mm"
    mm.mkdir()
    for i, f in enumerate(files):
        data = np.loadtxt(f, delimiter=",", skiprows=1)
        data[:, 1:] *= 1000.0
        np.savetxt(mm / f"push-{i}.csv", data, delimiter=",", header="time,x,y,z", comments="")
    code, _, err = cgda(capsys, "spec", *sorted(map(str, mm.glob("*.csv"))), "-o", tmp_path / "mm.toml")
    assert code != 0 and "push-0.csv" in err and "millimetres" in err
    assert not (tmp_path / "mm.toml").exists()


@pytest.mark.parametrize("text", ['{"first_at_human_level": {"evaluations": true, "seconds": 1}}',
                                  '{"first_at_human_level": {"evaluations": 0, "seconds": 1}}',
                                  '{"first_at_human_level": {"evaluations": 5, "seconds": -1}}',
                                  '{"first_at_human_level": "soon"}', "not json"])
def test_a_tampered_milestones_file_is_refused_naming_it(tmp_path, text):
    from cgda_gym.app.milestones import MILESTONES, HumanLevelWatch

    (tmp_path / MILESTONES).write_text(text)
    with pytest.raises(ValueError, match=MILESTONES):
        HumanLevelWatch(None, folder=tmp_path)


def test_an_extension_interrupted_keeps_the_result_and_resumes(tmp_path, capsys, monkeypatch):
    """Ctrl-C during an extension leaves the run unfinished, its earlier
    result.json in place; a plain --resume then finishes the extended run,
    as one run of the larger budget would."""
    from cgda_gym.task.evaluation import TrajectoryEvaluator

    spec = _push(tmp_path)
    small = ["--action", str(spec), "--agent", "ga", "--seed", "3", "--init", "home"]
    assert cgda(capsys, "execute", *small, "--max-evals", "30", "--out", tmp_path / "run")[0] == 0
    before = (tmp_path / "run" / "result.json").read_bytes()
    calls, evaluate = [], TrajectoryEvaluator.__call__

    def interrupted(self, genomes):
        calls.append(len(genomes))
        if sum(calls) > 15:   # half way through the 30 more episodes
            raise KeyboardInterrupt
        return evaluate(self, genomes)

    monkeypatch.setattr(TrajectoryEvaluator, "__call__", interrupted)
    code, _, err = cgda(capsys, "execute", "--resume", tmp_path / "run", "--max-evals", "60")
    monkeypatch.setattr(TrajectoryEvaluator, "__call__", evaluate)
    assert code == 130 and (tmp_path / "run" / "result.json").read_bytes() == before, err
    assert json.loads((tmp_path / "run" / "run.json").read_text())["max_evals"] == 60
    code, _, err = cgda(capsys, "execute", "--resume", tmp_path / "run", "--max-evals", "60")
    assert code != 0 and "a plain --resume continues a run extended before" in err
    assert cgda(capsys, "execute", "--resume", tmp_path / "run")[0] == 0
    extended = json.loads((tmp_path / "run" / "result.json").read_text())
    assert cgda(capsys, "execute", *small, "--max-evals", "60", "--out", tmp_path / "whole")[0] == 0
    whole = json.loads((tmp_path / "whole" / "result.json").read_text())
    assert extended["evaluations"] == 60 and extended["history"] == whole["history"]


def test_an_overwritten_run_finds_its_own_first_time_at_human_level(tmp_path):
    """--overwrite starts the run afresh: the milestones.json of the run it
    replaces is not taken for its own."""
    spec = _push(tmp_path)
    first = execute(action=spec, agent="cmaes", max_evals=30, out=tmp_path / "run", progress=False)
    assert first["first_at_human_level"] is not None          # the replay is at human level at once
    home = execute(action=spec, agent="cmaes", max_evals=30, out=tmp_path / "run", progress=False,
                   init="home", overwrite=True)
    assert home["first_at_human_level"] is None and not (tmp_path / "run" / "milestones.json").exists()


def test_the_hostile_passs_findings_on_the_new_commands(tmp_path, capsys):
    """What a hostile pass found in 0.10's new paths, each refused or right:
    a file given twice, empty --features, a held-out repetition in another
    time unit, an -o name that is no action's name, a forged milestones.json,
    a run that cannot start leaving its files, an --until run that never got
    there refused its extension, and a folder for milestones.json."""
    _push(tmp_path)
    files = [str(tmp_path / f"push-{i}.csv") for i in range(5)]
    code, _, err = cgda(capsys, "spec", files[0], *files, "-o", tmp_path / "a.toml")
    assert code != 0 and "given more than once" in err
    code, _, err = cgda(capsys, "spec", *files, "--features", "", "-o", tmp_path / "a.toml")
    assert code != 0 and "--features '': give the features to compare" in err
    data = np.loadtxt(files[-1], delimiter=",", skiprows=1)
    data[:, 0] *= 1000.0
    np.savetxt(tmp_path / "ms.csv", data, delimiter=",", header="time,x,y,z", comments="")
    code, _, err = cgda(capsys, "spec", *files[:4], "--held-out", tmp_path / "ms.csv", "-o", tmp_path / "a.toml")
    assert code != 0 and "milliseconds?" in err
    code, _, err = cgda(capsys, "spec", *files, "-o", tmp_path / "my push.toml")
    assert code != 0 and "the action is named after the file ('my push')" in err
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(("a.", "a-", "my push"))]
    spec = tmp_path / "push.toml"
    # a run whose budget cannot hold its first batch leaves nothing behind, so the retry runs
    code, _, err = cgda(capsys, "execute", "--action", spec, "--agent", "cmaes", "--max-evals", "1",
                        "--out", tmp_path / "r")
    assert code != 0 and "first batch of candidates (8)" in err and not (tmp_path / "r").exists()
    args = ["--action", str(spec), "--agent", "ga", "--init", "home", "--until", "human-level"]
    assert cgda(capsys, "execute", *args, "--max-evals", "20", "--out", tmp_path / "r")[0] == 0
    assert json.loads((tmp_path / "r" / "result.json").read_text())["first_at_human_level"] is None
    code, _, err = cgda(capsys, "execute", "--resume", tmp_path / "r", "--max-evals", "30")
    assert code == 0, err                               # it never got there: it may go on
    (tmp_path / "r" / "milestones.json").write_text('{"first_at_human_level": {"evaluations": 999, '
                                                     '"seconds": 1}}')
    code, _, err = cgda(capsys, "execute", "--resume", tmp_path / "r", "--max-evals", "40")
    assert code != 0 and "more than its checkpoint's 30: not this run's" in err
    (tmp_path / "r" / "milestones.json").unlink()
    (tmp_path / "r" / "milestones.json").mkdir()
    code, _, err = cgda(capsys, "execute", "--resume", tmp_path / "r", "--max-evals", "40")
    assert code != 0 and "milestones.json: not a regular file" in err


def test_an_until_run_that_got_there_is_not_extended(tmp_path, capsys):
    """A run stopped at --until human-level would stop where it did with a
    larger budget: --resume --max-evals refuses it, and run.json keeps its budget."""
    spec = _push(tmp_path)
    argv = ["--action", str(spec), "--agent", "cmaes", "--until", "human-level", "--max-evals", "30"]
    assert cgda(capsys, "execute", *argv, "--out", tmp_path / "r")[0] == 0
    code, _, err = cgda(capsys, "execute", "--resume", tmp_path / "r", "--max-evals", "60")
    assert code != 0 and "stopped at --until human-level (after" in err
    assert json.loads((tmp_path / "r" / "run.json").read_text())["max_evals"] == 30
