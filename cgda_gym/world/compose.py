"""A robot file's arm composed into cgda's world with MuJoCo's ``MjSpec``.

:func:`compose` takes the world (``world.xml``: table, Kinect, the tracked
object, its welds), attaches the arm's subtree of the robot's MJCF file at
its base (its names prefixed ``"<robot>/"``), mounts cgda's hand
(``hand_mount.xml``: palm, grasp, spray nozzle) on the body the file names,
points the world's hand-object contacts and weld at it, makes the actuators
and compiles. :func:`compiled` adds the ``home`` keyframe: the driven
joints' angles that put the grasped object where the demonstrations'
scene starts it (inverse kinematics from the file's ``home`` guess), and
checks the robot before anything runs:

* every driven joint exists in the arm, is a hinge or a slide with a range,
  and has an actuator that holds a position;
* the arm reaches the object's start (to 1 mm and 1 degree);
* nothing of the arm collides at the start;
* the camera sees the object at the start, at least half as much of it as
  with the TEO-like arm.

Each failure is a :class:`~cgda_gym.world.robot.RobotError` naming the
robot file and what to change.
"""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np

from ..resources import asset_path
from .robot import Robot, RobotError

__all__ = ["compose", "compiled", "REACH_TOLERANCE_M", "REACH_TOLERANCE_RAD", "MIN_VISIBLE_SHARE"]

#: How near the start pose's kinematics must bring the held object to the
#: demonstrations' start: metres and radians.
REACH_TOLERANCE_M = 1e-3
REACH_TOLERANCE_RAD = np.radians(1.0)
#: The share of the object's pixels the camera must see at the start, of
#: those it sees with the TEO-like arm (which hides some of it too).
MIN_VISIBLE_SHARE = 0.5
#: Penetration beyond which a contact at the start is a collision, metres.
COLLISION_DEPTH_M = 1e-3

#: What the hand's elements are attached with (MuJoCo warns of an empty
#: prefix), then renamed back: the world's weld and the scene name them so.
_HAND_PREFIX = "cgda_hand/"

#: The physics options a composed scene takes from cgda's own (teo_arm.xml).
_PHYSICS = ("timestep", "integrator", "iterations", "gravity", "cone", "jacobian", "solver",
            "tolerance", "ls_iterations", "impratio")

_HINGE_OR_SLIDE = (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)


def _quat(euler_degrees) -> list[float]:
    quat = np.empty(4)
    mujoco.mju_euler2Quat(quat, np.radians(np.asarray(euler_degrees, dtype=np.float64)), "xyz")
    return quat.tolist()


#: A file an MJCF names (an include, a mesh, a texture, a height field, a skin).
#: MJCF's attributes that name a file: ``file`` and a cube texture's six faces
_FILE_ATTRIBUTE = re.compile(r"""\bfile(?:right|left|up|down|front|back)?\s*=\s*(["'])(.*?)\1""", re.S)
#: How deep includes may nest, and how many files an MJCF may name, before it is refused.
_MAX_INCLUDE_DEPTH, _MAX_NAMED_FILES = 16, 10_000


def _check_named_files(model: Path, where: str) -> None:
    """RobotError unless every file the MJCF (and what it includes) names,
    where it exists, is a regular file: MuJoCo reads them all, and a FIFO or
    a device among them would block it forever. The text is scanned, not
    parsed (no entity is expanded)."""
    from ..validation import check_regular_file

    seen: set[Path] = set()
    todo = [(model, 0)]
    while todo:
        path, depth = todo.pop()
        text = path.read_text(encoding="utf-8", errors="replace")
        folders = {path.parent, model.parent}
        for match in re.finditer(r"""\b(?:meshdir|texturedir|assetdir)\s*=\s*(["'])(.*?)\1""", text):
            folders.add(model.parent / match.group(2))
        for match in _FILE_ATTRIBUTE.finditer(text):
            for folder in folders:
                named = (folder / match.group(2)).resolve()
                if named in seen or not (named.exists() or named.is_symlink()):
                    continue
                seen.add(named)
                check_regular_file(named, "file", f"{where}: [model] file {model.name} names "
                                   f"{match.group(2)!r} ({named})", error=RobotError)
                if named.suffix.lower() == ".xml":
                    if depth >= _MAX_INCLUDE_DEPTH:
                        raise RobotError(f"{where}: [model] file {model.name}: includes nest more "
                                         f"than {_MAX_INCLUDE_DEPTH} deep")
                    todo.append((named, depth + 1))
        if len(seen) > _MAX_NAMED_FILES:
            raise RobotError(f"{where}: [model] file {model.name} names more than "
                             f"{_MAX_NAMED_FILES:,} files")


def _subtree(body: mujoco.MjsBody) -> list[mujoco.MjsBody]:
    """``body`` and every body below it."""
    return [body] + list(body.find_all(mujoco.mjtObj.mjOBJ_BODY))


def compose(robot: Robot) -> mujoco.MjSpec:
    """The world with ``robot``'s arm, hand and actuators, as an ``MjSpec``
    (no keyframe yet; :func:`compiled` adds it); RobotError naming what is
    wrong in the robot file."""
    where = robot.where
    world = mujoco.MjSpec.from_file(str(asset_path("world.xml")))
    _check_named_files(robot.model, where)
    try:
        source = mujoco.MjSpec.from_file(str(robot.model))
    except ValueError as err:
        raise RobotError(f"{where}: [model] file {robot.model}: MuJoCo cannot read it: "
                         f"{_mujoco_message(err)}") from None
    own = mujoco.MjSpec.from_file(str(asset_path("teo_arm.xml"))).option   # cgda's scenes' physics
    for option in _PHYSICS:
        setattr(world.option, option, getattr(own, option))
        setattr(source.option, option, getattr(own, option))   # so that attaching keeps them quietly
    arm = source.body(robot.arm)
    if arm is None or arm is source.worldbody:
        bodies = [b.name for b in source.bodies if b.name and b.name != "world"]
        raise RobotError(f"{where}: [model] arm {robot.arm!r} is no body of {robot.model.name} "
                         f"(its bodies: {', '.join(bodies[:20])}{' ...' if len(bodies) > 20 else ''})")
    bodies = _subtree(arm)
    joints = {j.name: j for b in bodies for j in b.joints if j.name}
    missing = [j for j in robot.drive if j not in joints]
    if missing:
        raise RobotError(f"{where}: [joints] drive names {missing}, which the arm {robot.arm!r} of "
                         f"{robot.model.name} does not have (its joints: {', '.join(joints) or 'none'})")
    for name in robot.drive:
        joint = joints[name]
        if joint.type not in _HINGE_OR_SLIDE:
            raise RobotError(f"{where}: [joints] drive: {name!r} is a {joint.type.name[6:].lower()} "
                             "joint; cgda drives hinges and slides")
        if not joint.range[0] < joint.range[1]:
            raise RobotError(f"{where}: [joints] drive: {name!r} has no range (limited, range lo hi in "
                             "its MJCF): cgda maps the genome into it")
    if robot.actuators == "position":
        unnamed = [b.name or "an unnamed body" for b in bodies for j in b.joints
                   if not j.name and j.type in _HINGE_OR_SLIDE]
        if unnamed:
            raise RobotError(f"{where}: the arm has a joint without a name (in {unnamed[0]}); cgda makes "
                             "a position actuator for every joint of the arm and names it after the "
                             "joint: give each joint a name in the MJCF")
    if robot.hand_body not in [b.name for b in bodies]:
        raise RobotError(f"{where}: [hand] body {robot.hand_body!r} is not in the arm {robot.arm!r} "
                         f"(its bodies: {', '.join(b.name for b in bodies if b.name)})")

    base = world.worldbody.add_frame(pos=list(robot.position), quat=_quat(robot.euler))
    base.attach_body(arm, robot.prefix, "")
    attached = world.body(robot.prefix + robot.arm)
    attached.pos, attached.quat = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]   # the base is the file's
    attached.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT       # (not its euler, xyaxes ...)
    holder = world.body(robot.prefix + robot.hand_body)
    hand = mujoco.MjSpec.from_file(str(asset_path("hand_mount.xml")))
    mount = holder.add_frame(pos=list(robot.hand_position), quat=_quat(robot.hand_euler))
    mounted = mount.attach_body(hand.body("hand"), _HAND_PREFIX, "")
    hand_bodies = _subtree(mounted)
    for element in (*hand_bodies, *(g for b in hand_bodies for g in b.geoms),
                    *(s for b in hand_bodies for s in b.sites)):   # the names world.xml and code use
        element.name = element.name[len(_HAND_PREFIX):]
    # the world's contacts and weld between the hand and the object: the holder and its parent
    # play the TEO arm's wrist and forearm (not the world: the object must still meet the floor)
    parent = holder.parent
    stand_ins = {"wrist": holder.name,
                 "forearm": parent.name if parent is not world.worldbody and parent.name else holder.name}
    for exclude in world.excludes:
        exclude.bodyname1 = stand_ins.get(exclude.bodyname1, exclude.bodyname1)

    arm_bodies = _subtree(attached)   # the hand among them
    for body in arm_bodies:
        body.gravcomp = 1.0 if robot.gravity_compensation else 0.0
    arm_joints = [j for b in arm_bodies for j in b.joints if j.type in _HINGE_OR_SLIDE]
    if robot.actuators == "position":
        for actuator in list(world.actuators):   # the arm's own (world.xml has none)
            world.delete(actuator)
        gains = dict(zip(robot.joints, zip(robot.kp, robot.kv)))
        for joint in arm_joints:   # every arm joint held: the driven ones moved, the others at home
            kp, kv = gains.get(joint.name, (max(robot.kp), max(robot.kv)))
            actuator = world.add_actuator(name=joint.name, target=joint.name,
                                          trntype=mujoco.mjtTrn.mjTRN_JOINT)
            limited = joint.range[0] < joint.range[1]
            # the control range is the joint's, as compiled (in radians, whatever the file's unit)
            actuator.set_to_position(kp=kp, kv=kv, inheritrange=limited)
            if not limited:
                actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
                actuator.ctrlrange = [-np.pi, np.pi]
    else:
        _adopt_actuators(world, robot)
    return world


def _adopt_actuators(world: mujoco.MjSpec, robot: Robot) -> None:
    """The model's own actuators, named like the driven joints they hold; a
    driven joint without a position actuator is an error."""
    by_joint = {}
    for actuator in world.actuators:
        if actuator.trntype == mujoco.mjtTrn.mjTRN_JOINT:
            by_joint.setdefault(actuator.target, []).append(actuator)
    missing = [j[len(robot.prefix):] for j in robot.joints if j not in by_joint]
    if missing:
        raise RobotError(f"{robot.where}: [joints] drive: {', '.join(map(repr, missing))} "
                         f"{'has' if len(missing) == 1 else 'have'} no actuator in {robot.model.name}: "
                         "give each a position actuator there, or make them here ([actuators] make = "
                         "\"position\")")
    for joint in robot.joints:
        found = by_joint[joint]
        short = joint[len(robot.prefix):]
        if len(found) > 1:
            raise RobotError(f"{robot.where}: [joints] drive: {short!r} has {len(found)} actuators "
                             f"in {robot.model.name}; cgda needs one per driven joint")
        actuator = found[0]
        if not _holds_position(actuator.gaintype, actuator.biastype, actuator.gainprm, actuator.biasprm):
            raise RobotError(f"{robot.where}: [joints] drive: the actuator of {short!r} in "
                             f"{robot.model.name} does not hold a position (a motor or a velocity "
                             "servo); cgda's genome is joint targets: make position actuators here "
                             "([actuators] make = \"position\")")
        if not actuator.ctrlrange[0] < actuator.ctrlrange[1]:
            raise RobotError(f"{robot.where}: [joints] drive: the actuator of {short!r} in "
                             f"{robot.model.name} has no control range (ctrlrange lo hi): cgda maps "
                             "the genome into it; give it one, or make the actuators here "
                             "([actuators] make = \"position\")")
        actuator.name = joint


def _holds_position(gaintype, biastype, gainprm, biasprm) -> bool:
    """Whether an actuator is a position servo: force kp (ctrl - q) - kv q'."""
    return gaintype == mujoco.mjtGain.mjGAIN_FIXED and biastype == mujoco.mjtBias.mjBIAS_AFFINE \
        and gainprm[0] > 0 and biasprm[1] == -gainprm[0]


@lru_cache(maxsize=8)
def _start_pose(fingerprint: str, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """(key qpos, key ctrl) of ``robot``'s ``home``, checked (cached by fingerprint)."""
    model = _compile(compose(robot), robot)
    return _home(model, robot)


def _mujoco_message(err: Exception, limit: int = 400) -> str:
    """MuJoCo's message on one line: its first line says only "XML parse
    error 18:", the next ones say what and where."""
    text = "; ".join(line.strip() for line in str(err).strip().splitlines() if line.strip())
    return text if len(text) <= limit else text[:limit] + " ..."


def _compile(spec: mujoco.MjSpec, robot: Robot) -> mujoco.MjModel:
    try:
        return spec.compile()
    except ValueError as err:
        raise RobotError(f"{robot.where}: the composed model does not compile: "
                         f"{_mujoco_message(err)}") from None


def compiled(robot: Robot, spec: mujoco.MjSpec | None = None) -> mujoco.MjModel:
    """``robot`` in the world, compiled with its checked ``home`` keyframe
    (``spec``: a composed spec changed since, e.g. with a variant's obstacles)."""
    qpos, ctrl = _start_pose(robot.fingerprint, robot)
    spec = compose(robot) if spec is None else spec
    spec.add_key(name="home", qpos=qpos.tolist(), ctrl=ctrl.tolist())
    return _compile(spec, robot)


@lru_cache(maxsize=1)
def _demonstrations_start() -> tuple[np.ndarray, np.ndarray, int]:
    """(position, quaternion, object pixels seen) of the object at the TEO scene's home."""
    model = mujoco.MjModel.from_xml_path(str(asset_path("scene.xml")))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    body = model.body("object").id
    pixels = _object_pixels(model, data)
    return data.xpos[body].copy(), data.xquat[body].copy(), pixels


def _object_pixels(model: mujoco.MjModel, data: mujoco.MjData) -> int:
    """The pixels of the object the Kinect sees now (160 x 120, ray cast)."""
    from .camera import DepthCamera
    from .features import body_geoms

    camera = DepthCamera(model, "kinect", 160, 120, "raycast")
    try:
        geoms = body_geoms(model, "object")
        frame = camera.capture(data)
        return int(np.isin(frame.full()[1], geoms).sum())
    finally:
        camera.close()


def _home(model: mujoco.MjModel, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """The checked start pose: qpos and ctrl of ``home``."""
    from .kinematics import frame_in_body, rotation_matrix, solve

    where = robot.where
    position, quat, teo_pixels = _demonstrations_start()
    data = mujoco.MjData(model)
    obj = model.body("object").id
    free = model.jnt_qposadr[model.joint("object_free").id]
    adr = np.array([model.jnt_qposadr[model.joint(j).id] for j in robot.joints])
    low, high = model.jnt_range[[model.joint(j).id for j in robot.joints]].T
    outside = [f"{j[len(robot.prefix):]} = {a:g} (range {lo:.4g} to {hi:.4g})"
               for j, a, lo, hi in zip(robot.joints, robot.home, low, high) if not lo <= a <= hi]
    if outside:
        raise RobotError(f"{where}: [joints] home outside the joints' ranges (radians): {', '.join(outside)}")
    data.qpos[adr] = robot.home
    mujoco.mj_kinematics(model, data)
    grasp = model.equality("grasp").id
    hand = int(model.eq_obj1id[grasp])
    relpose = model.eq_data[grasp, 3:10]   # the object's pose in the hand
    held = frame_in_body(data, hand, data.xpos[hand] + data.xmat[hand].reshape(3, 3) @ relpose[:3],
                         data.xmat[hand].reshape(3, 3) @ rotation_matrix(relpose[3:]))
    found = solve(model, data.qpos.copy(), robot.joints, held, position, rotation=rotation_matrix(quat),
                  iterations=2000)
    if found.position_error > REACH_TOLERANCE_M or found.angle_error > REACH_TOLERANCE_RAD:
        data.qpos[adr] = found.angles
        mujoco.mj_kinematics(model, data)
        got = held.pose(data)[0]
        raise RobotError(
            f"{where}: the arm cannot reach the object's start: the demonstrations start it at "
            f"({', '.join(f'{v:.3f}' for v in position)}) m, and the nearest the driven joints bring "
            f"it from [joints] home is ({', '.join(f'{v:.3f}' for v in got)}) m, "
            f"{found.position_error * 100:.1f} cm and {np.degrees(found.angle_error):.0f} degrees away "
            "(the object held as the hand holds it): move [model] position nearer, or change "
            "[joints] home (the inverse kinematics starts there) or [hand]")
    data.qpos[adr] = found.angles
    data.qpos[free:free + 3] = position
    data.qpos[free + 3:free + 7] = quat
    data.ctrl[:] = 0.0
    for a in range(model.nu):   # every position servo holds its joint where the start has it
        if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT and _holds_position(
                model.actuator_gaintype[a], model.actuator_biastype[a], model.actuator_gainprm[a],
                model.actuator_biasprm[a]):
            data.ctrl[a] = data.qpos[model.jnt_qposadr[model.actuator_trnid[a, 0]]]
    mujoco.mj_forward(model, data)
    _check_collisions(model, data, robot)
    pixels = _object_pixels(model, data)
    if pixels < MIN_VISIBLE_SHARE * teo_pixels:
        raise RobotError(
            f"{where}: at the start the camera sees {pixels} pixels of the object, "
            f"{pixels / max(teo_pixels, 1):.0%} of the {teo_pixels} it sees with the TEO-like arm "
            f"(at least {MIN_VISIBLE_SHARE:.0%} needed): the arm or the hand is between the camera "
            "and the object (the camera looks from +x, the far side of the table); change [hand] "
            "so that the hand holds the object from behind, or [model] position")
    return data.qpos.copy(), data.ctrl.copy()


def _check_collisions(model: mujoco.MjModel, data: mujoco.MjData, robot: Robot) -> None:
    """RobotError naming the first contact of the arm deeper than COLLISION_DEPTH_M at the start."""
    root = model.body(robot.prefix + robot.arm).id
    arm_bodies = {b for b in range(model.nbody) if model.body_rootid[b] == root}   # the hand among them

    def arm(body: int) -> bool:
        return int(body) in arm_bodies

    for contact in data.contact[:data.ncon]:
        b1, b2 = model.geom_bodyid[contact.geom1], model.geom_bodyid[contact.geom2]
        if contact.dist < -COLLISION_DEPTH_M and (arm(b1) or arm(b2)):
            names = [model.geom(g).name or f"a geom of body {model.body(model.geom_bodyid[g]).name!r}"
                     for g in (contact.geom1, contact.geom2)]
            raise RobotError(
                f"{robot.where}: at the start {names[0]} and {names[1]} collide "
                f"({-contact.dist * 1000:.0f} mm deep): move [model] position, or change [joints] "
                "home or [hand] so that the arm starts clear")
