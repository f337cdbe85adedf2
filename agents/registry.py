"""Agents by name: built-ins, and third-party plugins through the entry-point
group ``cgda_gym.agents`` (each entry point names a factory taking
``dimension``, ``seed`` and keyword options)::

    [project.entry-points."cgda_gym.agents"]
    my-es = "my_package.es:MyES"
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from importlib import import_module
from importlib.metadata import entry_points

__all__ = ["make", "register", "names", "ENTRY_POINT_GROUP"]

ENTRY_POINT_GROUP = "cgda_gym.agents"
#: name -> "module:attribute" (imported on first use) or a factory.
_REGISTRY: dict[str, str | Callable] = {
    "ga": "agents.ga:TournamentGA",
    "cmaes": "agents.cmaes:CMAES",
    "random": "agents.random_search:RandomSearch",
    "ppo": "agents.rl:PPOAgent",
    "sac": "agents.rl:SACAgent",
}


def register(name: str, factory: str | Callable) -> None:
    """Add an agent: a factory ``(dimension, seed, **options) -> agent``, or its
    ``"module:attribute"`` path."""
    if name in _REGISTRY:
        raise ValueError(f"an agent named {name!r} is registered already")
    _REGISTRY[name] = factory


def _plugins() -> dict[str, str]:
    return {ep.name: ep.value for ep in entry_points(group=ENTRY_POINT_GROUP)}


def names() -> list[str]:
    """Every agent's name: built-ins first, then plugins."""
    return list(_REGISTRY) + [n for n in _plugins() if n not in _REGISTRY]


def factory(name: str) -> Callable:
    spec = _REGISTRY.get(name) or _plugins().get(name)
    if spec is None:
        raise KeyError(f"no agent named {name!r}; available: {', '.join(names())}")
    if callable(spec):
        return spec
    module, _, attribute = spec.partition(":")
    return getattr(import_module(module), attribute)


def make(name: str, dimension: int, seed: int = 0, *, x0=None, env_kwargs: dict | None = None,
         **options):
    """A new agent ``name`` for genomes of ``dimension`` values.

    ``x0`` (a first guess; for CGDA-v0, ``TrajectoryEvaluator.home_genome``)
    and ``env_kwargs`` (the environment's arguments, for agents that train on
    it) go to the agents whose factory takes them, and are ignored by the others.
    """
    make_agent = factory(name)
    takes = inspect.signature(make_agent).parameters
    for key, value in (("x0", x0), ("env_kwargs", env_kwargs)):
        if value is not None and key in takes:
            options.setdefault(key, value)
    return make_agent(dimension=dimension, seed=seed, **options)
