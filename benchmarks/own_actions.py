"""Three actions of our own making, as a newcomer makes them: five CSV
demonstrations each (four generalized, the fifth held out), then a spec file.

    python benchmarks/own_actions.py OUT_FOLDER

writes ``OUT_FOLDER/{push,lift,slide}.toml`` (with their references and
held-out repetitions) and the CSV files beside them. Each is the block
carried from where the camera sees it at reset by a smooth minimum-jerk
profile, the duration and the amplitude varying between repetitions, with
2 mm of tracking noise:

* ``push``: 10 cm along +x in about 3 s (the newcomer's push of issue 28);
* ``lift``: 15 cm up in about 4 s (the README's LIFT);
* ``slide``: 12 cm along -y and 5 cm up at once, in about 3.5 s.
"""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import cgda_gym as cg

#: name -> (displacement, metres; mean duration, seconds)
ACTIONS = {"push": ((0.10, 0.0, 0.0), 3.0),
           "lift": ((0.0, 0.0, 0.15), 4.0),
           "slide": ((0.0, -0.12, 0.05), 3.5)}
REPETITIONS = 5
NOISE_M = 0.002


def make(folder: Path, name: str, displacement, duration: float, seed: int = 0) -> Path:
    """Write the five CSV demonstrations of ``name`` and its spec file; returns the spec's path."""
    start = gym.make("CGDA-v0").reset(seed=0)[1]["features"][:3]
    rng = np.random.default_rng(seed)
    files = []
    for i in range(REPETITIONS):
        t = np.linspace(0.0, duration * rng.uniform(0.85, 1.15), 60)
        s = t / t[-1]
        profile = 10 * s**3 - 15 * s**4 + 6 * s**5
        xyz = start + rng.uniform(0.95, 1.05) * np.outer(profile, displacement) \
            + rng.normal(0.0, NOISE_M, (len(t), 3))
        path = folder / f"{name}-{i}.csv"
        np.savetxt(path, np.column_stack([t, xyz]), fmt="%.6f", delimiter=",",
                   header="time,x,y,z", comments="")
        files.append(path)
    demos = [cg.FeatureTrajectory.load(f) for f in files]
    reference = cg.generalize(demos[:-1], interval=1.0, anchor_ends=True)
    spec = cg.ActionSpec(name=name, reference=reference, features=("x", "y", "z"), held_out=demos[-1],
                         joints=("shoulder_pitch", "shoulder_roll", "elbow_pitch"))
    return spec.save(folder / f"{name}.toml")


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print(__doc__.strip().splitlines()[3], file=sys.stderr)
        return 2
    folder = Path(argv[0])
    folder.mkdir(parents=True, exist_ok=True)
    for name, (displacement, duration) in ACTIONS.items():
        print(make(folder, name, displacement, duration))
    return 0


if __name__ == "__main__":
    sys.exit(main())
