"""The built-in actions' reference generalizations, shipped as data files.

Each built-in action's reference is generalized from :data:`N_DEMOS` - 1
scripted demonstrations (``cgda_gym.task.demos``, seed :data:`REFERENCE_SEED`,
all eight features, the default camera); the last demonstration is kept aside
as the *held-out human repetition*, the yardstick of how close a repetition
of the action comes to its generalization. Both are stored in
``assets/references/`` so that making an environment costs no recording;
``python -m cgda_gym.task.references`` rebuilds them (the tests check that the
shipped files are what this code builds).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..core.generalization import Generalization
from ..resources import ASSETS
from ..core.trajectory import FeatureTrajectory

__all__ = ["REFERENCE_SEED", "N_DEMOS", "build_reference", "load_reference", "load_held_out"]

REFERENCE_SEED = 2014
N_DEMOS = 7
FOLDER = ASSETS / "references"


def build_reference(action: str) -> tuple[Generalization, FeatureTrajectory]:
    """Record the demonstrations of ``action`` and generalize all but the last;
    returns (generalization, held-out demonstration)."""
    from .demos import record_demos
    from ..core.generalization import generalize

    demos = record_demos(action, N_DEMOS, REFERENCE_SEED)
    return generalize(demos[:-1]), demos[-1]


def _path(action: str, kind: str) -> Path:
    path = FOLDER / f"{action}-{kind}.npz"
    if not path.is_file():
        available = sorted(p.name for p in FOLDER.glob("*.npz")) if FOLDER.is_dir() else []
        raise FileNotFoundError(f"no {kind} for action {action!r} at {path} (found {available}); "
                                "rebuild with: python -m cgda_gym.task.references")
    return path


def load_reference(action: str) -> Generalization:
    """The shipped reference generalization of a built-in action."""
    return Generalization.load(_path(action, "reference"))


def load_held_out(action: str) -> FeatureTrajectory:
    """The shipped held-out demonstration of a built-in action."""
    return FeatureTrajectory.load(_path(action, "held-out"))


def main(argv=None) -> int:
    from .demos import ACTIONS

    parser = argparse.ArgumentParser(description="Rebuild the shipped reference generalizations.")
    parser.add_argument("actions", nargs="*", default=list(ACTIONS))
    parser.add_argument("--out", type=Path, default=FOLDER)
    args = parser.parse_args(argv)
    for action in args.actions:
        gen, held_out = build_reference(action)
        gen.save(args.out / f"{action}-reference.npz")
        held_out.save(args.out / f"{action}-held-out.npz")
        print(f"{action}: {gen}; held-out demonstration of {len(held_out)} frames")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
