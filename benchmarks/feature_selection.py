"""Which features and demonstrations matter, measured (the docs' feature
selection guide).

    python benchmarks/feature_selection.py [--seeds 0 1] [--out FOLDER]

**Real**: the lab's Dissimilarity Mapping Filtering (``cgda select``) on the
xgnitive ICRA 2018 recordings, every action, sensor folder and normalization:
what is dropped.

**Simulated, the object's features and the demonstrator's arm together**
(the paper's question, with its Tables II and IV): per seed, seven
repetitions of each built-in action performed with the arm (``cgda demos
--arm``), the object's eight features and the arm's twelve (shoulder,
elbow, wrist and hand tip, x y z) side by side. Per action, the selection
over the first six repetitions (standardized; and raw); then recognition of
the seventh against the generalizations of the first six, on the object's
features (Table II), the arm's (Table IV), all twenty, and the twenty less
what any action's selection dropped (``auto``), raw and
standardized: correct / 4 and the smallest margin (second-best D over best).

With ``--out``, writes the real recordings' bar plots there.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import cgda_gym as cg
from cgda_gym.core.datasets import XGNITIVE_ACTIONS, XGNITIVE_SENSORS, load_xgnitive
from cgda_gym.core.recognition import FeatureScaler, confusion_table
from cgda_gym.core.selection import NORMALIZATIONS, select
from cgda_gym.task.actions import BUILTIN
from cgda_gym.task.demos import ARM_FEATURES, record_arm_demos

TRAIN = 6


def real_table() -> str:
    lines = ["| action | sensor | normalization | features dropped | demonstrations dropped |",
             "|---|---|---|---|---|"]
    for action in XGNITIVE_ACTIONS:
        for sensor in XGNITIVE_SENSORS:
            demos = load_xgnitive(action, sensor)
            for how in NORMALIZATIONS:
                s = select(demos, normalization=how)
                dropped = [Path(s.sources[i]).stem.replace("reduced-data-", "#")
                           for i in range(len(s.sources)) if not s.demo_kept[i]]
                lines.append(f"| {action} | {sensor} | {how} | {', '.join(s.dropped_features) or '-'} "
                             f"| {', '.join(dropped) or '-'} |")
    return "\n".join(lines)


def joined(objects, arms):
    """Object and arm recordings (same times) as one trajectory each."""
    return [cg.FeatureTrajectory(o.times, np.column_stack([o.values, a.values]),
                                 [*o.names, *a.names], source=o.source) for o, a in zip(objects, arms)]


def recorded(seed: int) -> dict:
    out = {}
    for spec in BUILTIN:
        pairs = record_arm_demos(spec, TRAIN + 1, seed)
        out[spec.name] = joined([o for o, _ in pairs], [a for _, a in pairs])
    return out


def table(demos: dict, features, scale: bool):
    demos = {a: [d.select(features) for d in ds] for a, ds in demos.items()}
    if scale:
        scaler = FeatureScaler().fit([d for ds in demos.values() for d in ds[:TRAIN]])
        demos = {a: [scaler.transform(d) for d in ds] for a, ds in demos.items()}
    refs = {a: cg.generalize(ds[:TRAIN]) for a, ds in demos.items()}
    return confusion_table([(a, ds[TRAIN]) for a, ds in demos.items()], refs)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    print(f"## The real recordings (cgda-gym {cg.__version__}, alpha 0.5)\n")
    print(real_table())
    if args.out is not None:
        from cgda_gym.app.plotting import plot_selection
        args.out.mkdir(parents=True, exist_ok=True)
        demos = load_xgnitive("iron", "teo/rightArm")
        for how in ("none", "standardize"):
            plot_selection(select(demos, normalization=how), args.out / f"iron-rightArm-{how}.png",
                           title=f"iron, teo/rightArm, normalization {how} (cgda-gym {cg.__version__})")
    print(f"\n## Simulated: the object's 8 features and the arm's 12 (seeds {args.seeds})\n")
    rows, recog = [], []
    for seed in args.seeds:
        demos = recorded(seed)
        names = demos["move"][0].names
        kept_by = {}
        for how in ("standardize", "none"):
            for action, ds in demos.items():
                s = select(ds[:TRAIN], normalization=how)
                kept_by[(how, action)] = set(s.features)
                obj = [f for f in s.features if f not in ARM_FEATURES]
                arm = [f for f in s.features if f in ARM_FEATURES]
                rows.append(f"| {seed} | {how} | {action} | {len(obj)}/8 | {len(arm)}/12 | "
                            f"{', '.join(s.dropped_features) or '-'} | "
                            f"{', '.join(str(i + 1) for i in range(TRAIN) if not s.demo_kept[i]) or '-'} |")
        auto = [f for f in names if all(f in kept_by[("standardize", a)] for a in demos)]
        sets = (("object (Table II)", [f for f in names if f not in ARM_FEATURES]),
                ("arm (Table IV)", list(ARM_FEATURES)), ("object + arm", list(names)),
                (f"auto ({len(auto)}: {sum(f not in ARM_FEATURES for f in auto)} object, "
                 f"{sum(f in ARM_FEATURES for f in auto)} arm)", auto))
        for label, features in sets:
            cells = []
            for scale in (False, True):
                t = table(demos, features, scale)
                cells.append(f"{int(t.correct.sum())}/4, {np.min(t.margins):.2f}")
            recog.append(f"| {seed} | {label} | {cells[0]} | {cells[1]} |")
    print("| seed | normalization | action | object features kept | arm features kept | dropped | "
          "demonstrations dropped |\n|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    print("\n| seed | features | raw: correct, smallest margin | standardized |\n|---|---|---|---|")
    print("\n".join(recog))
    return 0


if __name__ == "__main__":
    sys.exit(main())
