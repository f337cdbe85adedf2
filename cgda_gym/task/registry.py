"""The actions of this process, by name: the built-in four
(:mod:`cgda_gym.task.actions`), those registered with :func:`register_action`,
and those of installed packages through the entry-point group
``cgda_gym.actions`` (loaded on first use). :func:`get_action` also takes a
spec file or a saved generalization's path.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from importlib.metadata import entry_points
from pathlib import Path

from .. import register_env
from ..core.generalization import Generalization
from ..errors import UserError
from ..validation import check_bool, check_regular_file
from .actions import BUILTIN
from .spec import ENTRY_POINT_GROUP, NAME, ActionSpec

__all__ = ["register_action", "get_action", "action_names", "action_references"]

_ACTIONS: dict[str, ActionSpec] = {}


def register_action(spec: ActionSpec, *, gym: bool = True) -> ActionSpec:
    """Add ``spec`` to this process's actions (and, with ``gym``, register the
    Gymnasium id :attr:`ActionSpec.gym_id` for it). Registering the same spec
    again is a no-op; another spec under a taken name, or (with ``gym``)
    whose id another action has, is an error, and nothing is registered."""
    if not isinstance(spec, ActionSpec):
        raise TypeError(f"register_action takes an ActionSpec, got {type(spec).__name__}")
    gym = check_bool(gym, "register_action: gym")
    known = _ACTIONS.get(spec.name)
    if known is not None and known != spec:
        raise UserError(f"an action named {spec.name!r} is registered already")
    if gym:
        _check_gym_id(spec)
    _ACTIONS[spec.name] = spec
    if gym:
        register_env(spec.gym_id, action=spec)
    return spec


def _check_gym_id(spec: ActionSpec) -> None:
    """UserError unless ``spec``'s Gymnasium id is free or registered for
    ``spec``'s own action (by spec or by name, as ``import cgda_gym`` does the
    built-ins'): 'my-act' and 'my_act', or 'Wax' and 'wax', share an id, which
    would keep making the first."""
    from gymnasium.envs.registration import registry

    taken = registry.get(spec.gym_id)
    if taken is None:
        return
    owner = (taken.kwargs or {}).get("action")
    owner = owner.name if isinstance(owner, ActionSpec) else owner
    if owner != spec.name:
        other = (f"the action {owner!r}" if isinstance(owner, str)
                 else f"another environment ({taken.entry_point})")
        raise UserError(f"action {spec.name!r}: its Gymnasium id {spec.gym_id} is registered already for "
                        f"{other}; name the action so that its id differs (the id capitalizes the "
                        "name's parts between '-' and '_')")


def _plugins() -> dict:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def action_names() -> list[str]:
    """Every action's name: registered ones first, then installed plugins."""
    return list(_ACTIONS) + [n for n in _plugins() if n not in _ACTIONS]


def get_action(action: ActionSpec | str | os.PathLike) -> ActionSpec:
    """The spec for ``action``: a spec itself, a registered or installed name,
    the path of a spec file (``.toml``, ``.json``) or of a bare saved
    generalization (``.npz``: an anonymous spec)."""
    if isinstance(action, ActionSpec):
        return action
    if not isinstance(action, (str, os.PathLike)):
        raise TypeError(f"action must be an ActionSpec, a name or a path, got {action!r}")
    if isinstance(action, str) and action in _ACTIONS:
        return _ACTIONS[action]
    if isinstance(action, str) and NAME.match(action):
        plugin = _plugins().get(action)
        if plugin is not None:
            spec = plugin.load()
            spec = spec() if callable(spec) and not isinstance(spec, ActionSpec) else spec
            if not isinstance(spec, ActionSpec) or spec.name != action:
                raise UserError(f"the entry point {action!r} of {ENTRY_POINT_GROUP} must give an "
                                f"ActionSpec named {action!r}")
            return register_action(spec)
    path = Path(action)
    if path.suffix in (".toml", ".json"):
        return ActionSpec.load(path)
    if path.suffix == ".npz":
        check_regular_file(path, "generalization file", missing=FileNotFoundError)
        return ActionSpec.from_generalization(path)
    raise UserError(f"action must be one of {action_names()}, a spec file (.toml, .json) or "
                    f"the path of a saved Generalization (.npz), got {os.fspath(action)!r}")


def action_references(actions: Iterable[ActionSpec | str | os.PathLike],
                      features=None) -> dict[str, Generalization]:
    """name -> reference generalization of each action (in ``features``, if
    given), for :func:`~cgda_gym.recognize`."""
    out = {}
    for action in actions:
        spec = get_action(action)
        gen = spec.generalization
        out[spec.name] = gen.select(list(features)) if features else gen
    return out


for _builtin in BUILTIN:
    register_action(_builtin)
