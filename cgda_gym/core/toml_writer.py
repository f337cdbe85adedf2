"""A TOML writer for cgda's own small documents (action specs, robot files):
scalars, lists, and one level of tables whose values may be inline tables.
Python reads TOML (``tomllib``) but does not write it."""

from __future__ import annotations

import json
from collections.abc import Mapping

__all__ = ["toml_text"]


def toml_text(raw: Mapping) -> str:
    """``raw`` as TOML: its scalars and lists first, then each of its tables
    (whose values are scalars, lists or inline tables). Strings and finite
    numbers are written in JSON's forms, which TOML reads alike."""
    def value(v):
        if isinstance(v, Mapping):
            return "{" + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + "}"
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, str):   # JSON's escapes of control characters, DEL too; the rest as it is
            return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
        return json.dumps(v)  # numbers: TOML accepts JSON's forms for these
    lines = [f"{k} = {value(v)}" for k, v in raw.items() if not isinstance(v, Mapping)]
    for k, v in raw.items():
        if isinstance(v, Mapping):
            lines += ["", f"[{k}]"] + [f"{kk} = {value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"
