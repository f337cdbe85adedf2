"""The genome view of ``CGDA-v0``: an episode as one candidate of
``n_waypoints x len(joints)`` values in [-1, 1], waypoint after waypoint.
Its own module, so that the evaluator and the kinematic imitation, which
both speak in genomes, import it without importing each other."""

from __future__ import annotations

import numpy as np

__all__ = ["GenomeSpace"]


class GenomeSpace:
    """The genome view of an environment (a ``CGDAEnv`` or a wrapper of one).

    Attributes:
        size: values per genome, ``n_waypoints x len(joints)``.
        home: the genome that holds the start pose (``home``, or the
            action's :attr:`~cgda_gym.task.spec.StartState.arm` pose) at every
            waypoint: a natural first guess, since every reference starts
            where the robot starts.
    """

    def __init__(self, env):
        base = env.unwrapped
        self.n_waypoints = base.n_waypoints
        self.n_joints = len(base.joints)
        self.size = self.n_waypoints * self.n_joints
        self._low, self._high = base.scene.ctrl_ranges(base.joints)
        self.home = np.tile(self.encode(base.scene.home_ctrl(base.joints, base.action_spec.start)),
                            self.n_waypoints)

    def encode(self, targets) -> np.ndarray:
        """Actuator targets of the driven joints (radians; the last axis one
        per joint) as genome values, -1 and 1 at the ends of their ranges:
        the inverse of the environment's action mapping."""
        return 2.0 * (np.asarray(targets, dtype=np.float64) - self._low) / (self._high - self._low) - 1.0

    def decode(self, genome) -> np.ndarray:
        """The genome as (n_waypoints, len(joints)) actions."""
        return np.asarray(genome, dtype=np.float64).reshape(self.n_waypoints, self.n_joints)
