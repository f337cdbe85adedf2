"""The records an :class:`~cgda_gym.task.spec.ActionSpec` holds besides its
data: how its episodes and demonstrations start (:class:`StartState`) and its
scripted demonstrator (:class:`Demonstration`). Both are importable from
:mod:`cgda_gym.task.spec` too.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from ..core.feature_space import FEATURE_BOUNDS
from ..core.paths import SPATIAL
from ..errors import UserError

__all__ = ["StartState", "Demonstration"]


@dataclass(frozen=True)
class StartState:
    """How an episode and a demonstration of the action start.

    Attributes:
        grasped: the object starts welded in the robot's hand (the scene's
            ``grasp``), at the ``home`` keyframe; False releases it.
        object_position: where the released object is put (world frame,
            metres), in its ``home`` orientation; None keeps it where
            ``home`` has it.
        fixed: the released object is held still where it starts (the
            scene's ``fixture``), as if clamped.
        arm: the arm's start pose where it is not ``home``'s: joint angles in
            radians by joint name (a mapping, kept as sorted ``(name, angle)``
            pairs), the position actuators' targets set alike; for example
            PAINT starts with the nozzle already aimed at the object, as the
            demonstrator's spray can is. Only with a released object (a
            grasped one stays where ``home`` puts the hand).
    """

    grasped: bool = True
    object_position: tuple[float, float, float] | None = None
    fixed: bool = False
    arm: tuple[tuple[str, float], ...] = ()

    def __post_init__(self):
        for name in ("grasped", "fixed"):
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"StartState.{name} must be True or False, got {getattr(self, name)!r}")
        if self.fixed and self.grasped:
            raise UserError("StartState: a grasped object cannot also be fixed; give grasped=False")
        if self.grasped and self.object_position is not None:
            raise UserError("StartState: a grasped object starts where the hand holds it; "
                            "object_position is for a released one: give grasped=False, or leave "
                            "object_position out")
        if self.object_position is not None:
            pos = tuple(float(v) for v in self.object_position)
            if len(pos) != 3 or not all(np.isfinite(pos)):
                raise UserError(f"StartState.object_position must be 3 finite numbers, "
                                f"got {self.object_position!r}")
            outside = [f"{f} {v:g}" for f, v in zip(SPATIAL, pos)
                       if not FEATURE_BOUNDS[f][0] <= v <= FEATURE_BOUNDS[f][1]]
            if outside:
                scene = ", ".join(f"{f} {FEATURE_BOUNDS[f]}" for f in SPATIAL)
                raise UserError(f"StartState.object_position: {', '.join(outside)} m is outside the "
                                f"scene the camera observes ({scene} m): positions are in metres, "
                                "in the world frame")
            object.__setattr__(self, "object_position", pos)
        arm = self.arm.items() if isinstance(self.arm, Mapping) else self.arm
        try:
            pairs = tuple(sorted((str(name), float(angle)) for name, angle in arm))
        except (TypeError, ValueError):
            raise UserError(f"StartState.arm must map joint names to angles in radians, "
                            f"got {self.arm!r}") from None
        if not all(np.isfinite(angle) for _, angle in pairs) or \
                len({name for name, _ in pairs}) != len(pairs):
            raise UserError(f"StartState.arm must map distinct joint names to finite angles, "
                            f"got {self.arm!r}")
        if pairs and self.grasped:
            raise UserError("StartState: an arm pose other than home's needs a released object "
                            "(grasped=False); a grasped object starts where home puts the hand")
        object.__setattr__(self, "arm", pairs)


@dataclass(frozen=True)
class Demonstration:
    """A scripted demonstrator of an action (how a person would perform it).

    Attributes:
        motion: ``motion(scene) -> pose``, called once with the demonstrator's
            :class:`~cgda_gym.world.scene.Scene` at its start; ``pose(s,
            amplitude, offset)`` gives the object's ``(position, quaternion,
            tool)`` at progress ``s`` in [0, 1] for a repetition of relative
            size ``amplitude`` whose hand is displaced by ``offset`` (metres);
            ``tool`` is the demonstrator's spray nozzle, ``(position,
            direction)``, or None (it paints nothing).
        stream: mixed with the seed of :func:`~cgda_gym.task.demos.record_demos`
            so that every action draws repetitions of its own (None: from the
            action's name).
    """

    motion: Callable
    stream: int | None = None
