"""Write the fuzz harness's seed corpus (tests/test_fuzz.py) into this folder:
one small valid file of every format cgda-gym reads, and a small run folder.
Run it again when a format changes (python tests/fuzz_corpus/make_corpus.py);
the harness mutates copies of these, never the files themselves."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


def main() -> None:
    import numpy as np

    import cgda_gym as cg
    from cgda_gym.core.io import save_generalization, save_trajectory

    times = np.linspace(0.0, 3.0, 31)
    values = np.stack([0.42 + 0.0 * times, -0.25 - 0.1 * times / 3, 1.07 + 0.0 * times], axis=1)
    demo = cg.FeatureTrajectory(times, values, ("x", "y", "z"))
    save_trajectory(demo, HERE / "demo.npz")
    rows = ["time,x,y,z"] + [f"{t:.2f},{x:.4f},{y:.4f},{z:.4f}" for t, (x, y, z) in zip(times, values)]
    (HERE / "demo.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    shifted = cg.FeatureTrajectory(times, values + [0.0, -0.002, 0.001], ("x", "y", "z"))
    save_generalization(cg.generalize([demo, shifted]), HERE / "generalization.npz")
    cg.get_action("move").with_options(name="push", reference=str(HERE / "generalization.npz"),
                                       held_out=str(HERE / "demo.npz"), features=("x", "y", "z"),
                                       demonstrator=None).save(HERE / "spec.toml")
    (HERE / "bench.toml").write_text(
        'description = "the fuzz seed"\nseeds = [0, 1]\nbudget = 8\njobs = 1\nactions = ["wax"]\n'
        'robots = ["teo"]\n\n[agents]\ncmaes = {}\nga = { population = 6 }\n', encoding="utf-8")
    shutil.copyfile(ROOT / "examples" / "robots" / "pusher.toml", HERE / "robot.toml")
    run = HERE / "run"
    if run.exists():
        shutil.rmtree(run)
    subprocess.run([sys.executable, "-m", "cgda_gym", "execute", "--action", "wax", "--agent", "cmaes",
                    "--max-evals", "8", "--out", str(run)], check=True, capture_output=True)
    for name in ("features.png", "convergence.png", "index.md"):
        (run / name).unlink(missing_ok=True)


if __name__ == "__main__":
    main()
