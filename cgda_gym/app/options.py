"""Command-line options shared by ``cgda execute`` and ``cgda bench``."""

from __future__ import annotations

import json
from collections.abc import Iterable

__all__ = ["key_values", "with_variant"]


def key_values(items: Iterable[str] | None, option: str, error: type[ValueError] = ValueError) -> dict:
    """['n_waypoints=12', 'sigma=0.2'] -> {'n_waypoints': 12, 'sigma': 0.2}: each value
    read as JSON (numbers, true/false, lists, quoted strings), else kept as text;
    ``error`` (naming ``option`` and the item) for an item without ``KEY=``."""
    out = {}
    for item in items or []:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise error(f"{option} {item!r}: expected KEY=VALUE")
        try:
            out[key] = json.loads(text)
        except ValueError:
            out[key] = text
        except RecursionError:
            raise error(f"{option} {key}=...: its value nests lists or tables too deeply") from None
    return out


def with_variant(env: dict, variant: str | None, other: str = "--env",
                 error: type[ValueError] = ValueError) -> dict:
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
