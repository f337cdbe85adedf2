"""The optimizer ecosystem behind the plugin interface: nevergrad (``ng:NAME``)
and Optuna (``optuna:NAME``) agents, the registry's prefix dispatch, and a
third-party agent installed as its own distribution, found by ``cgda
execute``, the runner and the conformance suite."""

import json
import os
import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import agents
from agents.base import Problem
from agents.loop import optimize

pytest.importorskip("nevergrad")
pytest.importorskip("optuna")

REPO = Path(__file__).resolve().parents[1]
FAMILY = ["ng:NGOpt", "ng:TwoPointsDE", "ng:PSO", "optuna:TPE", "optuna:CmaEs"]


def sphere(x):
    return ((np.asarray(x) - 0.3) ** 2).sum(axis=1)


@pytest.mark.parametrize("name", FAMILY)
def test_family_agents_are_seeded_deterministic_and_leave_global_randomness_alone(name):
    numpy_state = np.random.get_state()[1].copy()
    problem = Problem(dimension=5, seed=2, bounds=(0.0, 0.5), batch=2)
    asked = []

    def recording(x):
        asked.append(np.array(x))
        return sphere(x)

    first = optimize(agents.make(name, problem), recording, max_evals=60).agent
    np.testing.assert_array_equal(np.random.get_state()[1], numpy_state)   # never the global state
    everything = np.concatenate(asked)
    assert everything.shape == (60, 5) and all(len(a) == 2 for a in asked)  # batch = ask size
    assert everything.min() >= 0.0 and everything.max() <= 0.5               # bounds
    again = optimize(agents.make(name, problem), sphere, max_evals=60).agent.result
    assert again.history == first.result.history                              # same seed, same run
    other = optimize(agents.make(name, Problem(dimension=5, seed=3, bounds=(0.0, 0.5), batch=2)),
                     sphere, max_evals=60).agent.result
    assert other.history != first.result.history
    assert first.result.value < sphere(asked[0]).min()
    # pickled as data (settings and the log of tells), restored by replaying it
    restored = pickle.loads(pickle.dumps(first))
    assert restored.result.history == first.result.history
    np.testing.assert_array_equal(restored.ask(), first.ask())


def test_nevergrad_gets_budget_bounds_first_guess_workers_and_seed():
    import nevergrad as ng

    x0 = np.linspace(-0.5, 0.5, 4)
    agent = agents.make("ng:TwoPointsDE", Problem(dimension=4, seed=7, x0=x0, batch=3), budget=500)
    opt = agent.optimizer
    assert isinstance(opt, type(ng.optimizers.registry["TwoPointsDE"](parametrization=2, budget=1)))
    assert opt.budget == 500 and opt.num_workers == 3
    np.testing.assert_array_equal(opt.parametrization.value, x0)
    assert agents.make("ng:PSO", Problem(dimension=4)).optimizer.budget == 3000  # DEFAULT_BUDGET
    seeded = [agents.make("ng:PSO", Problem(dimension=4, seed=s)).ask() for s in (0, 0, 1)]
    np.testing.assert_array_equal(seeded[0], seeded[1])
    assert not np.array_equal(seeded[0], seeded[2])


def test_nevergrad_recast_optimizers_are_steered_away_from_or_refused():
    """NGOpt picks a thread-run, clock-seeded optimizer for 12 dimensions and one
    worker; the agent steers it to an in-process one, and refuses one named directly."""
    steered = agents.make("ng:NGOpt", Problem(dimension=12, seed=0))
    assert steered.num_workers == 2 and steered.batch == 1 and len(steered.ask()) == 1
    again = agents.make("ng:NGOpt", Problem(dimension=12, seed=0))
    np.testing.assert_array_equal(again.ask(), agents.make("ng:NGOpt", Problem(dimension=12, seed=0)).ask())
    assert agents.make("ng:NGOpt", Problem(dimension=30, seed=0)).num_workers == 1  # CMA: left alone
    with pytest.raises(ValueError, match="ng:Cobyla runs COBYLA .* recast optimizer"):
        agents.make("ng:Cobyla", Problem(dimension=4))


def test_optuna_first_trial_is_the_first_guess_and_the_sampler_is_seeded():
    x0 = np.array([0.1, -0.2, 0.3])
    for name in ("optuna:TPE", "optuna:CmaEs"):
        agent = agents.make(name, Problem(dimension=3, seed=0, x0=x0))
        np.testing.assert_allclose(agent.ask()[0], x0)
    sampler = agents.make("optuna:CmaEs", Problem(dimension=3, seed=0)).study.sampler
    assert type(sampler).__name__ == "CmaEsSampler"
    with pytest.raises(ValueError, match="sampler_options must be a mapping"):
        agents.make("optuna:TPE", Problem(dimension=3), sampler_options=[1])


def test_registry_dispatches_prefixes_and_names_close_matches():
    assert {"ng:NGOpt", "optuna:TPE"} <= set(agents.names())
    assert repr(agents.factory("ng:CMA")) == "ng:CMA" and agents.factory("ng:CMA").needs_budget
    with pytest.raises(KeyError, match=r"no nevergrad optimizer named 'NGopt'; close matches: NGOpt"):
        agents.factory("ng:NGopt")
    with pytest.raises(KeyError, match=r"no Optuna sampler named 'tpe'; close matches: TPE"):
        agents.factory("optuna:tpe")
    with pytest.raises(ValueError, match="reserved for their families"):
        agents.register("ng:Mine", agents.factory("random"))
    with pytest.raises(ValueError, match="the optimizer is named by the agent"):
        agents.make("ng:CMA", Problem(dimension=3), optimizer="PSO")


# -- a third-party agent, installed as its own distribution ------------------------------------------

PLUGIN = '''\
"""A (1+1) evolution strategy with the 1/5th success rule, as a third party would write one."""
import numpy as np

from agents import Agent
from agents.base import check_told


class HillClimb(Agent):
    needs_budget = True

    def __init__(self, problem, *, sigma=0.3):
        super().__init__(problem)
        centre = np.full(self.dimension, sum(self.bounds) / 2)
        self.parent = centre if problem.x0 is None else np.array(problem.x0)
        self.sigma = float(sigma)
        self.parent_value = None

    def ask(self):
        if self.parent_value is None:
            return self.parent[None].copy()
        child = self.parent + self.sigma * self.rng.standard_normal(self.dimension)
        return np.clip(child, *self.bounds)[None]

    def tell(self, candidates, values):
        candidates, values = check_told(self, candidates, values)
        if self.parent_value is None or values[0] < self.parent_value:
            if self.parent_value is not None:
                self.sigma *= 1.5
            self.parent, self.parent_value = candidates[0].copy(), float(values[0])
        else:
            self.sigma *= 1.5 ** -0.25
        self.result.update(candidates, values)
'''


@pytest.fixture(scope="module")
def installed_plugin(tmp_path_factory):
    """The distribution ``hill-climb-agent`` built from a pyproject and installed
    by pip into its own folder (the site a PYTHONPATH points at)."""
    root = tmp_path_factory.mktemp("plugin")
    source = root / "src"
    (source / "hill_climb").mkdir(parents=True)
    (source / "hill_climb" / "__init__.py").write_text(PLUGIN)
    (source / "pyproject.toml").write_text(textwrap.dedent('''\
        [build-system]
        requires = ["setuptools>=61"]
        build-backend = "setuptools.build_meta"

        [project]
        name = "hill-climb-agent"
        version = "0.1"

        [project.entry-points."cgda_gym.agents"]
        hill-climb = "hill_climb:HillClimb"

        [tool.setuptools]
        packages = ["hill_climb"]
        '''))
    site = root / "site"
    out = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                          "--no-build-isolation", "--no-index", "--target", str(site), str(source)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert list(site.glob("hill_climb_agent-0.1.dist-info/entry_points.txt"))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), str(REPO)])}
    return site, env


def test_an_installed_agent_is_found_by_cgda_execute(installed_plugin, tmp_path):
    _, env = installed_plugin
    out = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "cgda_gym", "execute", "--action", "wax",
                           "--agent", "hill-climb", "--max-evals", "15", "--env", "n_waypoints=4",
                           "--out", str(out)], capture_output=True, text=True, env=env, cwd=tmp_path,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    result = json.loads((out / "result.json").read_text())
    assert result["agent"] == "hill-climb" and result["evaluations"] == 15
    assert result["best_objective"] == min(d for _, d in result["history"])


@pytest.mark.slow
def test_an_installed_agent_runs_in_the_runner(installed_plugin, tmp_path):
    _, env = installed_plugin
    out = tmp_path / "bench"
    done = subprocess.run([sys.executable, "-m", "benchmarks.run", "--actions", "wax", "--agents",
                           "hill-climb", "hill-climb:sigma=0.1", "--seeds", "0", "--budget", "12",
                           "--env", "n_waypoints=4", "--out", str(out)],
                          capture_output=True, text=True, env=env, cwd=REPO, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert [(j["agent"], j["status"]) for j in summary["jobs"]] == [("hill-climb", "done"),
                                                                     ("hill-climb:sigma=0.1", "done")]
    settings = json.loads((out / "jobs" / "wax-hill-climb_sigma_0.1-0" / "run.json").read_text())
    assert settings["agent"] == "hill-climb" and settings["agent_options"] == {"sigma": 0.1}


@pytest.mark.slow
def test_an_installed_agent_passes_the_conformance_suite(installed_plugin):
    _, env = installed_plugin
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           str(REPO / "tests" / "test_agents.py"), "-k", "test_conformance and hill"],
                          capture_output=True, text=True, env=env, cwd=REPO, timeout=300)
    assert done.returncode == 0, done.stdout[-3000:]
    assert "1 passed" in done.stdout


@pytest.mark.parametrize("options, budget", [({}, 12), ({"budget": 50}, 50)])
def test_cgda_execute_tells_nevergrad_its_budget(options, budget, tmp_path, monkeypatch):
    """--max-evals reaches a nevergrad optimizer as its budget (through the
    problem) unless the agent's own option says otherwise."""
    from cgda_gym.app.config import RunConfig
    from cgda_gym.app.run import run

    given = {}
    make = agents.make

    def recording(name, problem, **kwargs):  # the real factory, the budget the agent plans for noted
        agent = make(name, problem, **kwargs)
        given.update(problem=problem.budget, budget=agent.budget)
        return agent

    monkeypatch.setattr(agents, "make", recording)
    result = run(RunConfig(action="wax", agent="ng:OnePlusOne", max_evals=12, agent_options=options,
                           env={"n_waypoints": 2}, out=str(tmp_path / "run")))
    assert given == {"problem": 12, "budget": budget} and result["evaluations"] == 12
