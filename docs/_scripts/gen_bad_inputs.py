"""The bad-input page: every case of ``tests/test_bad_inputs.py``, as a table.

The test module is imported and each of its parametrized tests becomes one
table, a column per parameter and a row per case, so a case added there
appears here at the next build. A command line (a list) is shown as the
``cgda`` command; a library call (a callable) by the case's name. The message
column is the fragment the test requires in what the user sees.

    python docs/_scripts/gen_bad_inputs.py [OUT]     # default: docs/generated
"""

from __future__ import annotations

import importlib.util
import inspect
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TESTS = ROOT / "tests" / "test_bad_inputs.py"


def _cell(value, code: bool = True) -> str:
    if isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
        text = "cgda " + " ".join(v if v and " " not in v else repr(v) for v in value)
    elif callable(value):
        text = getattr(value, "__name__", repr(value))
        text = "(a library call)" if text == "<lambda>" else f"{text}()"
    else:
        text = str(value)
    text = text.replace("|", "\\|").replace("\n", " ")
    return f"`{text}`" if code and text and "`" not in text else text


def cases(module) -> list[tuple[str, list[str], list[tuple]]]:
    """(test name, parameter names, rows) of every parametrized test in ``module``."""
    import pytest

    out = []
    for name, fn in inspect.getmembers(module, inspect.isfunction):
        if not name.startswith("test"):
            continue
        for mark in getattr(fn, "pytestmark", []):
            if mark.name != "parametrize":
                continue
            argnames, argvalues = mark.args[0], mark.args[1]
            names = [n.strip() for n in argnames.split(",")] if isinstance(argnames, str) else list(argnames)
            rows = []
            for value in argvalues:
                if isinstance(value, type(pytest.param(None))):
                    value = value.values
                rows.append(tuple(value) if len(names) > 1 else (value,))
            out.append((name, names, rows))
    return out


def main(out: Path | str = ROOT / "docs" / "generated") -> int:
    sys.path.insert(0, str(TESTS.parent))
    spec = importlib.util.spec_from_file_location("_bad_inputs_cases", TESTS)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    doc = inspect.getdoc(module) or ""
    lines = ["# Bad input: what was tried and what the user sees", "",
             "Generated from the cases of `tests/test_bad_inputs.py`. Its docstring:", "",
             "> " + " ".join(doc.split()), "",
             "On the command line every case ends with exit status 2, no traceback, nothing "
             "written, and one line `cgda COMMAND: error: ...` that contains the fragment "
             "shown; a library call raises an error whose message contains it.", ""]
    total = 0
    for name, names, rows in cases(module):
        test = getattr(module, name)
        lines += [f"## `{name}`", "", inspect.getdoc(test) or "", ""]
        lines += ["| " + " | ".join(names) + " |", "|" + "---|" * len(names)]
        lines += ["| " + " | ".join(_cell(v, code=i > 0) for i, v in enumerate(row)) + " |" for row in rows]
        lines.append("")
        total += len(rows)
    lines.append(f"{total} cases.")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bad-inputs.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return total


if __name__ == "__main__":
    print(main(*sys.argv[1:]), "cases")
