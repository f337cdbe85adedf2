"""Building the built-in actions' shipped reference generalizations.

Each built-in action's reference is generalized from :data:`N_DEMOS` - 1
scripted demonstrations (:mod:`cgda_gym.task.demos`, seed
:data:`REFERENCE_SEED`, all eight features, the default camera), its ends
anchored at the demonstrations' mean first and last frames (``anchor_ends``,
beyond the paper: recognition keeps its accuracy with margins as large or
larger, ``benchmarks/results/anchored-ends.md``, and PAINT's reference
starts at the hue every demonstration starts at); the last
demonstration is kept aside as the *held-out human repetition*, the yardstick
of how close a repetition of the action comes to its generalization. Both are
stored in ``assets/references/`` (the paths the specs of
:mod:`cgda_gym.task.actions` name), so that making an environment costs no
recording; ``python -m cgda_gym.task.references`` rebuilds them (the tests
check that the shipped files are what this code builds).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..core.generalization import Generalization, generalize
from ..core.trajectory import FeatureTrajectory
from .registry import get_action
from .spec import ActionSpec

__all__ = ["REFERENCE_SEED", "N_DEMOS", "build_reference"]

REFERENCE_SEED = 2014
N_DEMOS = 7


def build_reference(action: ActionSpec | str) -> tuple[Generalization, FeatureTrajectory]:
    """Record the demonstrations of ``action`` and generalize all but the last;
    returns (generalization, held-out demonstration)."""
    from .demos import record_demos

    demos = record_demos(action, N_DEMOS, REFERENCE_SEED)
    return generalize(demos[:-1], anchor_ends=True), demos[-1]


def main(argv=None) -> int:
    from .actions import BUILTIN

    parser = argparse.ArgumentParser(description="Rebuild the shipped reference generalizations.")
    parser.add_argument("actions", nargs="*", default=[s.name for s in BUILTIN])
    args = parser.parse_args(argv)
    for name in args.actions:
        spec = get_action(name)
        gen, held_out = build_reference(spec)
        gen.save(Path(spec.reference))
        held_out.save(Path(spec.held_out))
        print(f"{name}: {gen}; held-out demonstration of {len(held_out)} frames")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
