"""``replay``: kinematic imitation, the baseline CGDA is set against. It
reproduces the demonstrated motion as programming by demonstration would,
through the arm's inverse kinematics, with no search on the effect: one
genome, evaluated once, the same for every seed.

The genome is the problem's ``demonstration``, which the task layer computes
(:func:`cgda_gym.task.imitation.imitate`; ``cgda execute`` and ``cgda bench``
give it, and so does :attr:`~cgda_gym.task.evaluation.TrajectoryEvaluator.demonstration`):
the agent sees the :class:`~agents.base.Problem` alone.
"""

from __future__ import annotations

import numpy as np

from cgda_gym.errors import UserError

from .base import Agent, Problem, check_told

__all__ = ["Replay"]


class Replay(Agent):
    """One candidate: the demonstrated motion through inverse kinematics.

    Args:
        problem: its ``demonstration`` is the genome played.
    """

    #: the most episodes it evaluates, whatever the budget (``cgda bench`` plans with it)
    max_episodes = 1

    def __init__(self, problem: Problem):
        super().__init__(problem)
        if problem.demonstration is None:
            raise UserError("replay: the problem has no demonstration (the genome of the "
                            "demonstrated motion through inverse kinematics; cgda execute gives "
                            "it, and TrajectoryEvaluator.demonstration computes it), so there is "
                            "nothing to replay")
        self._genome = problem.demonstration

    def ask(self) -> np.ndarray:
        return np.array(self._genome)[None]

    def tell(self, candidates, values) -> None:
        self.result.update(*check_told(self, candidates, values))

    def stop(self) -> dict:
        if self.result.evaluations:
            return {"replayed": "the demonstrated motion, played once (replay does not search)"}
        return {}
