"""Optimizer plugins for cgda-gym: the agents that execute an action by searching
the robot's joint trajectory.

Built-ins, by name: ``ga`` (the paper's steady-state tournament GA), ``cmaes``
(pycma), ``random`` (random search), ``ppo`` and ``sac`` (stable-baselines3).
Third-party packages add theirs through the entry-point group
``cgda_gym.agents``. One protocol (:mod:`agents.base`), one loop
(:func:`agents.loop.optimize`)::

    import agents
    from cgda_gym.task.evaluation import TrajectoryEvaluator

    with TrajectoryEvaluator({"action": "wax"}, workers=2) as evaluate:
        agent = agents.make("ga", dimension=evaluate.genome_size, seed=0,
                            x0=evaluate.home_genome)  # used by agents that take a first guess
        run = agents.optimize(agent, evaluate, max_evals=2000)
    run.agent.result.value, run.agent.result.genome
"""

from .base import BOUNDS, Optimizer, Result
from .loop import Run, load_checkpoint, optimize
from .registry import make, names, register

__all__ = ["BOUNDS", "Optimizer", "Result", "Run", "optimize", "load_checkpoint", "make", "names",
           "register"]
