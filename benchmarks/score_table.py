"""Every measure of the score over the human's, per action and agent, from
the job folders of one or more ``cgda bench`` runs, scored by this checkout's
``cgda score`` (so results of an earlier objective are measured the same way).

    python benchmarks/score_table.py runs/bench-execution-0.5 [MORE_BENCH_FOLDERS ...]

Each cell is the median over seeds [smallest, largest]; the last column
counts, per measure, the runs above the human's.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from cgda_gym.app.results import RESULT_FILE

ORDER = ("wax", "move", "rotate", "paint")
COLUMNS = (("D", "D"), ("worst", "worst D[f]"), ("time", "time error"), ("path", "path error"),
           ("stray", "stray"), ("stray_cm", "stray (cm)"))


def scores(bench: Path) -> list[dict]:
    """``cgda score --json`` of every finished job of the bench in ``bench``."""
    folders = sorted(str(d) for d in (bench / "jobs").iterdir() if (d / RESULT_FILE).is_file())
    if not folders:
        return []
    out = subprocess.run([sys.executable, "-m", "cgda_gym.app.cli", "score", "--json", *folders],
                         capture_output=True, text=True, check=True).stdout
    return [json.loads(line) for line in out.splitlines() if line.strip()]


def rows(benches) -> dict:
    table = {}
    for bench in benches:
        for s in scores(Path(bench)):
            action, agent, seed = Path(s["folder"]).name.rsplit("-", 2)
            ratios = s["ratios"]
            per = {k: v for k, v in ratios.items() if k.startswith("D[")}
            table.setdefault((action, agent), []).append({
                "D": ratios["D"], "worst": max(per.values()), "worst_f": max(per, key=per.get),
                "time": ratios.get("time error"), "path": ratios.get("path error"),
                "stray": ratios.get("stray"),
                "stray_cm": None if s.get("stray_m") is None else 100 * s["stray_m"],
                "at": s["at_human_level"], "above": [k for k, v in ratios.items() if v > 1]})
    return table


def markdown(table: dict) -> str:
    head = ["action", "agent", "seeds"] + [c[1] for c in COLUMNS] + ["at human level", "above the human's (runs)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def key(item):
        (action, agent), _ = item
        return (ORDER.index(action) if action in ORDER else len(ORDER), action, agent != "ga", agent)

    for (action, agent), runs in sorted(table.items(), key=key):
        def cell(name):
            values = [r[name] for r in runs if r[name] is not None]
            return "-" if not values else f"{np.median(values):.2f} [{min(values):.2f}, {max(values):.2f}]"
        worst = [r["worst_f"] for r in runs]
        counts: dict = {}
        for r in runs:
            for name in r["above"]:
                counts[name] = counts.get(name, 0) + 1
        cells = [action, agent, str(len(runs))] + [
            cell(name) + (f" ({max(set(worst), key=worst.count)})" if name == "worst" else "")
            for name, _ in COLUMNS]
        cells += [f"{sum(r['at'] for r in runs)}/{len(runs)}",
                  ", ".join(f"{k} ({n})" for k, n in sorted(counts.items(), key=lambda kv: -kv[1])) or "none"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    print(markdown(rows(sys.argv[1:])))
