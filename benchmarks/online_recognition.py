"""Online and open-set recognition, measured (the docs' online recognition guide).

    python benchmarks/online_recognition.py [--seeds 0 1 ... 8] [--out FOLDER] [--quick]

**Simulated** (the paper's Tables II/III set-up, all eight features,
standardized with the training repetitions' statistics): per seed, ten
scripted repetitions of each built-in action; the first six are generalized
(and give the acceptance thresholds, leave-one-out), the other four are the
queries. Actions not taught, recorded by the same camera: a LIFT (the block
raised 15 cm) and a push (10 cm along +x), four repetitions a seed each, with
the built-ins' variability; random motions of the robot's arm holding the
block (``CGDA-v0``, a uniformly drawn genome a seed, four a seed); and each
built-in action's queries with that action left out of the references.

**Real** (the xgnitive ICRA 2018 recordings, the right arm's x, y, z, and
its seven columns with the defaults only, standardized): leave-one-out, each demonstration against its action
generalized from the other three and the other action from all four; the
thresholds from the training demonstrations. Not taught: each action's
demonstrations against the other action alone.

Prints the tables (markdown); with ``--out``, writes ``scores-over-time.png``
(one query of each built-in action unfolding, the decision marked) there.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
from pathlib import Path

import numpy as np

import cgda_gym as cg
from cgda_gym.core.feature_space import FEATURES
from cgda_gym.core.datasets import XGNITIVE_ACTIONS, XGNITIVE_INTERVALS, load_xgnitive
from cgda_gym.core.online import (ACCEPT, FLOOR, GAP, HOLD, NONE, SPEED, StreamingRecognizer,
                                  acceptance_thresholds, stream)
from cgda_gym.core.recognition import FeatureScaler
from cgda_gym.task.actions import BUILTIN, MOVE
from cgda_gym.task.demos import record_demos
from cgda_gym.task.spec import Demonstration

FRACTIONS = (0.25, 0.5, 0.75, 1.0)
TRAIN, QUERIES = 6, 4


def _carried(displacement):
    def motion(scene):
        pos0, quat0 = scene.object_home_pose()
        d = np.asarray(displacement)

        def pose(s, amplitude, offset):
            return pos0 + offset + s * amplitude * d, quat0.copy(), None
        return pose
    return motion


#: not-taught actions performed by the scripted demonstrator in MOVE's set-up (the block in hand);
#: their specs lend MOVE's reference, which recording does not read
UNTAUGHT = {name: dataclasses.replace(MOVE, name=name, demonstrator=Demonstration(_carried(d), stream))
            for name, d, stream in (("lift", (0.0, 0.0, 0.15), 11), ("push", (0.10, 0.0, 0.0), 12))}


def random_arm(seed: int, n: int) -> list:
    """``n`` episodes of ``CGDA-v0`` (MOVE's set-up, all eight features) with
    uniformly drawn genomes: the arm moving the block at random."""
    import gymnasium as gym

    env = gym.make("CGDA-v0", action="move", features=FEATURES)
    rng = np.random.default_rng([seed, 99])
    out = []
    for k in range(n):
        env.reset(seed=seed)
        info = {}
        terminated = truncated = False
        while not (terminated or truncated):
            _, _, terminated, truncated, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        t = info["trajectory"]
        out.append(cg.FeatureTrajectory(t.times, t.values, t.names, source=f"random-arm-{seed}-{k + 1}"))
    env.close()
    return out


def simulated_set(seed: int, features=FEATURES):
    taught = {s.name: record_demos(s, TRAIN + QUERIES, seed) for s in BUILTIN}
    untaught = {name: record_demos(spec, QUERIES, seed) for name, spec in UNTAUGHT.items()}
    untaught["random arm"] = random_arm(seed, QUERIES)
    pick = lambda trajs: [t.select(features) for t in trajs]
    return ({a: pick(d) for a, d in taught.items()}, {a: pick(d) for a, d in untaught.items()})


@dataclasses.dataclass
class Model:
    """What the recognizer learns from training demonstrations: the scaler
    (fitted on them only), the generalizations and the thresholds."""

    scaler: FeatureScaler
    references: dict
    thresholds: dict

    @classmethod
    def fit(cls, training: dict, accept: float, intervals=None, floor: float = FLOOR) -> "Model":
        scaler = FeatureScaler().fit([d for ds in training.values() for d in ds])
        scaled = {a: [scaler.transform(d) for d in ds] for a, ds in training.items()}
        intervals = intervals or {a: 1.0 for a in scaled}
        refs = {a: cg.generalize(ds, interval=intervals[a]) for a, ds in scaled.items()}
        thresholds = acceptance_thresholds(scaled, accept=accept, floor=floor, interval=intervals)
        return cls(scaler, refs, thresholds)

    def recognizer(self, query, **options) -> StreamingRecognizer:
        """A recognizer at ``query``'s frame rate."""
        rate = 1.0 / float(np.median(np.diff(query.times)))
        return StreamingRecognizer(self.references, rate=rate, thresholds=self.thresholds, **options)

    def stream(self, query, **options):
        return stream(self.scaler.transform(query), self.recognizer(query, **options))


@dataclasses.dataclass
class Tally:
    taught: list = dataclasses.field(default_factory=list)      # (truth, Streamed)
    untaught: list = dataclasses.field(default_factory=list)    # (what, Streamed)

    def accuracy(self, fraction):
        return np.mean([s.label_at(fraction) == truth for truth, s in self.taught])

    def decided(self):
        return [s.decided_at for _, s in self.taught if s.decided_at is not None]

    def first_right(self):
        return np.mean([s.decision == truth for truth, s in self.taught])

    def false_rejection(self):
        return np.mean([s.label == NONE for _, s in self.taught])

    def false_acceptance(self):
        return np.mean([s.label != NONE for _, s in self.untaught])

    def untaught_none(self, fraction):
        """The not-taught queries labelled none when ``fraction`` of them was seen."""
        return np.mean([s.label_at(fraction) == NONE for _, s in self.untaught])

    def untaught_decided(self):
        """The not-taught queries on which the rule decided an action."""
        return np.mean([s.decision not in (NONE, "undecided") for _, s in self.untaught])


def run_simulated(sets: dict, accept: float, floor: float = FLOOR, **options) -> Tally:
    tally = Tally()
    for seed, (taught, untaught) in sets.items():
        training = {a: d[:TRAIN] for a, d in taught.items()}
        model = Model.fit(training, accept, floor=floor)
        tally.taught += [(a, model.stream(q, **options)) for a, d in taught.items() for q in d[TRAIN:]]
        tally.untaught += [(w, model.stream(q, **options)) for w, qs in untaught.items() for q in qs]
        for left in taught:   # each action left out of the references in turn
            rest = Model.fit({a: d for a, d in training.items() if a != left}, accept, floor=floor)
            tally.untaught += [(f"{left} left out", rest.stream(q, **options))
                               for q in taught[left][TRAIN:]]
    return tally


def run_real(accept: float, features=None, floor: float = FLOOR, **options) -> Tally:
    demos = {a: [d.select(features) if features else d for d in load_xgnitive(a, "teo/rightArm")]
             for a in XGNITIVE_ACTIONS}
    tally = Tally()
    for action, trajs in demos.items():
        for k, query in enumerate(trajs):
            training = {a: [d for i, d in enumerate(ds) if not (a == action and i == k)]
                        for a, ds in demos.items()}
            model = Model.fit(training, accept, XGNITIVE_INTERVALS, floor)
            tally.taught.append((action, model.stream(query, **options)))
    for left in demos:     # each action's demonstrations against the other alone
        model = Model.fit({a: ds for a, ds in demos.items() if a != left}, accept,
                          XGNITIVE_INTERVALS, floor)
        tally.untaught += [(f"{left} not taught", model.stream(q, **options)) for q in demos[left]]
    return tally


def row(name: str, tally: Tally) -> str:
    decided = tally.decided()
    median = f"{statistics.median(decided):.2f}" if decided else "-"
    acc = " | ".join(f"{100 * tally.accuracy(f):.0f} %" for f in FRACTIONS)
    return (f"| {name} | {acc} | {100 * tally.first_right():.0f} % | {median} "
            f"({len(decided)}/{len(tally.taught)}) | {100 * tally.false_rejection():.0f} % "
            f"({len(tally.taught)}) | {100 * tally.false_acceptance():.0f} % ({len(tally.untaught)}) | "
            f"{' / '.join(f'{100 * tally.untaught_none(f):.0f}' for f in (0.5, 0.75))} % | "
            f"{100 * tally.untaught_decided():.0f} % |")


HEAD = ("| setting | 25 % | 50 % | 75 % | 100 % | first decisions right | decided at, median "
        "(decided) | false rejection (taught) | false acceptance (not taught) | not taught: none "
        "at 50 / 75 % | not taught: an action decided |\n|---|---|---|---|---|---|---|---|---|---|---|")


def plot(sets: dict, path: Path, **options) -> None:
    """One query of each built-in action unfolding: each action's open-end D
    (solid while the action accepts the prefix, thin and dotted while a
    feature is beyond its threshold), the label over time as a strip, the
    decision as a dashed line."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    taught, _ = sets[min(sets)]
    model = Model.fit({a: d[:TRAIN] for a, d in taught.items()}, options.pop("accept"))
    colours = dict(zip(list(taught) + [NONE, "undecided"],
                       ["tab:blue", "tab:orange", "tab:green", "tab:red", "black", "0.85"]))
    fig, axes = plt.subplots(1, len(taught), figsize=(4.2 * len(taught), 3.6))
    for ax, (action, demos) in zip(axes, taught.items()):
        query = demos[TRAIN]
        recognizer = model.recognizer(query, **options)
        result = stream(model.scaler.transform(query), recognizer)
        t = np.array([s.time for s in recognizer.history])
        top = max(max(s.scores.values()) for s in recognizer.history)
        for other in taught:
            d = np.array([s.scores[other] for s in recognizer.history])
            accepted = np.array([bool(np.all(s.moved[other] <= recognizer.thresholds[other]))
                                 for s in recognizer.history])
            ax.plot(t, np.where(accepted, d, np.nan), color=colours[other], lw=2.2 if other == action else 1.4,
                    label=other)
            ax.plot(t, np.where(accepted, np.nan, d), color=colours[other], lw=0.8, ls=":")
        strip = -0.08 * top
        for k, state in enumerate(recognizer.history[:-1]):
            ax.plot(t[k:k + 2], [strip, strip], color=colours[state.label], lw=6, solid_capstyle="butt")
        if recognizer.decision is not None:
            label, frames, when = recognizer.decision
            ax.axvline(when, color="k", ls="--", lw=1)
            ax.text(when, 0.92 * top, f" decided {label}\n at {when:.1f} s ({100 * frames / len(query):.0f} %)",
                    fontsize=8, va="top")
        ax.set_title(f"a {action} query: {result.label} at the end", fontsize=10)
        ax.set_xlabel("seconds (strip: the label; grey undecided)")
        ax.set_ylim(2 * strip, 1.05 * top)
    axes[0].set_ylabel("open-end D of the prefix (standardized)")
    axes[0].legend(fontsize=8, loc="center right")
    fig.suptitle(f"Online recognition as a query unfolds (cgda-gym {cg.__version__}, simulated, seed "
                 f"{min(sets)}, all eight features; dotted: beyond the action's acceptance)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(9)))
    parser.add_argument("--out", type=Path, help="write scores-over-time.png here")
    parser.add_argument("--quick", action="store_true", help="the defaults only")
    args = parser.parse_args(argv)
    default = {"accept": ACCEPT, "gap": GAP, "hold": HOLD, "alignment": "open-end", "speed": SPEED}
    settings = [(f"**defaults** (open-end, speed {SPEED}, accept {ACCEPT}, floor {FLOOR}, gap {GAP}, "
                 f"hold {HOLD} s)",
                 default)]
    if not args.quick:
        settings += [("alignment whole", {**default, "alignment": "whole"})]
        settings += [(f"speed {v}", {**default, "speed": v}) for v in (None, 1.0, 3.0)]
        settings += [(f"accept {a}", {**default, "accept": a}) for a in (2.0, 3.0, 5.0)]
        settings += [(f"floor {f}", {**default, "floor": f}) for f in (0.0, 0.05, 0.2)]
        settings += [(f"gap {g}", {**default, "gap": g}) for g in (0.0, 0.05, 0.1, 0.3)]
        settings += [(f"hold {h} s", {**default, "hold": h}) for h in (0.0, 0.25, 1.0)]
    seeds = " ".join(map(str, args.seeds))
    for title, features, chosen in (("all eight features (Table II)", FEATURES, settings),
                                    ("x, y, z (Table III)", ("x", "y", "z"), settings[:1])):
        sets = {seed: simulated_set(seed, features) for seed in args.seeds}
        print(f"## Simulated, {title}, standardized (cgda-gym {cg.__version__}, seeds {seeds})\n")
        print(HEAD)
        for name, options in chosen:
            print(row(name, run_simulated(sets, **options)), flush=True)
        print()
        if args.out is not None and features == FEATURES:
            args.out.mkdir(parents=True, exist_ok=True)
            plot(sets, args.out / "scores-over-time.png", **dict(default))
    for title, features, chosen in (("the right arm's x, y, z", ("x", "y", "z"), settings),
                                    ("the right arm's seven columns", None, settings[:1])):
        print(f"## Real: xgnitive ICRA 2018, {title}, standardized, leave-one-out\n")
        print(HEAD)
        for name, options in chosen:
            print(row(name, run_real(features=features, **options)), flush=True)
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
