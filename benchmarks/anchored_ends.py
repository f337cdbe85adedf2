"""Recognition with the paper's clamped generalization ends and with anchored
ones: simulated Tables II and III (seeds 0-2) and the real-data leave-one-out
(``benchmarks/results/anchored-ends.md``).

    python benchmarks/anchored_ends.py
"""

from __future__ import annotations

import numpy as np


def main() -> None:
    from cgda_gym.app.experiments import paper_recognition
    from cgda_gym.core.datasets import XGNITIVE_ACTIONS, XGNITIVE_INTERVALS, load_xgnitive
    from cgda_gym.core.recognition import leave_one_out

    for anchor in (False, True):
        ends = "anchored" if anchor else "clamped"
        tables = [t for seed in (0, 1, 2) for t in paper_recognition(seed, anchor_ends=anchor)]
        for name in ("Table II", "Table III"):
            chosen = [t for t in tables if t.title.startswith(name + " ")]
            margins = " / ".join(f"{np.median(t.margins):.3f}" for t in chosen)
            print(f"{name}, {ends}: accuracy {np.mean([t.accuracy for t in chosen]):.3f}, "
                  f"median margins {margins}")
        for sensor, features in [("teo/rightArm", ["x", "y", "z"]), ("teo/rightArm", None), ("jr3", None)]:
            demos = {a: load_xgnitive(a, sensor) for a in XGNITIVE_ACTIONS}
            for scale in (False, True):
                t = leave_one_out(demos, features=features, scale=scale, interval=XGNITIVE_INTERVALS,
                                  anchor_ends=anchor)
                print(f"LOO {sensor} {features or 'all columns'} {'standardized' if scale else 'raw'}, "
                      f"{ends}: {int(t.correct.sum())}/{len(t.rows)}, median margin "
                      f"{np.median(t.margins):.3f}")


if __name__ == "__main__":
    main()
