"""Every registered agent against one conformance suite, then each agent's own
behaviour, the loop's checkpoints, and `cgda execute` killed and resumed."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import agents
from agents.base import BOUNDS
from agents.ga import TournamentGA
from agents.loop import load_checkpoint, optimize

GENOME_AGENTS = ["ga", "cmaes", "random"]
RL_AGENTS = ["ppo", "sac"]


def sphere(x):
    """A simple known function, minimum 0 at 0.3 in every coordinate."""
    return ((np.asarray(x) - 0.3) ** 2).sum(axis=1)


def test_every_registered_agent_is_covered_here():
    assert set(agents.names()) == set(GENOME_AGENTS + RL_AGENTS)


def recording(fn, asked):
    def evaluate(candidates):
        asked.append(np.array(candidates))
        return fn(candidates)
    return evaluate


@pytest.mark.parametrize("name", GENOME_AGENTS)
def test_conformance_genome_agents(name):
    asked = []
    run = optimize(agents.make(name, dimension=4, seed=3), recording(sphere, asked), max_evals=600)
    result = run.agent.result
    everything = np.concatenate(asked)
    assert everything.min() >= BOUNDS[0] and everything.max() <= BOUNDS[1]  # bounds
    assert result.evaluations == len(everything) <= 600                        # budget
    again = optimize(agents.make(name, dimension=4, seed=3), sphere, max_evals=600).agent.result
    np.testing.assert_array_equal(again.genome, result.genome)                  # same seed, same result
    assert again.history == result.history
    other = optimize(agents.make(name, dimension=4, seed=4), sphere, max_evals=600).agent.result
    assert other.value != result.value
    first = sphere(asked[0]).min()
    assert result.value < 0.5 * first                                           # improves
    assert result.value == pytest.approx(sphere(result.genome[None])[0])
    values = [v for _, v in result.history]
    assert values == sorted(values, reverse=True)


@pytest.mark.parametrize("name", RL_AGENTS)
def test_conformance_rl_agents(name):
    """RL agents train on CGDA-v0 itself (no arbitrary function to minimize)."""
    from cgda_gym.task.evaluation import TrajectoryEvaluator
    with TrajectoryEvaluator() as evaluate:
        asked = []
        make = lambda: agents.make(name, dimension=evaluate.genome_size, seed=0, chunk_episodes=10)
        run = optimize(make(), recording(evaluate, asked), max_evals=25)
        result = run.agent.result
        everything = np.concatenate(asked)
        assert everything.min() >= BOUNDS[0] and everything.max() <= BOUNDS[1]
        assert result.evaluations <= 25 and len(asked) == 2  # 2 x (10 training + 1 played)
        again = optimize(make(), evaluate, max_evals=25).agent.result
        np.testing.assert_array_equal(again.genome, result.genome)
        assert np.isfinite(result.value)


def test_ga_is_a_steady_state_tournament():
    ga = TournamentGA(dimension=4, seed=0, population=9)
    pop = ga.ask()
    assert pop.shape == (9, 4)
    ga.tell(pop, sphere(pop))
    mutated = 0
    for _ in range(300):
        before_g, before_v = ga.genomes.copy(), ga.values.copy()
        child = ga.ask()
        assert child.shape == (1, 4)
        slot = ga._pending[0]
        ga.tell(child, sphere(child))
        changed = np.nonzero((ga.genomes != before_g).any(axis=1))[0]
        assert list(changed) in ([slot], [])  # only the replaced individual
        # the replaced one was the worst of a tournament of 3: at least 2 others are no worse
        assert (before_v <= before_v[slot]).sum() >= 3 or before_v[slot] == before_v.max()
        mutated += 1
    assert ga.steps == 300 and ga.generation == 300 // 9


def test_ga_mutation_rate_and_operators():
    rng_probe = TournamentGA(dimension=50, seed=1, population=6, mutation="uniform", crossover="arithmetic")
    pop = rng_probe.ask()
    rng_probe.tell(pop, np.arange(6.0))
    mutated = 0
    for _ in range(2000):
        # identical parents: any difference from them is mutation (arithmetic crossover of equals)
        rng_probe.genomes[:] = 0.25
        child = rng_probe.ask()[0]
        mutated += int((child != 0.25).any())
        rng_probe.tell(child[None], [10.0])
    assert abs(mutated / 2000 - 0.7) < 0.04


def test_ga_stops_after_ten_generations_without_improvement():
    ga = TournamentGA(dimension=3, seed=0, population=10)
    run = optimize(ga, lambda x: np.ones(len(x)))
    assert "stagnation" in run.stop
    assert ga.result.evaluations == 10 + 10 * 10


def test_ga_batches_independent_tournaments():
    ga = TournamentGA(dimension=5, seed=0, population=12, batch=4)
    ga.tell(p := ga.ask(), sphere(p))
    children = ga.ask()
    assert children.shape == (4, 5) and len(set(ga._pending)) == 4
    with pytest.raises(ValueError, match="batch must be between 1 and"):
        TournamentGA(dimension=5, population=12, batch=5)


def test_cmaes_leaves_the_global_random_state_alone():
    state = np.random.get_state()[1].copy()
    optimize(agents.make("cmaes", dimension=6, seed=0), sphere, max_evals=200)
    np.testing.assert_array_equal(np.random.get_state()[1], state)
    assert agents.make("cmaes", dimension=6, seed=0, population=7).population == 7


def test_tell_rejects_bad_values():
    agent = agents.make("random", dimension=3)
    x = agent.ask()
    with pytest.raises(ValueError, match="non-finite"):
        agent.tell(x, np.full(len(x), np.nan))
    with pytest.raises(ValueError, match="candidates but"):
        agent.tell(x, np.zeros(len(x) + 1))


def test_registry_names_plugins_and_errors(tmp_path, monkeypatch):
    with pytest.raises(KeyError, match="no agent named 'nope'; available: ga, cmaes"):
        agents.make("nope", dimension=3)
    # a third-party package's entry point, found through the installed metadata
    dist = tmp_path / "my_es-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: my-es\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[cgda_gym.agents]\nmy-random = agents.random_search:RandomSearch\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert "my-random" in agents.names()
    assert agents.make("my-random", dimension=4, seed=0).ask().shape == (20, 4)


def test_checkpoint_resume_reaches_the_uninterrupted_result(tmp_path):
    full = optimize(TournamentGA(dimension=6, seed=5, population=8), sphere, max_evals=400).agent.result
    path = tmp_path / "ckpt.pkl"

    def interrupt(agent):
        if agent.result.evaluations >= 150:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        optimize(TournamentGA(dimension=6, seed=5, population=8), sphere, max_evals=400,
                 callback=interrupt, checkpoint=path)
    agent, _ = load_checkpoint(path)
    assert agent.result.evaluations == 150
    resumed = optimize(agent, sphere, max_evals=400).agent.result
    assert resumed.history == full.history
    np.testing.assert_array_equal(resumed.genome, full.genome)


def test_cgda_execute_killed_and_resumed(tmp_path):
    """A real run killed mid-way (SIGKILL), resumed, equals one never interrupted."""
    cmd = [sys.executable, "-m", "cgda_gym", "execute", "--action", "wax", "--agent", "ga",
           "--seed", "1", "--max-evals", "70"]
    subprocess.run(cmd + ["--out", str(tmp_path / "whole")], check=True, capture_output=True, timeout=300)
    out = tmp_path / "killed"
    proc = subprocess.Popen(cmd + ["--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline:
        ckpt = out / "checkpoint.pkl"
        if ckpt.is_file() and load_checkpoint(ckpt)[0].result.evaluations >= 30:
            break
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (out / "result.json").exists()
    subprocess.run([sys.executable, "-m", "cgda_gym", "execute", "--resume", str(out)], check=True,
                   capture_output=True, timeout=300)
    whole = json.loads((tmp_path / "whole" / "result.json").read_text())
    resumed = json.loads((out / "result.json").read_text())
    for key in ("best_discrepancy", "evaluations", "best_genome", "history", "reference_discrepancy"):
        assert resumed[key] == whole[key], key
    for key in ("action", "agent", "seed", "wall_time_s"):
        assert key in resumed
    assert (out / "convergence.png").is_file() and (out / "features.png").is_file()


def test_ga_waits_ten_whole_generations_after_the_last_improvement():
    """An improvement in the middle of a generation still leaves 10 full generations."""
    calls = {"n": 0}

    def improving_until_39(x):
        calls["n"] += len(x)
        return np.full(len(x), 1000.0 - calls["n"] if calls["n"] <= 39 else 1000.0)

    ga = TournamentGA(dimension=3, seed=0, population=10)
    optimize(ga, improving_until_39)
    improved_at = ga.result.history[-1][0]
    assert ga.result.evaluations - improved_at == 10 * 10


def test_agents_that_never_stop_need_a_budget():
    with pytest.raises(ValueError, match="never stops by itself: give it max_evals"):
        optimize(agents.make("random", dimension=3), sphere)


def test_rl_history_counts_training_episodes():
    agent = agents.make("ppo", dimension=30, seed=0, chunk_episodes=10)
    agent.tell(agent.ask(), [1.0])
    assert agent.result.evaluations >= 11
    assert agent.result.history == [(agent.result.evaluations, 1.0)]


def test_execute_with_a_budget_below_the_first_batch_says_so(tmp_path):
    from cgda_gym.app.execute import execute
    with pytest.raises(ValueError, match="smaller than ga's first batch"):
        execute(agent="ga", max_evals=5, out=tmp_path, progress=False)


def test_a_first_guess_goes_to_agents_that_take_one():
    x0 = np.full(4, 0.3)
    cma = agents.make("cmaes", dimension=4, seed=0, x0=x0)
    np.testing.assert_allclose(cma.es.mean, x0)
    assert isinstance(agents.make("ga", dimension=4, seed=0, x0=x0), TournamentGA)  # ignored


def test_resuming_an_rl_run_says_it_cannot(tmp_path):
    from cgda_gym.app.execute import checkpointable, resume
    assert not checkpointable("ppo") and checkpointable("ga")
    (tmp_path / "run.json").write_text(json.dumps({"agent": "sac"}))
    with pytest.raises(ValueError, match="sac runs are not checkpointed"):
        resume(tmp_path)
