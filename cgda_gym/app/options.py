"""Command-line options shared by ``cgda execute`` and ``cgda bench``."""

from __future__ import annotations

import json
import os
from collections.abc import Iterable

from ..errors import UserError

__all__ = ["key_values", "with_variant", "with_robot"]


def key_values(items: Iterable[str] | None, option: str, error: type[ValueError] = UserError) -> dict:
    """['n_waypoints=12', 'sigma=0.2'] -> {'n_waypoints': 12, 'sigma': 0.2}: each value
    read as JSON (numbers, true/false, lists, quoted strings), else kept as text;
    ``error`` (naming ``option`` and the item) for an item without ``KEY=``."""
    out = {}
    for item in items or []:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise error(f"{option} {item!r}: expected KEY=VALUE")
        if key in out:
            raise error(f"{option} {key} is given twice; give each KEY once")
        try:
            out[key] = json.loads(text)
        except ValueError:
            out[key] = text
        except RecursionError:
            raise error(f"{option} {key}=...: its value nests lists or tables too deeply") from None
    return out


#: CGDA-v0's options that take a list, and an example of one given to --env.
_LIST_OPTIONS = {"features": '\'["x","y","z"]\'', "joints": '\'["shoulder_pitch","elbow_pitch"]\'',
                 "camera_resolution": "[160,120]", "render_resolution": "[640,480]"}


def env_options(items: Iterable[str] | None, option: str = "--env",
                error: type[ValueError] = UserError) -> dict:
    """:func:`key_values` of CGDA-v0's options; ``error`` for a list option
    given as plain text (``features=x,y,z``, ``camera_resolution=160x120``),
    saying how a list is written."""
    env = key_values(items, option, error)
    for key, example in _LIST_OPTIONS.items():
        if isinstance(env.get(key), str):
            raise error(f"{option} {key}={env[key]}: {key} takes a list, written as JSON: "
                        f"{option} {key}={example}")
    return env


def with_variant(env: dict, variant: str | None, other: str = "--env",
                 error: type[ValueError] = UserError) -> dict:
    """``env`` (CGDA-v0 options) with ``--variant``'s scene, the same as
    ``variant=NAME`` among them; the nominal scene is no variant at all, so
    that a run naming it is the run that names none. ``error`` when the
    name is unknown, or when ``env`` (given by ``other``) names another."""
    if variant is None:
        return env
    if env.get("variant", variant) != variant:
        raise error(f"--variant {variant} and {other} variant={env['variant']} disagree; give one")
    from ..world.variants import get_variant

    try:
        name = get_variant(variant).name
    except ValueError as err:
        raise error(f"--variant: {err}") from None
    if name == "nominal":
        return {k: v for k, v in env.items() if k != "variant"}
    return {**env, "variant": name}


def with_robot(env: dict, robot: str | None, other: str = "--env",
               error: type[ValueError] = UserError) -> dict:
    """``env`` with ``--robot``'s robot, the same as ``robot=...`` among
    them: a built-in name (kept even for ``teo``, the default: it overrides
    a spec that names another robot), or a robot file, checked and recorded
    by its absolute path (so that the run folder resumes from anywhere). ``error`` when the robot cannot be read,
    or when ``env`` (given by ``other``) names another."""
    from ..world.robot import ROBOTS, get_robot

    def resolved(value, option):
        if not isinstance(value, str):
            raise error(f"{option}: a robot's name or a robot file's path, got {value!r}")
        try:
            found = get_robot(value)
        except ValueError as err:
            raise error(f"{option}: {err}") from None
        return value if value in ROBOTS else os.fspath(found.source.resolve())

    if robot is None:
        if env.get("robot") is None:
            return env
        return {**env, "robot": resolved(env["robot"], f"{other} robot")}
    chosen = resolved(robot, "--robot")
    if "robot" in env and resolved(env["robot"], f"{other} robot") != chosen:
        raise error(f"--robot {robot} and {other} robot={env['robot']} disagree; give one")
    # named, even the default teo: a spec's own robot gives way to it
    return {**env, "robot": chosen}
