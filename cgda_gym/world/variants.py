"""Scene variants: the world changed, the action's reference not (it stays the
demonstrations' effect), so that what an executor does when its usual motion
no longer fits can be measured (the paper's claim that CGDA "generates
alternative motions which accomplish the encoded goals").

A :class:`Variant` adds fixed obstacles to the scene, may shift the arm's
start pose, may let every action drive more joints than its own (an
obstacle can leave an action's three joints no way round it; with the
shoulder's yaw the elbow can swing past), and may put another robot in the
world (``other-arm``: a seven-joint arm of other link lengths, its own model
file, the hand and the grasp the same). :data:`VARIANTS` names them;
``CGDA-v0``'s ``variant`` and ``cgda execute --variant`` take a name, ``cgda
variants`` lists them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np

from ..errors import UserError

__all__ = ["Obstacle", "Variant", "VARIANTS", "get_variant", "build"]


@dataclass(frozen=True)
class Obstacle:
    """A fixed box: its ``name``, centre ``position`` and ``half_size``
    (metres, world frame). It collides with the arm and the object."""

    name: str
    position: tuple[float, float, float]
    half_size: tuple[float, float, float]


@dataclass(frozen=True)
class Variant:
    """A change of the world.

    Attributes:
        name, description: what ``cgda variants`` prints.
        obstacles: boxes added to the scene.
        arm_offset: radians added to the start pose's joint angles (and
            actuator targets), by joint; a held object moves with the hand.
        extra_joints: joints every action drives here besides its own.
        scene: the scene's model file in ``assets/`` (another arm's, with its
            own ``home`` keyframe; its joints named as the TEO arm's of the
            same role, so an action's joint list means the same there): the
            variant is then that built-in robot (:mod:`cgda_gym.world.robot`;
            ``other-arm`` is both).
    """

    name: str
    description: str
    obstacles: tuple[Obstacle, ...] = ()
    arm_offset: tuple[tuple[str, float], ...] = ()
    extra_joints: tuple[str, ...] = ()
    scene: str = "scene.xml"

    @property
    def fingerprint(self) -> str:
        """The sha256 of the world this variant makes (its obstacles, start
        offsets, extra joints and model file name; not its name or
        description): what a run records, so that a resumed run refuses a
        world changed under it."""
        import hashlib

        world = (self.obstacles, self.arm_offset, self.extra_joints, self.scene)
        return hashlib.sha256(repr(world).encode("utf-8")).hexdigest()

    def joints_of(self, joints: tuple[str, ...]) -> tuple[str, ...]:
        """An action's ``joints`` in their order, then the extra ones it does
        not drive already (so the genome's first columns keep their meaning)."""
        return tuple(joints) + tuple(j for j in self.extra_joints if j not in joints)


#: The nominal scene's WAX and MOVE swing the elbow out to the robot's right,
#: to about (0.05, -0.475, 1.07) m, and the forearm with it, while the
#: object's path stays at x = 0.42 m. The box stands there, 30 cm long in x
#: so that it holds the forearm as well as the elbow, its inner face 5 cm
#: from the elbow at the start and 17 cm from the object's path (its corners
#: 9.5 cm). With the shoulder's yaw as a fourth joint the arm gets round it
#: while the hand keeps the path (the searches slide along it). Replayed
#: (inverse kinematics of the demonstrated motion), the arm runs into it:
#: MOVE's D 5.2 times the person's and WAX's 3.3, against 0.63 and 0.89 in
#: the nominal scene. cgda-gym 0.6 to 0.8's box, (0.06, -0.45, 1.05) of
#: half-size (0.09, 0.08, 0.09), held the elbow alone: WAX's forearm swung
#: past it and replay's D was only 1.7 times the person's. PAINT's replayed
#: arm, which starts from another pose, runs into this box too.
BLOCK = Obstacle("block", (0.12, -0.43, 1.05), (0.15, 0.08, 0.09))

VARIANTS: dict[str, Variant] = {v.name: v for v in (
    Variant("nominal", "the scene as the demonstrations saw it"),
    Variant("blocked", "a box where the elbow and forearm swing out in WAX and MOVE, 17 cm from "
            "the object's path; every action also drives the shoulder's yaw (WAX and MOVE: 4 "
            "joints), so that the elbow can pass it", obstacles=(BLOCK,), extra_joints=("shoulder_yaw",)),
    Variant("shifted-start", "the arm starts from another pose (shoulder pitch +0.12 rad, elbow "
            "-0.15 rad), the held object with it, about 4 cm from the nominal start",
            arm_offset=(("elbow_pitch", -0.15), ("shoulder_pitch", 0.12))),
    Variant("other-arm", "another robot: a seven-joint arm on a column (upper arm 0.27 m, forearm "
            "0.33 m, a spherical wrist; TEO's: 0.30 and 0.28 m, six joints), holding the object in "
            "the same hand at the same start; actions that start from a pose of TEO's arm (PAINT) "
            "cannot run here", scene="scene_other_arm.xml"),
)}


def get_variant(variant: str | Variant | None) -> Variant:
    """The variant of that name (None: ``nominal``); ValueError naming the known ones."""
    if variant is None:
        return VARIANTS["nominal"]
    if isinstance(variant, Variant):
        return variant
    if not isinstance(variant, str) or variant not in VARIANTS:
        raise UserError(f"variant must be one of {', '.join(VARIANTS)}, got {variant!r} "
                        "(cgda variants lists them)")
    return VARIANTS[variant]


def build(spec: mujoco.MjSpec, variant: Variant) -> None:
    """Add ``variant``'s obstacles to a scene's ``MjSpec`` (before compiling),
    each with a contact sensor that counts the contacts touching it (MuJoCo's
    ``contact`` sensor, ``data="found"``: what the compiled waypoint reads)."""
    for box in variant.obstacles:
        body = spec.worldbody.add_body(name=f"obstacle_{box.name}", pos=list(box.position))
        body.add_geom(name=f"obstacle_{box.name}", type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=list(box.half_size), rgba=[0.75, 0.2, 0.15, 1.0])
        touch = spec.add_sensor()
        touch.name = f"obstacle_{box.name}_touch"
        touch.type = mujoco.mjtSensor.mjSENS_CONTACT
        touch.objtype = mujoco.mjtObj.mjOBJ_GEOM
        touch.objname = f"obstacle_{box.name}"
        touch.intprm[0] = 1 << int(mujoco.mjtConDataField.mjCONDATA_FOUND)   # data="found"
        touch.intprm[2] = 1                                                   # num="1"


def arm_offset(variant: Variant) -> Mapping[str, float]:
    """The variant's start-pose offsets by joint."""
    return dict(variant.arm_offset)


def obstacle_geoms(model: mujoco.MjModel, variant: Variant) -> np.ndarray:
    """The geom ids of ``variant``'s obstacles in ``model``."""
    return np.array([model.geom(f"obstacle_{box.name}").id for box in variant.obstacles], dtype=int)


def obstacle_touch_sensors(model: mujoco.MjModel, variant: Variant) -> np.ndarray:
    """Where in ``sensordata`` each of ``variant``'s obstacles counts the
    contacts touching it (after a step: those of ``data.contact``)."""
    return np.array([model.sensor_adr[model.sensor(f"obstacle_{box.name}_touch").id]
                     for box in variant.obstacles], dtype=np.int64)
