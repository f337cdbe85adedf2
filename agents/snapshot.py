"""An agent's state as data: nested JSON values and NumPy arrays in one ``.npz``.

Most agents are checkpointed by their log alone (:mod:`agents.checkpoint`
replays it). An agent whose state cannot be rebuilt that way (one that trains
a network on an environment) hands the loop its state instead, through two
optional methods::

    state = agent.get_state()   # nested dicts (str keys), lists, JSON scalars, arrays
    fresh.set_state(state)      # a fresh agent, made as that one was, takes it

:func:`pack` writes such a state into the bytes of an ``.npz`` archive: every
array becomes one array of the archive (``a0``, ``a1``, ...) and the rest one
JSON text, ``header``, where each array stands as ``{"__array__": "a0"}``::

    header = {"format_version": 1, "agent": "agents.rl:SACAgent", "tells": 12,
              "state": {...}}

:func:`unpack` reads it back with ``allow_pickle=False``: nothing in the file
can run when it is loaded, and an archive holding Python objects is refused.
"""

from __future__ import annotations

import io
import json
import math
from collections.abc import Mapping

import numpy as np

from cgda_gym.errors import UserError
from cgda_gym.validation import check_format_version, read_npz, unique_keys

__all__ = ["pack", "unpack", "SNAPSHOT_FORMAT_VERSION"]

#: The ``format_version`` written into, and understood in, a state file's header.
SNAPSHOT_FORMAT_VERSION = 1
_ARRAY = "__array__"


def pack(state, header: Mapping) -> bytes:
    """The ``.npz`` bytes of ``state`` under ``header`` (JSON values; ValueError
    naming the place of anything that is neither JSON nor an array)."""
    arrays: dict[str, np.ndarray] = {}
    tree = _flatten(state, "state", arrays)
    buffer = io.BytesIO()
    text = json.dumps({**header, "format_version": SNAPSHOT_FORMAT_VERSION, "state": tree},
                      allow_nan=False)
    np.savez(buffer, header=np.array(text), **arrays)
    return buffer.getvalue()


def unpack(data: bytes, where: str) -> tuple[dict, object]:
    """(header, state) of the bytes :func:`pack` wrote; ValueError naming
    ``where`` when they are not such an archive, of another version, or
    hold Python objects."""
    if data[:2] != b"PK":
        raise UserError(f"{where}: not a state archive (.npz)")
    arrays = read_npz(data, where, what="state archive")
    text = arrays.pop("header", None)
    if text is None or text.dtype.kind != "U" or text.ndim != 0:
        raise UserError(f"{where}: no JSON 'header' in the archive")
    try:
        header = json.loads(str(text), object_pairs_hook=unique_keys)
    except ValueError as err:
        raise UserError(f"{where}: the header is not valid JSON ({err})") from None
    check_format_version(header.get("format_version") if isinstance(header, dict) else None, where,
                         (SNAPSHOT_FORMAT_VERSION,), what="state files")
    used: set[str] = set()
    state = _unflatten(header.pop("state", None), arrays, used, where, "state")
    if used != set(arrays):
        raise UserError(f"{where}: arrays {sorted(set(arrays) - used)} are not in the header")
    return header, state


def _flatten(value, place: str, arrays: dict):
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "biufc":
            raise UserError(f"{place}: an array of {value.dtype} is not data (numbers only)")
        name = f"a{len(arrays)}"
        arrays[name] = value
        return {_ARRAY: name}
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, Mapping):
        if _ARRAY in value or not all(isinstance(k, str) for k in value):
            raise UserError(f"{place}: mapping keys must be strings other than {_ARRAY!r}")
        return {k: _flatten(v, f"{place}.{k}", arrays) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_flatten(v, f"{place}[{i}]", arrays) for i, v in enumerate(value)]
    if isinstance(value, float) and not math.isfinite(value):
        raise UserError(f"{place}: {value} is not a finite number")
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise UserError(f"{place}: a {type(value).__name__} is not data (JSON values and arrays only)")


def _unflatten(tree, arrays: dict, used: set, where: str, place: str):
    if isinstance(tree, dict):
        if _ARRAY in tree:
            name = tree[_ARRAY]
            if len(tree) != 1 or name not in arrays or name in used:
                raise UserError(f"{where}: {place} names array {name!r}, which the archive does "
                                "not hold once")
            used.add(name)
            return arrays[name]
        return {k: _unflatten(v, arrays, used, where, f"{place}.{k}") for k, v in tree.items()}
    if isinstance(tree, list):
        return [_unflatten(v, arrays, used, where, f"{place}[{i}]") for i, v in enumerate(tree)]
    return tree
