"""What an action is: one frozen :class:`ActionSpec` and its files (the
records a spec holds, :class:`StartState` and :class:`Demonstration`, are in
:mod:`cgda_gym.task.spec_parts`; the registry of actions by name is
:mod:`cgda_gym.task.registry`).

An action is data (dm_control's task as a record): the environment, the
demonstrator, the runner and recognition read a spec and never ask which
action it is. The built-in four are specs in :mod:`cgda_gym.task.actions`; a
user adds one with :func:`~cgda_gym.task.registry.register_action`, from a small file
(``ActionSpec.load("mine.toml")``, ``cgda execute --action mine.toml``), or from
an installed package through the entry-point group ``cgda_gym.actions``::

    [project.entry-points."cgda_gym.actions"]
    pour = "my_package.actions:POUR"      # an ActionSpec

A spec file (TOML or JSON) names its reference generalization (and optionally
the held-out human repetition) by a path relative to the file::

    format_version = 1
    name = "pour"
    reference = "pour-reference.npz"      # a saved Generalization
    held_out = "pour-held-out.npz"        # optional: the human yardstick
    features = ["x", "y", "z", "angle"]
    joints = ["shoulder_pitch", "shoulder_roll", "elbow_pitch", "wrist_yaw"]
    tracked_body = "object"
    [start]
    grasped = true                        # or false, with object_position, fixed, arm

This module imports no simulator: specs resolve, load and score anywhere.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from functools import cached_property
from pathlib import Path

from .. import limits
from ..core.feature_space import check_features, check_metres
from ..core.generalization import Generalization
from ..core.toml_writer import toml_text
from ..core.trajectory import FeatureTrajectory
from ..errors import UserError
from ..validation import (check_bool, check_format_version, check_names, check_path_within,
                          check_regular_file, check_unknown_keys, parse_document, read_text)
from ..writes import check_name_length, check_writable_file, write_whole
from .spec_parts import Demonstration, StartState

__all__ = ["ActionSpec", "StartState", "Demonstration", "ENTRY_POINT_GROUP", "SPEC_FORMAT_VERSION",
           "DEFAULT_JOINTS", "NAME"]

ENTRY_POINT_GROUP = "cgda_gym.actions"
SPEC_FORMAT_VERSION = 1
#: The joints a spec made from a bare generalization drives: the shoulder and
#: elbow, which move the hand through space.
DEFAULT_JOINTS = ("shoulder_pitch", "shoulder_roll", "elbow_pitch")
NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]*$")


def source_of(given) -> str:
    """`` (FILE)`` for data given as a file's path, else nothing: where an error points."""
    return f" ({os.fspath(given)})" if isinstance(given, (str, os.PathLike)) else ""


def _as_tuple(value, name: str, where: str) -> tuple[str, ...]:
    return check_names(value, f"{where}: {name}")


@dataclass(frozen=True)
class ActionSpec:
    """Everything an action is.

    Attributes:
        name: how it is asked for (letters, digits, ``-`` and ``_``).
        reference: its generalized trajectory: a :class:`Generalization` or
            the path of a saved one (loaded on first use).
        features: the features compared and observed by default.
        joints: the arm joints driven by default.
        tracked_body: the body whose features the camera tracks.
        start: how episodes and demonstrations start (:class:`StartState`).
        held_out: the held-out human repetition (a :class:`FeatureTrajectory`
            or its path): the yardstick of how close a person comes; None if
            there is none.
        paints: the spray nozzle on the back of the robot's hand paints the
            tracked body's paint tiles where its spray lands.
        path_features: the features whose path shows whether an execution
            looks right (the time and path errors of
            :class:`~cgda_gym.task.judge.Judge` are measured in them); None:
            ``features``.
        in_place: the action keeps the object where it is (ROTATE, PAINT):
            how far its centroid strays is then a measure of the score.
        demonstrator: a scripted :class:`Demonstration`, or None.
        description: one line for listings.
        variant: the scene variant its episodes run in by default (a name of
            :data:`~cgda_gym.world.variants.VARIANTS`; None: the nominal
            scene); ``CGDA-v0``'s ``variant`` wins.
        robot: the robot its episodes run with by default (a built-in name of
            :data:`~cgda_gym.world.robot.ROBOTS` or a robot file's path; in a
            spec file, relative to its folder; None: ``teo``); ``CGDA-v0``'s
            ``robot`` wins.
    """

    name: str
    reference: Generalization | str | os.PathLike
    features: tuple[str, ...]
    joints: tuple[str, ...] = DEFAULT_JOINTS
    tracked_body: str = "object"
    start: StartState = field(default_factory=StartState)
    held_out: FeatureTrajectory | str | os.PathLike | None = None
    paints: bool = False
    path_features: tuple[str, ...] | None = None
    in_place: bool = False
    demonstrator: Demonstration | None = field(default=None, compare=False)
    description: str = ""
    variant: str | None = None
    robot: str | os.PathLike | None = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not NAME.match(self.name):
            raise UserError(f"ActionSpec.name must be letters, digits, '-' or '_' (starting with a "
                            f"letter or digit), got {self.name!r}")
        where = f"action {self.name!r}"
        object.__setattr__(self, "features", check_features(self.features, where))
        if self.path_features is not None:
            path = check_features(self.path_features, f"{where}, path_features")
            if set(path) - set(self.features):
                raise UserError(f"{where}: path_features {list(path)} must be among its features "
                                f"{list(self.features)}")
            object.__setattr__(self, "path_features", path)
        joints = _as_tuple(self.joints, "joints", where)
        if not joints or len(set(joints)) != len(joints) or not all(isinstance(j, str) for j in joints):
            raise UserError(f"{where}: joints must be distinct joint names, got {list(joints)}")
        object.__setattr__(self, "joints", joints)
        if not isinstance(self.reference, (Generalization, str, os.PathLike)):
            raise TypeError(f"{where}: reference must be a Generalization or the path of one, "
                            f"got {type(self.reference).__name__}")
        for flag in ("paints", "in_place"):
            object.__setattr__(self, flag, check_bool(getattr(self, flag), f"{where}: {flag}"))
        if not isinstance(self.start, StartState):
            raise TypeError(f"{where}: start must be a StartState, got {self.start!r}")
        if not isinstance(self.tracked_body, str) or not self.tracked_body or self.tracked_body == "world":
            raise UserError(f"{where}: tracked_body must name a body of the scene that the camera "
                            f"tracks (such as 'object'; not the fixed 'world'), got {self.tracked_body!r}")
        if not isinstance(self.description, str):
            raise UserError(f"{where}: description must be text, got {self.description!r}")
        if self.variant is not None:
            from ..world.variants import get_variant
            try:
                get_variant(self.variant)
            except ValueError as err:
                raise UserError(f"{where}: {err}") from None
        if self.robot is not None:
            from ..world.robot import get_robot
            try:
                get_robot(self.robot)
            except ValueError as err:
                raise UserError(f"{where}: {err}") from None

    # ------------------------------------------------------------ contents
    @cached_property
    def generalization(self) -> Generalization:
        """The reference generalization (loaded from its path once)."""
        ref = self.reference if isinstance(self.reference, Generalization) \
            else Generalization.load(self.reference)
        missing = [f for f in self.features if f not in ref.names]
        if missing:
            raise UserError(f"action {self.name!r}: its reference has no {missing} "
                            f"(it has {list(ref.names)})")
        check_metres(ref.points, ref.names, f"action {self.name!r}: its reference{source_of(self.reference)}")
        return ref

    @cached_property
    def human(self) -> FeatureTrajectory | None:
        """The held-out human repetition, or None."""
        human = self.held_out
        if human is not None and not isinstance(human, FeatureTrajectory):
            human = FeatureTrajectory.load(human)
        if human is not None:
            check_metres(human.values, human.names,
                         f"action {self.name!r}: its held-out repetition{source_of(self.held_out)}")
        return human

    @property
    def gym_id(self) -> str:
        """The Gymnasium id registered for it: ``CGDA-<Name>-v0``."""
        return "CGDA-" + "-".join(p.capitalize() for p in re.split(r"[-_]", self.name) if p) + "-v0"

    def judge(self, tau, features=None, objective: str = "paper"):
        """The :class:`~cgda_gym.task.judge.Judge` of this action's episodes
        whose frames are at the normalized times ``tau``, in ``features``
        (default: the spec's): the reference and the yardstick sampled there,
        the objective, the score."""
        from .judge import Judge

        return Judge.for_action(self, list(features or self.features), tau, objective)

    def portable(self) -> ActionSpec:
        """A copy that carries its data instead of paths and no demonstrator:
        what worker processes (and other machines) receive, since they may
        see neither this process's registry nor its files."""
        return replace(self, reference=self.generalization, held_out=self.human, demonstrator=None)

    def with_options(self, **changes) -> ActionSpec:
        """A copy with some fields changed (a frozen spec is never edited)."""
        return replace(self, **changes)

    # ------------------------------------------------------------ files
    @classmethod
    def load(cls, path: str | os.PathLike, *, confined: bool = True) -> ActionSpec:
        """A spec from its TOML or JSON file; the paths inside it are relative
        to the file's folder and, unless ``confined=False``, must stay in it
        (or below): a spec travels (a download, a colleague's folder, an
        entry point), so it reaches no file its user did not put beside it.
        The files it names must exist."""
        path = Path(path)
        if path.suffix not in (".toml", ".json"):
            raise UserError(f"{path}: an action spec file ends in .toml or .json")
        check_regular_file(path, "action spec file", missing=FileNotFoundError)
        if path.stat().st_size > limits.MAX_SPEC_FILE_BYTES:
            raise UserError(f"{path}: {path.stat().st_size:,} bytes, more than the "
                            f"{limits.MAX_SPEC_FILE_BYTES:,} of a spec file "
                            "(cgda_gym.limits.MAX_SPEC_FILE_BYTES)")
        text = read_text(path, what="action spec file")
        raw = parse_document(text, str(path), path.suffix[1:].upper())
        return cls._from_mapping(raw, path, confined)

    @classmethod
    def _from_mapping(cls, raw: Mapping, path: Path, confined: bool = True) -> ActionSpec:
        if not isinstance(raw, Mapping):
            raise UserError(f"{path}: expected a table of fields")
        check_format_version(raw.get("format_version"), str(path), (SPEC_FORMAT_VERSION,))
        allowed = {f.name for f in fields(cls)} - {"demonstrator"} | {"format_version"}
        check_unknown_keys(raw, allowed, str(path), what="fields")
        for key in ("name", "reference", "features"):
            if key not in raw:
                raise UserError(f"{path}: the field {key!r} is missing")
        kwargs = {k: v for k, v in raw.items() if k != "format_version"}
        named = {}
        from ..world.robot import ROBOTS

        for key in ("reference", "held_out", "robot"):
            if key == "robot" and isinstance(kwargs.get(key), str) and kwargs[key] in ROBOTS:
                continue
            if kwargs.get(key) is not None:
                if not isinstance(kwargs[key], str) or not kwargs[key]:
                    raise UserError(f"{path}: {key} must be a path (a string)")
                if confined:
                    target = check_path_within(kwargs[key], path.parent, f"{path}: {key}")
                else:
                    target = path.parent / kwargs[key]
                named[key] = (kwargs[key], target)
                kwargs[key] = str(target)
        if "start" in kwargs:
            start = kwargs["start"]
            if not isinstance(start, Mapping) or set(start) - {"grasped", "object_position", "fixed", "arm"}:
                raise UserError(f"{path}: start takes grasped, object_position, fixed and arm, "
                                f"got {start!r}")
            try:
                kwargs["start"] = StartState(**start)
            except (TypeError, ValueError) as err:
                raise UserError(f"{path}: {err}") from None
        try:
            spec = cls(**kwargs)
        except (TypeError, ValueError) as err:
            raise UserError(f"{path}: {err}") from None
        for key, (given, target) in named.items():
            if not target.exists():
                raise FileNotFoundError(f"{path}: {key} {given!r}: no such file (looked for "
                                        f"{target}); paths in a spec are relative to its folder")
            check_regular_file(target, "file", f"{path}: {key} {given!r}")
        return spec

    def save(self, path: str | os.PathLike, *, overwrite: bool = False) -> Path:
        """Write the spec as TOML or JSON (by the suffix) and, beside it, its
        reference (and held-out repetition) as ``NAME-reference.npz`` and
        ``NAME-held-out.npz`` when they are objects rather than paths (or
        files outside the folder, copied in). A file of those names that is
        there already with other content is not the user's to lose: a
        UserError unless ``overwrite``, and nothing is written. Returns the
        path."""
        path = Path(path)
        if path.suffix not in (".toml", ".json"):
            raise UserError(f"{path}: an action spec file ends in .toml or .json")
        for key in ("reference", "held_out"):
            value = getattr(self, key)
            if isinstance(value, (str, os.PathLike)) and not Path(value).is_file():
                raise FileNotFoundError(f"action {self.name!r}: its {key} {os.fspath(value)!r} is "
                                        "no file; a spec file can name only files that exist")
        check_writable_file(path, "spec file")
        check_name_length(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        folder = path.parent.resolve()
        raw = {"format_version": SPEC_FORMAT_VERSION, "name": self.name}
        beside = {}   # target -> the file that becomes it (a copy, or a fresh save), once every one is checked
        try:
            for key, value, suffix in (("reference", self.reference, "reference"),
                                       ("held_out", self.held_out, "held-out")):
                if value is None:
                    continue
                if isinstance(value, (str, os.PathLike)):
                    source = Path(value).resolve()
                    if folder not in source.parents:  # a spec reaches only its folder: copy it there
                        target = _beside(folder / f"{self.name}-{suffix}{source.suffix}")
                        if target != source:
                            beside[target] = source
                        source = target
                    raw[key] = source.relative_to(folder).as_posix()
                else:
                    target = _beside(folder / f"{self.name}-{suffix}.npz")
                    beside[target] = folder / f".{self.name}-{suffix}.writing.npz"   # known before it is made
                    try:
                        value.save(beside[target])
                    except OSError as err:   # a full disk: the file the user would see
                        raise OSError(str(err).replace(os.fspath(beside[target]), os.fspath(target))) from None
                    raw[key] = target.name
            if not overwrite:
                taken = [t.name for t, made in beside.items()
                         if t.exists() and t.read_bytes() != made.read_bytes()]
                if taken:
                    raise UserError(f"{path}: saving it would replace {', '.join(taken)} beside it, "
                                    "already there with other data: give overwrite=True, or save it "
                                    "elsewhere")
            for target, made in beside.items():
                if made.name.endswith(".writing.npz"):
                    os.replace(made, target)
                else:
                    shutil.copyfile(made, target)
        finally:   # a fresh save not moved into place (refused, or failed) is removed
            for made in beside.values():
                if made.name.endswith(".writing.npz"):
                    made.unlink(missing_ok=True)
        if self.path_features is not None:
            raw["path_features"] = list(self.path_features)
        if self.variant is not None:
            raw["variant"] = self.variant
        if self.robot is not None:
            raw["robot"] = _robot_entry(self.robot, folder)
        raw.update(features=list(self.features), joints=list(self.joints),
                   tracked_body=self.tracked_body, paints=self.paints, in_place=self.in_place,
                   description=self.description)
        start = {"grasped": self.start.grasped, "fixed": self.start.fixed}
        if self.start.object_position is not None:
            start["object_position"] = list(self.start.object_position)
        if self.start.arm:
            start["arm"] = dict(self.start.arm)
        raw["start"] = start
        text = json.dumps(raw, indent=2) + "\n" if path.suffix == ".json" else toml_text(raw)
        return write_whole(path, lambda file: file.write_text(text, encoding="utf-8"), "spec file")

    @classmethod
    def from_generalization(cls, path: str | os.PathLike) -> ActionSpec:
        """An anonymous spec for a bare saved generalization: named after the
        file, comparing every camera feature the generalization has, driving
        :data:`DEFAULT_JOINTS` (and ``wrist_yaw``, which turns the object in
        the camera's view, when the features include the angle); its yardstick
        is the demonstrations' spread when the file records it."""
        from ..core.feature_space import FEATURES

        gen = Generalization.load(path)
        features = [f for f in gen.names if f in FEATURES]
        if not features:
            raise UserError(f"{path}: the generalization has none of the camera's features "
                            f"{FEATURES} (it has {list(gen.names)})")
        stem = re.sub(r"[^A-Za-z0-9_-]", "_", Path(path).stem) or "action"
        if not stem[0].isalnum():
            stem = "a" + stem
        joints = DEFAULT_JOINTS + (("wrist_yaw",) if "angle" in features else ())
        return cls(name=stem, reference=gen, features=tuple(features), joints=joints)

    def demo_stream(self) -> int:
        """The stream that keeps this action's demonstrations apart from others'."""
        if self.demonstrator is not None and self.demonstrator.stream is not None:
            return self.demonstrator.stream
        return zlib.crc32(self.name.encode())


def _beside(target: Path) -> Path:
    """``target``, a file a spec's save writes beside it, unless something
    other than a regular file is there (reading it to compare, or writing
    it, could block forever) or its name is too long to write."""
    check_writable_file(target)
    check_name_length(target)
    return target


def _robot_entry(robot, folder: Path) -> str:
    """How a spec file in ``folder`` names ``robot``: a built-in's name, its
    robot file relative to the folder, or (a robot file elsewhere: a spec
    reaches only its folder) a copy written there that names its model by
    its absolute path (:meth:`~cgda_gym.world.robot.Robot.save`)."""
    from ..world.robot import get_robot

    found = get_robot(robot)
    if not found.composed:
        return found.name
    source = found.source.resolve() if found.source is not None else None
    if source is not None and folder in source.parents:
        return source.relative_to(folder).as_posix()
    copy = folder / f"{found.name}-robot.toml"
    if copy.exists() and get_robot(copy).fingerprint != found.fingerprint:
        raise UserError(f"{copy}: a robot file of another robot {found.name!r} is there already; the "
                        f"spec would carry its copy of {found.where} under that name: save the spec "
                        "in another folder")
    return found.save(copy).name
