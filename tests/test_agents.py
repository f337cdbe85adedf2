"""Every registered agent against one conformance suite on a typed Problem,
then the Problem itself, each agent's own behaviour, results pinned from the
previous implementation, the loop's checkpoints, and `cgda execute` killed
and resumed."""

import functools
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import agents
from agents.base import BOUNDS, Optimizer, Problem
from agents.ga import TournamentGA
from agents.checkpoint import read_checkpoint
from agents.loop import optimize
from agents.operators import (CROSSOVERS, MUTATIONS, arithmetic_crossover, blx_crossover,
                              gaussian_mutation, uniform_mutation, waypoint_mutation)

GENOME_AGENTS = ["ga", "cmaes", "random"]
RL_AGENTS = ["ppo", "sac"]
#: agents that play the problem's demonstration instead of searching: kinematic imitation
ENV_AGENTS = ["replay"]
#: the families' representatives that agents.names() lists, and more members of each
FAMILY_AGENTS = ["ng:NGOpt", "optuna:TPE"]
MORE_FAMILY_AGENTS = ["ng:TwoPointsDE", "optuna:CmaEs"]
#: a short CGDA-v0 (4 waypoints of 3 joints), so that every agent's defaults run quickly
CONFORMANCE_ENV = {"action": "wax", "n_waypoints": 4}
#: enough for every agent's first ask at its defaults (RL: 100 training episodes + the played one)
CONFORMANCE_EVALS = 120


def sphere(x):
    """A simple known function, minimum 0 at 0.3 in every coordinate."""
    return ((np.asarray(x) - 0.3) ** 2).sum(axis=1)


def rosenbrock(x):
    """Rosenbrock's function on the box [-2, 2] (genomes scaled by 2), minimum 0 at 0.5."""
    x = 2.0 * np.asarray(x)
    return (100 * (x[:, 1:] - x[:, :-1] ** 2) ** 2 + (1 - x[:, :-1]) ** 2).sum(axis=1)


def test_every_registered_agent_is_covered_here():
    assert set(agents.names()) == set(GENOME_AGENTS + RL_AGENTS + ENV_AGENTS + FAMILY_AGENTS)


def recording(fn, asked):
    def evaluate(candidates):
        asked.append(np.array(candidates))
        return fn(candidates)
    return evaluate


@pytest.fixture(scope="module")
def episode():
    """An evaluator of CONFORMANCE_ENV's episodes, and the Problem of one seed built on it."""
    from cgda_gym.task.env import CGDAEnv
    from cgda_gym.task.evaluation import TrajectoryEvaluator

    with TrajectoryEvaluator(CONFORMANCE_ENV) as evaluate:
        def problem(seed):
            return Problem(dimension=evaluate.genome_size, seed=seed, x0=evaluate.home_genome,
                           make_env=functools.partial(CGDAEnv, ground_truth=False, **CONFORMANCE_ENV),
                           demonstration=evaluate.demonstration)
        yield evaluate, problem


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in ("ppo", "sac") else n
                                  for n in agents.names() + MORE_FAMILY_AGENTS])
def test_conformance(name, episode, tmp_path):
    """The same Problem, budget and checks for every registered agent."""
    evaluate, problem = episode
    agent = agents.make(name, problem(3))
    assert isinstance(agent, Optimizer) and agent.dimension == problem(3).dimension
    assert type(agent.needs_budget) is bool and type(agent.checkpointable) is bool
    assert callable(agent.cost) and agents.factory(name).checkpointable == agent.checkpointable
    if agent.needs_budget:
        with pytest.raises(ValueError, match="never stops by itself"):
            optimize(agent, evaluate)
    asked, path = [], tmp_path / "ckpt.npz"
    run = optimize(agent, recording(evaluate, asked), max_evals=CONFORMANCE_EVALS, checkpoint=path)
    result = run.agent.result
    everything = np.concatenate(asked)
    low, high = problem(3).bounds
    assert everything.min() >= low and everything.max() <= high                  # bounds
    assert len(everything) <= result.evaluations <= CONFORMANCE_EVALS            # budget
    assert result.genome is not None and result.genome.shape == (problem(3).dimension,)
    assert result.value == pytest.approx(evaluate(result.genome[None])[0], rel=1e-12)
    evals, values = zip(*result.history)
    assert list(values) == sorted(values, reverse=True) and list(evals) == sorted(evals)
    assert path.is_file() == agent.checkpointable                                # capability honoured
    if agent.checkpointable:  # its checkpoint restores a fresh agent made the same way
        replayed = read_checkpoint(path).restore(agents.make(name, problem(3))).result
        assert replayed.history == result.history and replayed.evaluations == result.evaluations
        np.testing.assert_array_equal(replayed.genome, result.genome)
    again = optimize(agents.make(name, problem(3)), evaluate, max_evals=CONFORMANCE_EVALS).agent.result
    np.testing.assert_array_equal(again.genome, result.genome)                  # same seed, same result
    assert again.history == result.history


@pytest.mark.parametrize("name", GENOME_AGENTS)
def test_genome_agents_improve_on_a_sphere(name):
    asked = []
    run = optimize(agents.make(name, Problem(dimension=4, seed=3)), recording(sphere, asked),
                   max_evals=600)
    result = run.agent.result
    assert result.evaluations == len(np.concatenate(asked)) <= 600
    other = optimize(agents.make(name, Problem(dimension=4, seed=4)), sphere, max_evals=600).agent.result
    assert other.value != result.value
    assert result.value < 0.5 * sphere(asked[0]).min()
    assert result.value == pytest.approx(sphere(result.genome[None])[0])


@pytest.mark.parametrize("name", GENOME_AGENTS + FAMILY_AGENTS + MORE_FAMILY_AGENTS)
def test_an_agent_given_a_first_guess_evaluates_it_first(name):
    """So that no execution ends worse than its first guess (on CGDA-v0, the
    arm held still)."""
    x0 = np.linspace(-0.5, 0.5, 4)
    asked = []
    run = optimize(agents.make(name, Problem(dimension=4, seed=2, x0=x0)), recording(sphere, asked),
                   max_evals=60)
    assert any((batch == x0).all(axis=1).any() for batch in asked[:1]), f"{name} did not ask x0 first"
    assert run.agent.result.value <= sphere(x0[None])[0]


@pytest.mark.parametrize("name", GENOME_AGENTS)
def test_genome_agents_respect_other_bounds_and_leave_global_randomness_alone(name):
    state = np.random.get_state()[1].copy()
    asked = []
    optimize(agents.make(name, Problem(dimension=5, seed=0, bounds=(0.0, 0.5))), recording(sphere, asked),
             max_evals=300)
    everything = np.concatenate(asked)
    assert everything.min() >= 0.0 and everything.max() <= 0.5
    np.testing.assert_array_equal(np.random.get_state()[1], state)


#: (agent, options, function, best D, evaluations, improvements): the implementation before
#: the operators became functions of agents.operators, Problem(dimension, seed=3), 600
#: evaluations. The best value is compared within a relative 1e-6. CMA-ES is not pinned
#: here: its path runs through BLAS (the eigendecomposition) and pycma's version, so that a
#: figure recorded on one machine differs on another (Rosenbrock's 2.450 of cgda-gym 0.6 is
#: 2.172 with numpy 2.4 and pycma 4.6); test_cmaes_is_pycma_with_the_agents_sampler checks it
#: against pycma itself, on the machine at hand.
PINNED = [
    ("ga", {"population": 20}, sphere, 4, 0.0001235266415685219, 600, 27),   # 0.5's default population
    ("ga", {"population": 20}, rosenbrock, 6, 4.58613735564956, 600, 33),
    ("ga", {"crossover": "arithmetic", "mutation": "uniform", "population": 12, "batch": 2}, sphere, 4,
     0.00114741206949954, 594, 24),
    ("ga", {"crossover": "arithmetic", "mutation": "uniform", "population": 12, "batch": 2}, rosenbrock, 6,
     4.316748936243414, 600, 38),
    ("random", {}, sphere, 4, 0.08199930035806915, 600, 2),
    ("random", {}, rosenbrock, 6, 59.499291054586905, 600, 5),
]


@pytest.mark.parametrize("name, options, fn, dimension, value, evaluations, improvements", PINNED)
def test_results_are_those_of_the_previous_implementation(name, options, fn, dimension, value,
                                                          evaluations, improvements):
    result = optimize(agents.make(name, Problem(dimension=dimension, seed=3), **options), fn,
                      max_evals=600).agent.result
    assert result.value == pytest.approx(value, rel=1e-6)
    assert (result.evaluations, len(result.history)) == (evaluations, improvements)


@pytest.mark.parametrize("fn, dimension", [(sphere, 4), (rosenbrock, 6)])
def test_cmaes_is_pycma_with_the_agents_sampler(fn, dimension):
    """The cmaes agent is pycma's CMA-ES, started at the box's centre with
    step 0.3, its samples drawn from default_rng(seed), stopping at pycma's
    own criteria or before an ask that would exceed the budget: a plain loop
    over pycma gives the same candidates and values, bit for bit."""
    import cma

    from agents.cmaes import FLAT_FITNESS_ITERATIONS, SIGMA0

    rng = np.random.default_rng(3)
    es = cma.CMAEvolutionStrategy(np.zeros(dimension), SIGMA0, {
        "bounds": [-1.0, 1.0], "seed": float("nan"), "randn": lambda *shape: rng.standard_normal(shape),
        "verbose": -9, "verb_disp": 0, "verb_log": 0, "verb_filenameprefix": "",
        "tolflatfitness": FLAT_FITNESS_ITERATIONS})
    plain, evaluations = [], 0
    while not es.stop() and evaluations + es.popsize <= 600:
        candidates = np.array(es.ask())
        es.tell(list(candidates), list(fn(candidates)))
        plain.append(candidates)
        evaluations += len(candidates)
    asked = []
    result = optimize(agents.make("cmaes", Problem(dimension=dimension, seed=3)), recording(fn, asked),
                      max_evals=600).agent.result
    assert result.evaluations == evaluations and len(asked) == len(plain)
    for ours, theirs in zip(asked, plain):
        assert ours.tobytes() == theirs.tobytes()
    assert result.value == fn(np.concatenate(plain)).min()


@pytest.mark.parametrize("kwargs, match", [
    ({"dimension": 0}, "Problem.dimension must be an integer from 1 to 10000"),
    ({"dimension": True}, "Problem.dimension must be an integer"),
    ({"dimension": 2.0}, "Problem.dimension must be an integer"),
    ({"dimension": 2, "seed": -1}, "Problem.seed must be an integer from 0 to 4294967295"),
    ({"dimension": 2, "seed": 2 ** 32}, "Problem.seed must be an integer from 0 to 4294967295, got 4294967296"),
    ({"dimension": 2, "seed": 1.5}, "Problem.seed must be an integer"),
    ({"dimension": 2, "bounds": (1.0, 1.0)}, "Problem.bounds must be finite with low < high"),
    ({"dimension": 2, "bounds": (0.0, np.inf)}, "Problem.bounds must be finite"),
    ({"dimension": 2, "bounds": (0.0,)}, "Problem.bounds must be two numbers"),
    ({"dimension": 2, "x0": [0.0, 0.0, 0.0]}, r"Problem.x0 must have shape \(2,\)"),
    ({"dimension": 2, "x0": [0.0, np.nan]}, "Problem.x0 must be finite"),
    ({"dimension": 2, "x0": [0.0, 1.5]}, "Problem.x0 must lie within the bounds"),
    ({"dimension": 2, "make_env": "CGDA-v0"}, "Problem.make_env must be None or a callable"),
    ({"dimension": 2, "batch": 0}, "Problem.batch must be an integer >= 1"),
])
def test_problem_says_which_field_is_wrong(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Problem(**kwargs)


def test_problem_is_frozen_and_keeps_a_float_copy_of_x0():
    guess = [0, 1]
    problem = Problem(dimension=np.int64(2), x0=guess, bounds=(-1, 1))
    assert problem.x0.dtype == np.float64 and not problem.x0.flags.writeable
    assert type(problem.dimension) is int and problem.bounds == BOUNDS
    with pytest.raises(AttributeError):
        problem.seed = 1
    with pytest.raises(TypeError, match="problem must be an agents.Problem"):
        agents.make("ga", 4)


def test_the_budgets_stop_is_numbers_and_its_text_is_made_from_them():
    """A batch that would exceed the budget is not asked for: Run.budget holds
    the numbers (budget, evaluations run, the next batch), Run.stop their text."""
    from agents.loop import BudgetStop

    short = optimize(agents.make("random", Problem(dimension=4, seed=0), population=3), sphere, max_evals=10)
    assert short.agent.result.evaluations == 9
    assert short.budget == BudgetStop(max_evals=10, evaluations=9, next_batch=3) and not short.budget.spent
    assert short.stop == {"max_evaluations": "10 (the next batch of 3 would exceed it; 9 run)"}
    spent = optimize(agents.make("random", Problem(dimension=4, seed=0), population=3), sphere, max_evals=9)
    assert spent.budget == BudgetStop(max_evals=9, evaluations=9) and spent.budget.spent
    assert spent.stop == {"max_evaluations": "9"} and spent.budget.to_dict() == {
        "max_evals": 9, "evaluations": 9, "next_batch": None}
    assert optimize(agents.make("ga", Problem(dimension=3, seed=0), restarts=0), sphere).budget is None


def test_problem_batch_is_the_default_and_an_option_wins():
    batched = Problem(dimension=4, batch=5)
    assert agents.make("ga", batched).batch == 5
    assert agents.make("ga", batched, batch=2).batch == 2
    assert agents.make("ga", Problem(dimension=4)).batch == 1
    assert agents.make("random", batched).ask().shape == (5, 4)
    assert agents.make("random", batched, population=3).ask().shape == (3, 4)
    assert agents.make("cmaes", batched).population == 5
    assert agents.make("cmaes", batched, population=7).population == 7
    assert agents.make("ga", batched).population == 15          # room for 5 tournaments
    assert agents.make("ga", Problem(dimension=4)).population == 6
    with pytest.raises(ValueError, match="batch must be between 1 and population // 3 = 3"):
        agents.make("ga", Problem(dimension=4, batch=4), population=10)


def test_operators_are_pure_and_stay_in_the_bounds():
    bounds = (-1.0, 1.0)
    a, b = np.array([-0.9, 0.0, 0.95]), np.array([0.9, 0.1, 1.0])
    a0, b0 = a.copy(), b.copy()
    for child in (blx_crossover(a, b, 0.5, np.random.default_rng(0), bounds),
                  arithmetic_crossover(a, b, np.random.default_rng(0), bounds)):
        assert child.shape == a.shape and child.min() >= -1.0 and child.max() <= 1.0
    for mutant in (gaussian_mutation(a, 0.1, np.random.default_rng(0), bounds),
                   uniform_mutation(a, np.random.default_rng(0), bounds)):
        assert (mutant != a).sum() == 1 and mutant.min() >= -1.0 and mutant.max() <= 1.0
    np.testing.assert_array_equal(a, a0)
    np.testing.assert_array_equal(b, b0)
    # the same Generator state gives the same offspring: the only randomness is rng
    np.testing.assert_array_equal(blx_crossover(a, b, 0.5, np.random.default_rng(1), bounds),
                                  blx_crossover(a, b, 0.5, np.random.default_rng(1), bounds))
    assert set(CROSSOVERS) == {"blx", "arithmetic"} and set(MUTATIONS) == {"gauss", "uniform"}
    with pytest.raises(ValueError, match="crossover must be one of 'blx', 'arithmetic'"):
        agents.make("ga", Problem(dimension=3), crossover="sbx")


def test_waypoint_mutation_moves_one_waypoints_genes_together():
    """Every gene of one waypoint (``size`` consecutive genes) moves, and no
    other; each by its own N(0, sigma x range), clipped; rng is the only
    randomness and the argument is left as it was."""
    x = np.zeros(12)
    moved = np.zeros(4, dtype=int)
    steps = []
    for seed in range(400):
        mutant = waypoint_mutation(x, 0.1, 3, np.random.default_rng(seed), (-1.0, 1.0))
        changed = np.flatnonzero(mutant != x)
        assert changed[0] % 3 == 0 and list(changed) == list(range(changed[0], changed[0] + 3))
        moved[changed[0] // 3] += 1
        steps.extend(mutant[changed])
    assert moved.min() > 70                                   # each of the 4 waypoints, uniformly
    assert abs(np.std(steps) / 0.2 - 1.0) < 0.1               # sigma 0.1 of the range 2
    np.testing.assert_array_equal(x, 0.0)
    edge = waypoint_mutation(np.full(6, 0.99), 0.5, 2, np.random.default_rng(0), (-1.0, 1.0))
    assert edge.max() <= 1.0 and edge.min() >= -1.0
    np.testing.assert_array_equal(waypoint_mutation(x, 0.1, 3, np.random.default_rng(7), (-1.0, 1.0)),
                                  waypoint_mutation(x, 0.1, 3, np.random.default_rng(7), (-1.0, 1.0)))


def test_ga_waypoint_share_mutates_that_share_of_offspring_by_waypoints():
    """waypoint_share=0.5: of the mutated offspring of identical parents, about
    half differ from them in a whole waypoint (3 genes), the others in one
    gene; it needs the problem's waypoint_size; 0 is the GA without it."""
    problem = Problem(dimension=30, seed=4, waypoint_size=3)
    ga = TournamentGA(problem, crossover="arithmetic", waypoint_share=0.5)
    ga.tell(pop := ga.ask(), np.arange(float(len(pop))))
    counts = {1: 0, 3: 0}
    for _ in range(2000):
        ga.genomes[:] = 0.25
        child = ga.ask()[0]
        changed = np.flatnonzero(child != 0.25)
        if len(changed):
            counts[len(changed)] += 1
            if len(changed) == 3:
                assert changed[0] % 3 == 0 and changed[2] == changed[0] + 2
        ga.tell(child[None], [10.0])
    assert abs(counts[3] / (counts[1] + counts[3]) - 0.5) < 0.05
    assert abs((counts[1] + counts[3]) / 2000 - 0.7) < 0.04    # the mutation rate is unchanged
    with pytest.raises(ValueError, match="waypoint_share > 0 needs a problem with a waypoint_size"):
        TournamentGA(Problem(dimension=30), waypoint_share=0.5)
    for bad in (1.5, -0.1, float("nan"), float("inf"), True, "0.5"):
        with pytest.raises(ValueError, match=r"waypoint_share must be a number in \[0, 1\], got "):
            TournamentGA(problem, waypoint_share=bad)
    with pytest.raises(ValueError, match="Problem.waypoint_size must divide the dimension 30, got 4"):
        Problem(dimension=30, waypoint_size=4)
    for bad in (0, True, 2.0):
        with pytest.raises(ValueError, match="Problem.waypoint_size must be an integer"):
            Problem(dimension=30, waypoint_size=bad)
    # a waypoint_size alone changes nothing (that a share of 0 draws nothing more, the pinned
    # runs of test_results_are_those_of_the_previous_implementation check)
    plain, sized = (optimize(TournamentGA(Problem(dimension=6, seed=3, waypoint_size=size)), sphere,
                             max_evals=300).agent.result for size in (None, 2))
    assert plain.value == sized.value and plain.history == sized.history


def test_ga_is_a_steady_state_tournament():
    ga = TournamentGA(Problem(dimension=4, seed=0), population=9)
    pop = ga.ask()
    assert pop.shape == (9, 4)
    ga.tell(pop, sphere(pop))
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
    assert ga.steps == 300 and ga.generation == 300 // 9


def test_ga_mutation_rate_and_operators():
    rng_probe = TournamentGA(Problem(dimension=50, seed=1), population=6, mutation="uniform",
                             crossover="arithmetic")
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
    ga = TournamentGA(Problem(dimension=3, seed=0), population=10)
    run = optimize(ga, lambda x: np.ones(len(x)))
    assert "stagnation" in run.stop
    assert ga.result.evaluations == 10 + 10 * 10


def test_ga_restarts_about_its_best_before_it_stops():
    """restarts=2: on each stagnation a new population about the best genome
    (the best itself first), twice, then the paper's stop; a sphere improves
    after a restart; bad counts are refused."""
    ga = TournamentGA(Problem(dimension=3, seed=0), population=10, restarts=2)
    run = optimize(ga, lambda x: np.ones(len(x)))
    assert ga.result.evaluations == 3 * (10 + 10 * 10) and ga.restarts_done == 2
    assert "after 2 restarts" in run.stop["stagnation"]

    plain = TournamentGA(Problem(dimension=4, seed=1), population=6, stagnation=2)
    restarted = TournamentGA(Problem(dimension=4, seed=1), population=6, stagnation=2, restarts=5)
    optimize(plain, sphere)
    before = restarted.result
    optimize(restarted, sphere)
    assert restarted.result.value <= plain.result.value and restarted.restarts_done == 5
    assert before is restarted.result  # one result over all the restarts
    with pytest.raises(ValueError, match="restarts must be None or an integer >= 0"):
        TournamentGA(Problem(dimension=3), restarts=-1)


def test_ga_restarts_shrink_their_spread():
    """shrink=0.5: the k-th restart's population spreads about the best genome
    init_sigma x 0.5 ** k of the range, and its mutation moves genes sigma x
    0.5 ** k."""
    ga = TournamentGA(Problem(dimension=400, seed=2, bounds=(-10.0, 10.0)), population=10,
                      init_sigma=0.01, shrink=0.5, restarts=3)
    spreads = []
    while not ga.stop():
        candidates = ga.ask()
        if ga.genomes is None and ga.restarts_done:   # a restart's first population
            spreads.append(float(np.std(candidates[1:] - candidates[0])) / 20.0)
        ga.tell(candidates, np.ones(len(candidates)))
    np.testing.assert_allclose(spreads, [0.01 * 0.5, 0.01 * 0.25, 0.01 * 0.125], rtol=0.05)
    # and its Gaussian mutation: with no spread the restart's population is the
    # best genome alone, an arithmetic crossover gives it back, and the first
    # offspring differs from it by the mutation alone
    moves = {1: [], 2: []}
    for seed in range(150):
        ga = TournamentGA(Problem(dimension=2, seed=seed, bounds=(-10.0, 10.0)), population=3,
                          crossover="arithmetic", mutation_probability=1.0, init_sigma=0.0,
                          shrink=0.5, restarts=2, stagnation=1)
        first = None
        while not ga.stop():
            fresh = ga.genomes is None
            candidates = ga.ask()
            if fresh:
                first = candidates[0]
            elif first is not None:
                if ga.restarts_done in moves:
                    moves[ga.restarts_done].append(float(np.abs(candidates[0] - first).max()))
                first = None
            ga.tell(candidates, np.ones(len(candidates)))
    steps = [float(np.sqrt(np.mean(np.square(moves[k])))) / 20.0 for k in (1, 2)]
    np.testing.assert_allclose(steps, [0.1 * 0.5, 0.1 * 0.25], rtol=0.15)
    for bad in (0, 1.5, True, "0.5"):
        with pytest.raises(ValueError, match=r"shrink must be a number in \(0, 1\], got"):
            TournamentGA(Problem(dimension=3), shrink=bad)


def test_ga_spends_the_budget_it_is_given_unless_asked_for_the_papers_stop():
    """Given a budget, the GA restarts on stagnation until it has spent it;
    restarts=0 stops at the first stagnation, as the paper's GA (ga-lab)."""
    def make(**options):
        return TournamentGA(Problem(dimension=3, seed=0), population=6, stagnation=2, **options)
    spent = optimize(make(budget=500), sphere, max_evals=500)
    # all of it, but for a restart's first population (6) that would not fit
    assert 500 - 6 < spent.agent.result.evaluations <= 500 and spent.agent.restarts_done >= 2
    assert "budget" in spent.stop or "max_evaluations" in spent.stop
    paper = optimize(make(budget=500, restarts=0), sphere, max_evals=500)
    assert paper.agent.result.evaluations < 500 and "stagnation" in paper.stop
    assert optimize(make(), sphere).agent.restarts_done == 0  # no budget: the paper's stop
    # cgda execute and cgda bench tell theirs through the problem; the GA's own option overrides it
    told = agents.make("ga", agents.Problem(dimension=4, seed=0, budget=500))
    assert told.budget == 500 and agents.make("ga", agents.Problem(dimension=4, budget=500), budget=60).budget == 60
    with pytest.raises(ValueError, match="budget must be None or an integer >= 1"):
        make(budget=0)


def test_ga_restarts_replay_from_a_checkpoint(tmp_path):
    """A run with restarts, killed and resumed from its checkpoint, ends as the
    uninterrupted run does."""
    def make():
        return TournamentGA(Problem(dimension=3, seed=4), population=6, stagnation=2, restarts=3)

    whole = optimize(make(), sphere, max_evals=150)
    optimize(make(), sphere, max_evals=70, checkpoint=tmp_path / "ga.npz")
    resumed = optimize(make(), sphere, max_evals=150, checkpoint=tmp_path / "ga.npz", resume=True)
    assert resumed.agent.result.value == whole.agent.result.value
    assert resumed.agent.restarts_done == whole.agent.restarts_done
    np.testing.assert_array_equal(resumed.agent.result.genome, whole.agent.result.genome)


def test_ga_batches_independent_tournaments():
    ga = TournamentGA(Problem(dimension=5, seed=0), population=12, batch=4)
    ga.tell(p := ga.ask(), sphere(p))
    children = ga.ask()
    assert children.shape == (4, 5) and len(set(ga._pending)) == 4
    with pytest.raises(ValueError, match="batch must be between 1 and"):
        TournamentGA(Problem(dimension=5), population=12, batch=5)


def test_cmaes_leaves_the_global_random_state_alone():
    state = np.random.get_state()[1].copy()
    optimize(agents.make("cmaes", Problem(dimension=6, seed=0)), sphere, max_evals=200)
    np.testing.assert_array_equal(np.random.get_state()[1], state)
    assert agents.make("cmaes", Problem(dimension=6, seed=0), population=7).population == 7


def test_tell_rejects_bad_values():
    agent = agents.make("random", Problem(dimension=3))
    x = agent.ask()
    with pytest.raises(ValueError, match="non-finite"):
        agent.tell(x, np.full(len(x), np.nan))
    with pytest.raises(ValueError, match="candidates but"):
        agent.tell(x, np.zeros(len(x) + 1))


def test_registry_names_plugins_and_errors(tmp_path, monkeypatch):
    with pytest.raises(KeyError, match="no agent named 'nope'; available: ga, cmaes"):
        agents.make("nope", Problem(dimension=3))
    with pytest.raises(ValueError, match="an agent named 'ga' is registered already"):
        agents.register("ga", TournamentGA)
    # a third-party package's entry point, found through the installed metadata
    dist = tmp_path / "my_es-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: my-es\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[cgda_gym.agents]\nmy-random = agents.random_search:RandomSearch\n"
                                           "bare = agents.operators:blx_crossover\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert "my-random" in agents.names()
    assert agents.make("my-random", Problem(dimension=4, seed=0)).ask().shape == (20, 4)
    with pytest.raises(TypeError, match="does not declare needs_budget, checkpointable"):
        agents.factory("bare")


def test_optimize_takes_only_optimizers():
    with pytest.raises(TypeError, match="is not an agents.base.Optimizer"):
        optimize(object(), sphere, max_evals=10)


@pytest.mark.parametrize("name", GENOME_AGENTS)
def test_checkpoint_resume_reaches_the_uninterrupted_result(name, tmp_path):
    """Interrupted, then resumed by replaying the log into a fresh agent: the
    same run as one never interrupted (GA, CMA-ES, random are deterministic)."""
    def fresh():
        return agents.make(name, Problem(dimension=6, seed=5))

    full = optimize(fresh(), sphere, max_evals=400)
    path = tmp_path / "ckpt.npz"

    def interrupt(agent):
        if agent.result.evaluations >= 150:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        optimize(fresh(), sphere, max_evals=400, callback=interrupt, checkpoint=path,
                 settings={"seed": 5})
    checkpoint = read_checkpoint(path)
    assert 150 <= checkpoint.evaluations < 150 + 20 and checkpoint.settings == {"seed": 5}
    assert checkpoint.wall_time_s > 0
    resumed = optimize(fresh(), sphere, max_evals=400, checkpoint=path, settings={"seed": 5},
                       resume=True)
    assert resumed.agent.result.history == full.agent.result.history
    assert resumed.stop == full.stop
    np.testing.assert_array_equal(resumed.agent.result.genome, full.agent.result.genome)
    assert read_checkpoint(path).evaluations == full.agent.result.evaluations


@pytest.mark.parametrize("agent, workers, after", [("ga", 1, 30), pytest.param("ga", 2, 30, marks=pytest.mark.slow),
                                                    pytest.param("sac", 1, 33, marks=pytest.mark.slow)])
def test_cgda_execute_killed_and_resumed(agent, workers, after, tmp_path):
    """A real run killed mid-way (SIGKILL), resumed, equals one never interrupted
    (SAC: killed once it learns, after 20 episodes; resumed from its saved state)."""
    cmd = [sys.executable, "-m", "cgda_gym", "execute", "--action", "wax", "--agent", agent,
           "--seed", "1", "--max-evals", "70", "--workers", str(workers)]
    cmd += ["--batch", "2"] if agent == "ga" else ["--agent-option", "chunk_episodes=10"]
    subprocess.run(cmd + ["--out", str(tmp_path / "whole")], check=True, capture_output=True, timeout=300)
    out = tmp_path / "killed"
    proc = subprocess.Popen(cmd + ["--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline:
        ckpt = out / "checkpoint.npz"
        if ckpt.is_file() and read_checkpoint(ckpt).evaluations >= after:
            break
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (out / "result.json").exists()
    subprocess.run([sys.executable, "-m", "cgda_gym", "execute", "--resume", str(out)], check=True,
                   capture_output=True, timeout=300)
    whole = json.loads((tmp_path / "whole" / "result.json").read_text())
    resumed = json.loads((out / "result.json").read_text())
    for key in ("best_discrepancy", "evaluations", "best_genome", "history", "reference_discrepancy",
                "stop"):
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

    ga = TournamentGA(Problem(dimension=3, seed=0), population=10)
    optimize(ga, improving_until_39)
    improved_at = ga.result.history[-1][0]
    assert ga.result.evaluations - improved_at == 10 * 10


def test_agents_that_never_stop_need_a_budget():
    with pytest.raises(ValueError, match="never stops by itself: give it max_evals"):
        optimize(agents.make("random", Problem(dimension=3)), sphere)


def test_rl_history_counts_training_episodes(episode):
    agent = agents.make("ppo", episode[1](0), chunk_episodes=10)
    candidates = agent.ask()
    assert agent.cost(candidates) >= 11
    agent.tell(candidates, [1.0])
    assert agent.result.evaluations >= 11
    assert agent.result.history == [(agent.result.evaluations, 1.0)]


def test_rl_training_leaves_no_log_folder_of_stable_baselines3(episode, tmp_path, monkeypatch):
    """SB3's default logger makes a folder SB3-<time> in the temporary folder
    at every learn(); an agent without tensorboard_log makes none."""
    import tempfile

    monkeypatch.setenv("TMPDIR", str(tmp_path))
    monkeypatch.setattr(tempfile, "tempdir", None)   # read TMPDIR again
    agent = agents.make("ppo", episode[1](0), chunk_episodes=10)
    candidates = agent.ask()
    agent.tell(candidates, [1.0])
    assert agent.result.evaluations >= 11 and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", RL_AGENTS)
def test_rl_agents_need_an_environment_that_fits(name, episode):
    with pytest.raises(ValueError, match=f"{name} needs a problem with make_env"):
        agents.make(name, Problem(dimension=12))
    problem = episode[1](0)
    with pytest.raises(ValueError, match="steps take 3 actions each, which do not divide problem.dimension 13"):
        agents.make(name, Problem(dimension=13, make_env=problem.make_env))
    longer = agents.make(name, Problem(dimension=15, make_env=problem.make_env), chunk_episodes=1)
    with pytest.raises(ValueError, match="episodes end after 4 steps, but problem.dimension 15 is 5 steps"):
        longer.ask()


def test_execute_with_a_budget_below_the_first_batch_says_so(tmp_path):
    from cgda_gym.app.run import execute
    with pytest.raises(ValueError, match="smaller than ga's first batch"):
        execute(agent="ga", max_evals=5, out=tmp_path, progress=False)


def test_a_first_guess_goes_to_agents_that_take_one():
    x0 = np.full(4, 0.3)
    cma = agents.make("cmaes", Problem(dimension=4, seed=0, x0=x0))
    np.testing.assert_allclose(cma.es.mean, x0)
    np.testing.assert_allclose(agents.make("cmaes", Problem(dimension=4, bounds=(0, 2))).es.mean, 1.0)
    # the GA seeds its first population about x0 (x0 itself first) unless told init="uniform"
    ga = agents.make("ga", Problem(dimension=4, seed=0, x0=x0)).ask()
    np.testing.assert_array_equal(ga[0], x0)
    assert np.abs(ga - x0).max() < 1.0 and np.abs(ga[1:] - x0).max() > 0
    uniform = agents.make("ga", Problem(dimension=4, seed=0, x0=x0), init="uniform").ask()
    np.testing.assert_array_equal(uniform, agents.make("ga", Problem(dimension=4, seed=0)).ask())
    with pytest.raises(ValueError, match="init='x0' needs a problem with a first guess"):
        agents.make("ga", Problem(dimension=4), init="x0")
    # random search asks x0 first, then uniform in the box
    with_guess = agents.make("random", Problem(dimension=4, seed=0, x0=x0)).ask()
    without = agents.make("random", Problem(dimension=4, seed=0)).ask()
    np.testing.assert_array_equal(with_guess[0], x0)
    np.testing.assert_array_equal(with_guess[1:], without[1:])


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) for n in RL_AGENTS])
def test_an_rl_run_resumes_from_its_saved_state_bit_for_bit(name, episode, tmp_path):
    """Interrupted after 3 tells (SAC learning since its 50th episode; 84 steps
    a chunk leave each environment mid-episode), resumed from the state saved
    as data: every later ask equals the uninterrupted run's."""
    evaluate, problem = episode

    def fresh():
        return agents.make(name, problem(1), chunk_episodes=21)

    whole, resumed = [], []
    full = optimize(fresh(), recording(evaluate, whole), max_evals=5 * 27).agent.result
    path = tmp_path / "checkpoint.npz"
    told = []
    optimize(fresh(), evaluate, max_evals=5 * 27, checkpoint=path,
             callback=lambda agent: told.append(agent) or len(told) == 3)
    log = read_checkpoint(path)
    assert log.tells == 3 and log.state["file"] == "checkpoint-state000003.npz"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["checkpoint-state000003.npz", "checkpoint.npz"]
    with np.load(tmp_path / log.state["file"], allow_pickle=False) as archive:  # data, no pickles
        assert all(archive[key].dtype != object for key in archive.files)
    run = optimize(fresh(), recording(evaluate, resumed), max_evals=5 * 27, checkpoint=path, resume=True)
    assert len(resumed) == len(whole) - 3 >= 1
    for later, uninterrupted in zip(resumed, whole[3:]):
        np.testing.assert_array_equal(later, uninterrupted)
    assert run.agent.result.history == full.history and run.agent.result.evaluations == full.evaluations
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        f"checkpoint-state{len(whole):06d}.npz", "checkpoint.npz"]  # the older state removed


def test_an_rl_state_that_does_not_fit_is_refused_by_name(episode, tmp_path):
    evaluate, problem = episode
    path = tmp_path / "checkpoint.npz"
    optimize(agents.make("sac", problem(1), chunk_episodes=10), evaluate, max_evals=11, checkpoint=path)
    other = agents.make("sac", problem(1), chunk_episodes=10, n_envs=3)
    with pytest.raises(agents.CheckpointError, match="checkpoint-state000001.npz: agents.rl:SACAgent "
                       "cannot take this state .*of 2 environments, this agent trains on 3"):
        read_checkpoint(path).restore(other)
    state = tmp_path / "checkpoint-state000001.npz"
    state.write_bytes(state.read_bytes()[:-10])
    with pytest.raises(agents.CheckpointError, match="not the state checkpoint.npz was written with"):
        read_checkpoint(path).restore(agents.make("sac", problem(1), chunk_episodes=10))
    state.unlink()
    with pytest.raises(agents.CheckpointError, match="its state file checkpoint-state000001.npz is missing"):
        read_checkpoint(path).restore(agents.make("sac", problem(1), chunk_episodes=10))


def test_replay_imitates_the_demonstrated_motion_once():
    """replay plays the problem's demonstration (the demonstrator's nominal
    motion through inverse kinematics, which the task layer computes): one
    candidate, the same for every seed, then it stops; on ROTATE the
    kinematics reach every waypoint (the block turned about its centre,
    where the robot holds it) within 2 mm and 3 degrees, and the block turns
    in place: its stray at most the human's (the unit, 5 mm)."""
    from cgda_gym.task.env import CGDAEnv
    from cgda_gym.task.evaluation import TrajectoryEvaluator, rollout

    with TrajectoryEvaluator({"action": "rotate"}) as evaluate:
        # the evaluator's env carries a portable spec (no demonstrator: it holds code), as
        # cgda execute and cgda bench give it; the imitation finds the registered action's demonstrator
        size, demonstration, imitation = evaluate.genome_size, evaluate.demonstration, evaluate.imitation
        runs = [optimize(agents.make("replay", Problem(dimension=size, seed=seed, demonstration=demonstration)),
                         evaluate) for seed in (0, 1)]
    (first, second) = (run.agent for run in runs)
    assert first.result.evaluations == 1 and "replayed" in runs[0].stop
    np.testing.assert_array_equal(first.result.genome, second.result.genome)
    np.testing.assert_array_equal(first.result.genome, demonstration)
    assert "demonstrator" in imitation.source
    assert imitation.position_errors.max() < 0.002 and np.degrees(imitation.angle_errors.max()) < 3.0
    env = CGDAEnv(action="rotate", objective="human-level+excess")
    score = env.judge.score(rollout(env, first.result.genome)[1]["trajectory"])
    assert score.ratios["stray"] <= 1.0 and score.ratios["D[angle]"] <= 1.0
    with pytest.raises(ValueError, match="replay: the problem has no demonstration"):
        agents.make("replay", Problem(dimension=size))
