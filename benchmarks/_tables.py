"""The benchmarks' report tables: markdown, printed (the docs' results pages read them)."""

from __future__ import annotations


def table(head: list[str], rows: list[list[str]]) -> None:
    """Print a markdown table of ``head`` and ``rows`` (strings), then a blank line."""
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for row in rows:
        print("| " + " | ".join(row) + " |")
    print()
