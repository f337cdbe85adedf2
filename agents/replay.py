"""``replay``: kinematic imitation, the baseline CGDA is set against. It
reproduces the demonstrated motion as programming by demonstration would,
through the arm's inverse kinematics (:mod:`cgda_gym.task.imitation`),
with no search on the effect: one genome, evaluated once, the same for
every seed.

It needs the problem's ``make_env`` (``cgda execute`` and ``cgda bench``
give it): the motion is read from the env's action and scene.
"""

from __future__ import annotations

import numpy as np

from .base import Agent, Problem, check_told

__all__ = ["Replay"]


class Replay(Agent):
    """One candidate: the demonstrated motion through inverse kinematics.

    Args:
        problem: its ``make_env`` makes the environment whose action is imitated.

    Attributes:
        imitation: the :class:`~cgda_gym.task.imitation.Imitation` (what was
            imitated, how closely the kinematics reached each waypoint),
            once asked.
    """

    #: the most episodes it evaluates, whatever the budget (``cgda bench`` plans with it)
    max_episodes = 1

    def __init__(self, problem: Problem):
        super().__init__(problem)
        if problem.make_env is None:
            raise ValueError("replay: the problem has no make_env, and the motion to replay is "
                             "read from the environment's action")
        self._make_env = problem.make_env
        self.imitation = None

    def ask(self) -> np.ndarray:
        if self.imitation is None:
            from cgda_gym.task.imitation import imitate

            env = self._make_env()
            try:
                self.imitation = imitate(env)
            finally:
                env.close()
            if self.imitation.genome.shape != (self.dimension,):
                raise ValueError(f"replay: the environment's genome has {self.imitation.genome.size} "
                                 f"values, the problem {self.dimension}")
        return np.clip(self.imitation.genome, *self.bounds)[None]

    def tell(self, candidates, values) -> None:
        self.result.update(*check_told(self, candidates, values))

    def stop(self) -> dict:
        if self.result.evaluations:
            return {"replayed": "the demonstrated motion, played once (replay does not search)"}
        return {}
