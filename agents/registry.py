"""Agents by name: built-ins, and third-party plugins through the entry-point
group ``cgda_gym.agents``. Each entry point names a factory
``(problem: agents.Problem, **options) -> agent``, normally the agent class
itself, which declares the capabilities as class attributes
(``needs_budget``, ``checkpointable``; subclass :class:`agents.Agent` for the
defaults)::

    [project.entry-points."cgda_gym.agents"]
    my-es = "my_package.es:MyES"
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import import_module
from importlib.metadata import entry_points

from .base import Problem

__all__ = ["make", "register", "names", "factory", "ENTRY_POINT_GROUP"]

ENTRY_POINT_GROUP = "cgda_gym.agents"
#: what a factory declares as attributes, readable before it makes an agent
CAPABILITIES = ("needs_budget", "checkpointable")
#: name -> "module:attribute" (imported on first use) or a factory.
_REGISTRY: dict[str, str | Callable] = {
    "ga": "agents.ga:TournamentGA",
    "cmaes": "agents.cmaes:CMAES",
    "random": "agents.random_search:RandomSearch",
    "ppo": "agents.rl:PPOAgent",
    "sac": "agents.rl:SACAgent",
}


def register(name: str, factory: str | Callable) -> None:
    """Add an agent: a factory ``(problem, **options) -> agent`` declaring the
    capabilities as attributes (an agent class), or its ``"module:attribute"`` path."""
    if name in names():
        raise ValueError(f"an agent named {name!r} is registered already; taken: {', '.join(names())}")
    _REGISTRY[name] = factory


def _plugins() -> dict[str, str]:
    return {ep.name: ep.value for ep in entry_points(group=ENTRY_POINT_GROUP)}


def names() -> list[str]:
    """Every agent's name: built-ins first, then plugins."""
    return list(_REGISTRY) + [n for n in _plugins() if n not in _REGISTRY]


def factory(name: str) -> Callable:
    """The factory of agent ``name`` (for a built-in, its class: its capabilities
    can be read before making one)."""
    spec = _REGISTRY.get(name) or _plugins().get(name)
    if spec is None:
        raise KeyError(f"no agent named {name!r}; available: {', '.join(names())}")
    if callable(spec):
        made = spec
    else:
        module, _, attribute = spec.partition(":")
        made = getattr(import_module(module), attribute)
    missing = [c for c in CAPABILITIES if not hasattr(made, c)]
    if missing:
        raise TypeError(f"agent {name!r}: its factory {made!r} does not declare {', '.join(missing)}; "
                        "subclass agents.Agent or set them as class attributes")
    return made


def make(name: str, problem: Problem, **options):
    """A new agent ``name`` for ``problem``, with the agent's keyword ``options``
    (an option of the same meaning as ``problem.batch`` overrides it)."""
    if not isinstance(problem, Problem):
        raise TypeError(f"make({name!r}, problem): problem must be an agents.Problem, "
                        f"got {type(problem).__name__}")
    return factory(name)(problem, **options)
