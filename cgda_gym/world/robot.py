"""Robot files: what CGDA needs to know of an arm, in a versioned TOML file.

A robot is either a whole scene of cgda's own (the built-in ``teo``, the
default, and ``other-arm``: ``[model] scene = "scene.xml"``), or an arm
taken from any MJCF file and composed into cgda's world
(:mod:`cgda_gym.world.compose`): the file, the body whose subtree is the
arm, where its base stands, the joints to drive, the body cgda's hand is
mounted on, a home pose to start the inverse kinematics from, and the
actuators. ``gym.make("CGDA-v0", robot=...)``, ``cgda execute --robot`` and
an action spec's ``robot`` take a built-in name or a robot file's path.

A composed robot file::

    format_version = 1
    name = "pusher"                       # its names in the model: "pusher/<name>"
    description = "Gymnasium's Pusher arm"

    [model]
    file = "envs/mujoco/assets/pusher_v5.xml"
    package = "gymnasium"                 # file inside this installed package
    arm = "r_shoulder_pan_link"           # the arm: this body and all below it
    position = [-0.4, -0.3, 1.2]          # where that body stands in the world, metres
    euler = [0, 0, 0]                     # and its orientation, degrees (x, y, z)

    [joints]
    drive = ["r_shoulder_pan_joint", ...] # the genome's columns, in order
    home = [0.0, ...]                     # radians: where the start pose's IK starts

    [hand]                                # cgda's hand (palm, grasp, spray nozzle)
    body = "r_wrist_roll_link"            # is mounted on this body
    position = [0.05, 0, 0]
    euler = [0, -45, -15]

    [actuators]
    make = "position"                     # or "model": the file's own position actuators
    kp = 300                              # a number, or a table by joint
    kv = 30
    gravity_compensation = true           # the arm's bodies carry gravcomp = 1

Every name is the MJCF file's own; in the composed model the arm's names
carry the prefix ``"<name>/"`` (:attr:`Robot.prefix`), so that nothing of
the arm can clash with the world's or the hand's names.
"""

from __future__ import annotations

import hashlib
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from ..core.toml_writer import toml_text
from ..errors import UserError
from ..resources import asset_path
from ..validation import (check_format_version, check_regular_file, check_unknown_keys, parse_document,
                          read_text)

__all__ = ["Robot", "RobotError", "ROBOTS", "ROBOT_FORMAT_VERSION", "get_robot", "load_robot",
           "robot_names"]

ROBOT_FORMAT_VERSION = 1

#: The built-in robots: name -> robot file in ``assets/robots/``.
ROBOTS = {"teo": "robots/teo.toml", "other-arm": "robots/other-arm.toml"}

#: The largest number of joints a robot file may drive (the genome's columns).
MAX_JOINTS = 32

_NAME_CHARACTERS = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-")


class RobotError(UserError):
    """A robot file that cannot be read, or whose robot cannot be composed
    into the world; its message names the file and what to change."""


@dataclass(frozen=True)
class Robot:
    """A robot, as its robot file describes it (see the module's docstring).

    Attributes:
        name: the robot's name (a built-in's, or its file's ``name``).
        source: the robot file read (None for a robot made in code).
        description: one line for ``cgda robots``.
        scene: a whole cgda scene file in ``assets/`` (built-ins), or None.
        model: the MJCF file the arm is taken from (composed robots).
        arm: the body of ``model`` whose subtree is the arm.
        position, euler: where ``arm`` stands in the world: metres, and
            degrees about x, then the turned y, then the turned z (MuJoCo's
            ``euler`` with its default ``eulerseq="xyz"``); the body's own
            ``pos`` and ``quat`` in its file are replaced.
        drive: the joints driven, in the genome's order (the file's names).
        home: their angles to start the start pose's inverse kinematics from.
        hand_body, hand_position, hand_euler: where cgda's hand is mounted.
        actuators: ``"position"`` (made here) or ``"model"`` (the file's own).
        kp, kv: the made actuators' gains, by joint.
        gravity_compensation: whether the arm's bodies carry ``gravcomp = 1``.
    """

    name: str
    source: Path | None = None
    description: str = ""
    scene: str | None = None
    model: Path | None = None
    arm: str = ""
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    euler: tuple[float, float, float] = (0.0, 0.0, 0.0)
    drive: tuple[str, ...] = ()
    home: tuple[float, ...] = ()
    hand_body: str = ""
    hand_position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    hand_euler: tuple[float, float, float] = (0.0, 0.0, 0.0)
    actuators: str = "position"
    kp: tuple[float, ...] = ()
    kv: tuple[float, ...] = ()
    gravity_compensation: bool = True

    @property
    def composed(self) -> bool:
        """Whether the arm is composed into cgda's world (not a scene of its own)."""
        return self.scene is None

    @property
    def teo(self) -> bool:
        """Whether this is the TEO-like arm the demonstrations were made with."""
        return self.scene == "scene.xml"

    @property
    def prefix(self) -> str:
        """What the arm's names carry in a composed model."""
        return f"{self.name}/" if self.composed else ""

    @property
    def joints(self) -> tuple[str, ...]:
        """The driven joints' names in the model (prefixed)."""
        return tuple(self.prefix + j for j in self.drive)

    @property
    def where(self) -> str:
        """How a message names the robot: its file, or its name."""
        return os.fspath(self.source) if self.source is not None else f"robot {self.name!r}"

    @property
    def fingerprint(self) -> str:
        """The sha256 of what makes this robot: its fields (not where its files
        are) and the bytes of its model file (a resumed run refuses a robot
        changed under it; files the model includes are not read)."""
        fields = (self.name, self.scene, self.arm, self.position, self.euler, self.drive, self.home,
                  self.hand_body, self.hand_position, self.hand_euler, self.actuators, self.kp,
                  self.kv, self.gravity_compensation)
        digest = hashlib.sha256(repr(fields).encode("utf-8"))
        model = asset_path(self.scene) if self.scene is not None else self.model
        if model is not None:
            digest.update(model.read_bytes())
        return digest.hexdigest()

    def save(self, path: str | os.PathLike) -> Path:
        """Write this robot as a robot file that stands anywhere: its model
        named by its absolute path (what a spec saved elsewhere, or a run's
        copy of its inputs, carries). Returns the path."""
        if not self.composed:
            raise RobotError(f"{self.where}: a built-in robot is named, not saved ({self.name!r})")
        gains = {key: dict(zip(self.drive, values)) for key, values in (("kp", self.kp), ("kv", self.kv))}
        raw = {"format_version": ROBOT_FORMAT_VERSION, "name": self.name, "description": self.description,
               "model": {"file": os.fspath(self.model), "arm": self.arm, "position": list(self.position),
                         "euler": list(self.euler)},
               "joints": {"drive": list(self.drive), "home": list(self.home)},
               "hand": {"body": self.hand_body, "position": list(self.hand_position),
                        "euler": list(self.hand_euler)},
               "actuators": {"make": self.actuators, "gravity_compensation": self.gravity_compensation,
                             **(gains if self.actuators == "position" else {})}}
        path = Path(path)
        path.write_text(toml_text(raw), encoding="utf-8")
        return path


def robot_names() -> tuple[str, ...]:
    """The built-in robots' names."""
    return tuple(ROBOTS)


#: The scene files of cgda's own robots (a robot file's ``[model] scene``): a scene holds
#: its robot, actuators and ``home`` keyframe.
SCENES = ("scene.xml", "scene_other_arm.xml")


def get_robot(robot: str | os.PathLike | Robot | None) -> Robot:
    """A built-in robot by name (None: ``teo``), a robot file by path, or a
    :class:`Robot` itself; :class:`RobotError` naming the known robots."""
    if robot is None:
        robot = "teo"
    if isinstance(robot, Robot):
        return robot
    if isinstance(robot, str) and robot in ROBOTS:
        return _builtin(robot)
    if isinstance(robot, (str, os.PathLike)) and str(robot).endswith(".toml"):
        return load_robot(robot)
    raise RobotError(f"{robot!r} is neither a built-in robot ({', '.join(ROBOTS)}; cgda robots lists "
                     "them) nor a robot file (.toml)")


@lru_cache(maxsize=None)
def _builtin(name: str) -> Robot:
    return load_robot(asset_path(ROBOTS[name]))


def load_robot(path: str | os.PathLike) -> Robot:
    """The robot of a robot file; :class:`RobotError` naming the file and the
    field that is wrong. The file names no code: it is data alone."""
    path = Path(path)
    where = os.fspath(path)
    raw = parse_document(read_text(path, what="robot file", error=RobotError), where, "TOML",
                         error=RobotError)
    check_format_version(raw.get("format_version"), where, (ROBOT_FORMAT_VERSION,),
                         what="robot files", error=RobotError)
    check_unknown_keys(raw, {"format_version", "name", "description", "model", "joints", "hand",
                             "actuators"}, where, what="tables", error=RobotError)
    name = _string(raw, "name", where)
    if not set(name) <= _NAME_CHARACTERS or len(name) > 64:
        raise RobotError(f"{where}: name must be 1 to 64 letters, digits, '_' or '-', got {name!r}")
    description = raw.get("description", "")
    if not isinstance(description, str):
        raise RobotError(f"{where}: description must be a string")
    model = _table(raw, "model", where)
    if "scene" in model:
        check_unknown_keys(model, {"scene"}, f"{where}: [model]", what="keys", error=RobotError)
        for table in ("joints", "hand", "actuators"):
            if table in raw:
                raise RobotError(f"{where}: a robot with a scene of its own ([model] scene) takes no "
                                 f"[{table}]: its scene file holds its joints, hand and actuators")
        scene = _string(model, "scene", f"{where}: [model]")
        if scene not in SCENES:   # a name, never a path: the file is one of cgda's own
            raise RobotError(f"{where}: [model] scene {scene!r} is not one of cgda's scene files "
                             f"({', '.join(SCENES)}); a robot of your own names its MJCF file as "
                             "[model] file")
        return Robot(name, path, description, scene=scene)

    check_unknown_keys(model, {"file", "package", "arm", "position", "euler"}, f"{where}: [model]",
                       what="keys", error=RobotError)
    mjcf = _model_file(model, path, where)
    arm = _string(model, "arm", f"{where}: [model]")
    position = _vector(model, "position", f"{where}: [model]", 3)
    euler = _vector(model, "euler", f"{where}: [model]", 3, default=(0.0, 0.0, 0.0))

    joints = _table(raw, "joints", where)
    check_unknown_keys(joints, {"drive", "home"}, f"{where}: [joints]", what="keys", error=RobotError)
    drive = joints.get("drive")
    if not isinstance(drive, list) or not drive or not all(isinstance(j, str) and j for j in drive):
        raise RobotError(f"{where}: [joints] drive must be a list of joint names, got {drive!r}")
    if len(set(drive)) != len(drive):
        raise RobotError(f"{where}: [joints] drive names a joint twice: {drive}")
    if len(drive) > MAX_JOINTS:
        raise RobotError(f"{where}: [joints] drive has {len(drive)} joints, more than {MAX_JOINTS}")
    home = _vector(joints, "home", f"{where}: [joints]", len(drive), default=(0.0,) * len(drive),
                   what=f"one finite angle (radians) per joint of drive ({len(drive)})")

    hand = _table(raw, "hand", where)
    check_unknown_keys(hand, {"body", "position", "euler"}, f"{where}: [hand]", what="keys",
                       error=RobotError)
    hand_body = _string(hand, "body", f"{where}: [hand]")
    hand_position = _vector(hand, "position", f"{where}: [hand]", 3, default=(0.0, 0.0, 0.0))
    hand_euler = _vector(hand, "euler", f"{where}: [hand]", 3, default=(0.0, 0.0, 0.0))

    actuators = raw.get("actuators", {})
    if not isinstance(actuators, Mapping):
        raise RobotError(f"{where}: [actuators] must be a table")
    check_unknown_keys(actuators, {"make", "kp", "kv", "gravity_compensation"},
                       f"{where}: [actuators]", what="keys", error=RobotError)
    make = actuators.get("make", "position")
    if make not in ("position", "model"):
        raise RobotError(f"{where}: [actuators] make must be \"position\" (made here, one per "
                         f"driven joint) or \"model\" (the file's own), got {make!r}")
    if make == "model" and ({"kp", "kv"} & set(actuators)):
        raise RobotError(f"{where}: [actuators] kp and kv are for made actuators (make = \"position\"); "
                         "the model's own keep their gains")
    kp = _gains(actuators, "kp", drive, where, 300.0)
    kv = _gains(actuators, "kv", drive, where, 30.0)
    gravity = actuators.get("gravity_compensation", True)
    if not isinstance(gravity, bool):
        raise RobotError(f"{where}: [actuators] gravity_compensation must be true or false")
    return Robot(name, path, description, None, mjcf, arm, position, euler, tuple(drive), home,
                 hand_body, hand_position, hand_euler, make, kp, kv, gravity)


# ------------------------------------------------------------------ fields
def _table(raw: Mapping, key: str, where: str) -> Mapping:
    value = raw.get(key)
    if not isinstance(value, Mapping):
        raise RobotError(f"{where}: the table [{key}] is missing" if value is None
                         else f"{where}: {key} must be a table ([{key}])")
    return value


def _string(table: Mapping, key: str, where: str) -> str:
    value = table.get(key)
    if not isinstance(value, str) or not value:
        raise RobotError(f"{where}: {key} must be a name (a string), got {value!r}" if value is not None
                         else f"{where}: {key} is missing")
    return value


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) \
        and abs(value) <= 1e6


def _vector(table: Mapping, key: str, where: str, n: int, default=None, what: str = "") -> tuple:
    value = table.get(key, default)
    if value is None:
        raise RobotError(f"{where}: {key} is missing")
    if not isinstance(value, (list, tuple)) or len(value) != n or not all(map(_number, value)):
        raise RobotError(f"{where}: {key} must be {what or f'{n} finite numbers'}, got {value!r}")
    return tuple(float(v) for v in value)


def _gains(actuators: Mapping, key: str, drive, where: str, default: float) -> tuple[float, ...]:
    value = actuators.get(key, default)
    if isinstance(value, Mapping):
        check_unknown_keys(value, drive, f"{where}: [actuators.{key}]", what="joints", error=RobotError)
        missing = [j for j in drive if j not in value]
        if missing:
            raise RobotError(f"{where}: [actuators.{key}] gives no gain for {missing}")
        values = [value[j] for j in drive]
    else:
        values = [value] * len(drive)
    if not all(_number(v) and v > 0 for v in values):
        raise RobotError(f"{where}: [actuators] {key} must be a positive number, or a table of one "
                         f"per driven joint, got {value!r}")
    return tuple(float(v) for v in values)


def _model_file(model: Mapping, path: Path, where: str) -> Path:
    """The MJCF file: relative to the robot file, or inside an installed package."""
    file = _string(model, "file", f"{where}: [model]")
    package = model.get("package")
    if package is None:
        target = (path.parent / file).resolve()
    else:
        if not isinstance(package, str) or not package.replace("_", "").isalnum():
            raise RobotError(f"{where}: [model] package must be an installed package's name, "
                             f"got {package!r}")
        import importlib.util

        try:
            found = importlib.util.find_spec(package)
        except (ImportError, ValueError):
            found = None
        if found is None:
            raise RobotError(f"{where}: [model] package {package!r} is not installed")
        if not found.submodule_search_locations:
            raise RobotError(f"{where}: [model] package {package!r} is a module, not a package (a "
                             "folder of files): name the installed package the MJCF file is in")
        root = Path(next(iter(found.submodule_search_locations))).resolve()
        target = (root / file).resolve()
        if root not in target.parents:
            raise RobotError(f"{where}: [model] file {file!r} reaches outside the package {package!r}")
    if target.suffix.lower() != ".xml":
        raise RobotError(f"{where}: [model] file {file!r} is not an MJCF file (.xml)")
    check_regular_file(target, "MJCF file", f"{where}: [model] file {file!r} ({target})", error=RobotError)
    return target
