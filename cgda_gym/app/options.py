"""Command-line options shared by ``cgda execute`` and ``cgda bench``."""

from __future__ import annotations

import json
from collections.abc import Iterable

__all__ = ["key_values"]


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
