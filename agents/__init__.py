"""Optimizer plugins for cgda-gym: the agents that execute an action by searching
the robot's joint trajectory.

Built-ins, by name: ``ga`` (the paper's steady-state tournament GA), ``cmaes``
(pycma), ``random`` (random search), ``ppo`` and ``sac`` (stable-baselines3),
and the baseline they are set against, ``replay`` (the demonstrated motion
through inverse kinematics, no search).
Third-party packages add theirs through the entry-point group
``cgda_gym.agents``. One contract (:mod:`agents.base`): a factory takes a typed
:class:`Problem` and keyword options; the agent declares what the loop needs
to know (``needs_budget``, ``checkpointable``, ``cost``). One loop
(:func:`agents.loop.optimize`)::

    import functools
    import agents
    from cgda_gym.task.env import CGDAEnv
    from cgda_gym.task.evaluation import TrajectoryEvaluator

    with TrajectoryEvaluator({"action": "wax"}, workers=2) as evaluate:
        problem = agents.Problem(
            dimension=evaluate.genome_size, seed=0,
            x0=evaluate.home_genome,  # for agents that take a first guess
            make_env=functools.partial(CGDAEnv, action="wax", ground_truth=False))  # for RL
        agent = agents.make("ga", problem)
        run = agents.optimize(agent, evaluate, max_evals=2000, checkpoint="ga.npz")
    run.agent.result.value, run.agent.result.genome

A checkpoint (:mod:`agents.checkpoint`) holds data, not code: the log of the
batches asked and the values told (and, for PPO and SAC, their state as
arrays: :mod:`agents.snapshot`). To resume, make a fresh agent as the first
was: ``agents.optimize(agents.make("ga", problem), evaluate, max_evals=2000,
checkpoint="ga.npz", resume=True)`` replays the log into it (or gives it the
saved state).
"""

from .base import BOUNDS, Agent, Optimizer, Problem, Result
from .checkpoint import Checkpoint, CheckpointError, ReplayError, read_checkpoint
from .loop import Run, optimize
from .registry import capabilities, factory, make, names, register

__all__ = ["BOUNDS", "Problem", "Optimizer", "Agent", "Result", "Run", "optimize",
           "read_checkpoint", "Checkpoint", "CheckpointError", "ReplayError", "make", "names",
           "factory", "capabilities", "register"]
