"""Agents by name: built-ins, and third-party plugins through the entry-point
group ``cgda_gym.agents``. Each entry point names a factory
``(problem: agents.Problem, **options) -> agent``, normally the agent class
itself, which declares the capabilities as class attributes
(``needs_budget``, ``checkpointable``; subclass :class:`agents.Agent` for the
defaults)::

    [project.entry-points."cgda_gym.agents"]
    my-es = "my_package.es:MyES"

Families of agents are named by a prefix: ``ng:NAME`` is nevergrad's
optimizer NAME (:mod:`agents.nevergrad_agent`), ``optuna:NAME`` Optuna's
sampler NAME (:mod:`agents.optuna_agent`); :func:`names` lists one of each
(``ng:NGOpt``, ``optuna:TPE``) beside the built-ins.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import import_module
from importlib.metadata import entry_points

from cgda_gym import limits
from cgda_gym.errors import UnknownName, UserError
from cgda_gym.validation import check_int

from .base import Problem

__all__ = ["make", "register", "names", "factory", "capabilities", "ENTRY_POINT_GROUP"]

ENTRY_POINT_GROUP = "cgda_gym.agents"
#: what a factory declares as attributes, readable before it makes an agent
CAPABILITIES = ("needs_budget", "checkpointable")
#: what a factory may declare besides (:class:`agents.base.Optimizer`), and
#: what leaving it out means
OPTIONAL_CAPABILITIES = {"max_episodes": None}
#: name -> "module:attribute" (imported on first use) or a factory.
_REGISTRY: dict[str, str | Callable] = {
    "ga": "agents.ga:TournamentGA",
    "cmaes": "agents.cmaes:CMAES",
    "random": "agents.random_search:RandomSearch",
    "replay": "agents.replay:Replay",
    "ppo": "agents.rl:PPOAgent",
    "sac": "agents.rl:SACAgent",
}
#: prefix -> "module:function" making the factory of ``PREFIX + NAME`` (KeyError if NAME is unknown)
FAMILIES = {
    "ng:": "agents.nevergrad_agent:factory_for",
    "optuna:": "agents.optuna_agent:factory_for",
}
#: the member of each family that names() lists (and the conformance suite covers)
REPRESENTATIVES = ("ng:NGOpt", "optuna:TPE")


def register(name: str, factory: str | Callable) -> None:
    """Add an agent: a factory ``(problem, **options) -> agent`` declaring the
    capabilities as attributes (an agent class), or its ``"module:attribute"`` path."""
    if any(name.startswith(prefix) for prefix in FAMILIES):
        raise UserError(f"agent names starting with {', '.join(FAMILIES)} are reserved for their "
                        f"families; got {name!r}")
    if name in names():
        raise UserError(f"an agent named {name!r} is registered already; taken: {', '.join(names())}")
    _REGISTRY[name] = factory


def _plugins() -> dict[str, str]:
    return {ep.name: ep.value for ep in entry_points(group=ENTRY_POINT_GROUP)}


def names() -> list[str]:
    """Every agent's name: built-ins, one representative of each family
    (``ng:NGOpt``, ``optuna:TPE``; the others are any ``ng:NAME`` and
    ``optuna:NAME``), then plugins."""
    known = list(_REGISTRY) + list(REPRESENTATIVES)
    return known + [n for n in _plugins() if n not in known]


def _resolve(spec: str) -> Callable:
    module, _, attribute = spec.partition(":")
    return getattr(import_module(module), attribute)


def factory(name: str) -> Callable:
    """The factory of agent ``name`` (for a built-in, its class: its capabilities
    can be read before making one)."""
    family = next((p for p in FAMILIES if isinstance(name, str) and name.startswith(p)), None)
    spec = None if family else _REGISTRY.get(name) or _plugins().get(name)
    if family is not None:
        if not name[len(family):]:
            example = next(r for r in REPRESENTATIVES if r.startswith(family))
            raise UnknownName(f"agent {name!r} names no member of the {family} family: give one, "
                              f"e.g. {example}")
        made = _resolve(FAMILIES[family])(name[len(family):])
    elif spec is None:
        raise UnknownName(f"no agent named {name!r}; available: {', '.join(names())}, or any "
                          f"{', '.join(p + 'NAME' for p in FAMILIES)}")
    elif callable(spec):
        made = spec
    else:
        made = _resolve(spec)
    missing = [c for c in CAPABILITIES if not hasattr(made, c)]
    if missing:
        raise TypeError(f"agent {name!r}: its factory {made!r} does not declare {', '.join(missing)}; "
                        "subclass agents.Agent or set them as class attributes")
    return made


def capabilities(name: str) -> dict:
    """Every capability agent ``name`` declares (:data:`CAPABILITIES` and
    :data:`OPTIONAL_CAPABILITIES`, the latter's defaults where it declares
    none), read from its factory before making one."""
    made = factory(name)
    return {c: getattr(made, c, default) for c, default in
            {**dict.fromkeys(CAPABILITIES), **OPTIONAL_CAPABILITIES}.items()}


#: options of the same meaning for every agent, bounded before any agent is
#: made (so that no agent allocates a population of 10**8 or plans for 10**20
#: evaluations): option -> (minimum, maximum)
SHARED_OPTIONS = {"population": (1, limits.MAX_POPULATION), "batch": (1, limits.MAX_POPULATION),
                  "budget": (1, limits.MAX_BUDGET)}


def make(name: str, problem: Problem, **options):
    """A new agent ``name`` for ``problem``, with the agent's keyword ``options``
    (an option of the same meaning as ``problem.batch`` overrides it). The
    options of :data:`SHARED_OPTIONS` are checked first, whatever the agent;
    each agent checks the rest of its own."""
    if not isinstance(problem, Problem):
        raise TypeError(f"make({name!r}, problem): problem must be an agents.Problem, "
                        f"got {type(problem).__name__}")
    made = factory(name)
    for key, (low, high) in SHARED_OPTIONS.items():
        if options.get(key) is not None:
            check_int(options[key], f"agent {name!r}: {key}", low, high)
    return made(problem, **options)
