"""The results pages: one per file of ``benchmarks/results/*.md`` (the
measurements the benchmarks wrote) and of ``docs/measurements/*.md`` (those
moved from the README), each headed with its command, commit, machine and date.

A file may state them in comments at its top, one per line::

    <!-- command: cgda bench --preset paper -->
    <!-- machine: 2 cores (AMD EPYC), shared -->
    <!-- commit: 1a2b3c4 -->
    <!-- date: 2026-12-14 -->

What a file does not state is found: the command in its first ``sh`` block
(else its first inline code that starts with ``cgda`` or ``python``), the
commit and date of the last commit that changed the file (git), the machine
from the text ("2 cores", "2 shared cores"); else the header says "not recorded".

    python docs/_scripts/gen_results.py [OUT]     # default: docs/generated
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SOURCES = (ROOT / "benchmarks" / "results", ROOT / "docs" / "measurements")
FIELDS = ("command", "commit", "machine", "date")
_META = re.compile(r"^<!--\s*(command|commit|machine|date):\s*(.*?)\s*-->\s*$")
_CORES = re.compile(r"\b(\d+)\s+(?:shared\s+)?cores\b[^.;:)]*", re.IGNORECASE)


def _git(*args: str) -> str:
    try:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True,
                              timeout=30).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def metadata(path: Path, text: str) -> tuple[dict, str]:
    """(the header's fields, the text without the metadata comments)."""
    meta, body = {}, []
    for line in text.splitlines():
        match = _META.match(line)
        if match and not body:
            meta[match.group(1)] = match.group(2)
        elif body or line.strip():
            body.append(line)
    body_text = "\n".join(body) + "\n"
    if "command" not in meta:
        block = re.search(r"```(?:sh|bash|console)\n(.*?)```", body_text, re.S)
        inline = re.search(r"`((?:cgda|python) [^`]+)`", body_text)
        if block:
            meta["command"] = block.group(1).strip()
        elif inline:
            meta["command"] = inline.group(1)
    if "commit" not in meta or "date" not in meta:
        log = _git("log", "-1", "--format=%h %cs", "--", str(path.relative_to(ROOT)))
        if log:
            commit, date = log.split()
            meta.setdefault("commit", commit)
            meta.setdefault("date", f"{date} (of that commit)")
    if "machine" not in meta:
        cores = _CORES.search(body_text)
        if cores:
            meta["machine"] = f"as the text says: {cores.group(0).strip()}"
    return meta, body_text


def page(path: Path, out: Path) -> str:
    """Write the page of one results file into ``out``; returns its name."""
    meta, body = metadata(path, path.read_text(encoding="utf-8"))
    lines = body.splitlines()
    title = lines[0][2:].strip() if lines and lines[0].startswith("# ") else path.stem
    if title.lower() == "benchmark summary":  # cgda bench's report names no benchmark
        title = f"{title}: {path.stem}"
    rest = "\n".join(lines[1:] if lines and lines[0].startswith("# ") else lines)
    for image in re.findall(r"\]\(((?:[^)]*/)?[^)/]+\.png)\)", rest):
        source = (ROOT / image) if (ROOT / image).is_file() else path.parent / image
        if source.is_file():
            shutil.copyfile(source, out / source.name)
            rest = rest.replace(f"]({image})", f"]({source.name})")
    relative = path.relative_to(ROOT)
    header = [f"# {title}", "", "| | |", "|---|---|"]
    for field in FIELDS:
        value = meta.get(field, "not recorded").replace("|", "\\|")
        value = f"`{' ; '.join(value.splitlines())}`" if field == "command" and field in meta else value
        header.append(f"| {field} | {value} |")
    header.append(f"| source | `{relative}` |")
    name = ("measurement-" if path.parent.name == "measurements" else "") + path.stem
    (out / f"{name}.md").write_text("\n".join(header) + "\n\n" + rest.strip() + "\n", encoding="utf-8")
    return name


def main(out: Path | str = ROOT / "docs" / "generated") -> list[str]:
    out = Path(out) / "results"
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    names = {}
    for source in SOURCES:
        for path in sorted(source.glob("*.md")):
            names[page(path, out)] = path
    figures = sorted(p for p in SOURCES[0].glob("*.png"))
    index = ["# Results", "",
             "Every measurement of the project, one page each, generated from "
             "`benchmarks/results/*.md` (what the benchmarks wrote) and "
             "`docs/measurements/*.md` (what the README held before it moved here). "
             "Each page starts with the command that produced it, the commit, the "
             "machine and the date.", "",
             "```{toctree}", ":maxdepth: 1", ""] + list(names) + ["```", ""]
    if figures:
        index += ["Figures in `benchmarks/results/`:", ""]
        for fig in figures:
            shutil.copyfile(fig, out / fig.name)
            index += [f"![{fig.stem}]({fig.name})", ""]
    (out / "index.md").write_text("\n".join(index), encoding="utf-8")
    return list(names)


if __name__ == "__main__":
    print("\n".join(main(*sys.argv[1:])))
