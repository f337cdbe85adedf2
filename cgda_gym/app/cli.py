"""The ``cgda`` command line.

    cgda generalize FILES... -o OUT.npz [--plot FIG.png]
    cgda recognize --reference NAME=FILE[,FILE...] ... QUERY...
    cgda loo [--dataset DIR]          leave-one-out on the real xgnitive demos
    cgda demos --action wax -n 7 --seed 0 -o DIR [--arm]
    cgda demo-recognition --seeds 0 1 2   the paper's Tables II and III (--arm: IV beside II)
    cgda execute --action wax --agent ga --seed 0 [--max-evals N] [--workers K] [--out DIR]
    cgda execute --resume DIR
    cgda bench --preset smoke | --config FILE.toml [--dry-run]   many runs, resumable, and a report

Bad input ends with one line ``cgda COMMAND: error: ...`` naming the file,
line and column or the argument at fault, and exit status 2; Ctrl-C with one
line (and, for a run, how to resume it) and status 130.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from ..validation import check_int, printable
from .naming import command_line

__all__ = ["main"]

#: The most repetitions ``cgda demos`` and ``cgda demo-recognition`` record per action.
MAX_DEMOS = 1000
#: Exit status after Ctrl-C (128 + SIGINT), as shells report it.
INTERRUPTED = 130


def _integer(minimum: int, maximum: int | None = None):
    """An argparse type: an integer within [minimum, maximum], else a message saying the range."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        return check_int(value, "", minimum, maximum, error=argparse.ArgumentTypeError)
    return parse


def _number(above: float | None = None):
    """An argparse type: a finite number (greater than ``above`` if given),
    else a message saying what was expected."""
    import math

    wanted = "a finite number" if above is None else f"a finite number > {above:g}"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not math.isfinite(value) or (above is not None and not value > above):
            raise argparse.ArgumentTypeError(f"expected {wanted}, got {text!r}")
        return value
    return parse


#: cgda select's normalizations (cgda_gym.core.selection.NORMALIZATIONS; a test keeps them equal)
NORMALIZATIONS = ("none", "minmax", "standardize", "whole")
#: the acceptance thresholds' default factor (cgda_gym.core.online.ACCEPT; a test keeps them equal)
ACCEPT_DEFAULT = 4.0


def _columns(text: str | None):
    """'2,3,4' -> [2, 3, 4]; 'x,y' -> ['x', 'y']; None -> None."""
    if text is None:
        return None
    items = [s.strip() for s in text.split(",") if s.strip()]
    return [int(s) if s.lstrip("-").isdigit() else s for s in items]


def _add_load_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("reading trajectory files")
    g.add_argument("--time-column", help="index or header name of the time column "
                   "(default: the column named time, else 0)")
    g.add_argument("--columns", help="comma-separated indices or names of the feature "
                   "columns (default: all but time)")
    g.add_argument("--names", help="comma-separated names for the feature columns")


def _add_generalize_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("generalization")
    g.add_argument("--interval", type=float, default=None,
                   help="seconds per interval; K = mean duration / interval (default 1)")
    g.add_argument("--n-intervals", type=int, help="the number of intervals K itself")
    g.add_argument("--kernel", default=None, help="radial basis function (default linear)")
    g.add_argument("--anchor-ends", action="store_true",
                   help="start and end at the demonstrations' mean first and last frames (beyond "
                        "the paper; the shipped references do; default: the paper's clamped ends)")


def _load(paths, args):
    from ..core.trajectory import FeatureTrajectory

    time_column = _columns(args.time_column)
    names = None
    if args.names is not None:
        names = [n.strip() for n in args.names.split(",")]
        if not all(names):
            raise ValueError(f"--names {args.names!r}: give a name for every feature column, "
                             "separated by commas (e.g. --names x,y,z)")
    return [FeatureTrajectory.load(p, time_column=time_column[0] if time_column else None,
                                   columns=_columns(args.columns), names=names)
            for p in paths]


def _generalize(demos, args):
    """Generalize with the command line's options; K is bounded by the samples
    there are (more intervals than samples leave some empty)."""
    from ..core.generalization import check_intervals, generalize, n_intervals_for

    if not demos:
        raise ValueError("generalize needs at least one demonstration")
    from ..core.feature_space import check_same_units

    check_same_units(demos)
    interval = _interval(args)
    if args.n_intervals is not None:
        k, option = args.n_intervals, f"--n-intervals {args.n_intervals}"
    else:
        k = n_intervals_for([d.duration for d in demos], interval)
        shown = k if k < 10 ** 9 else f"{float(k):.3g}"
        option = f"--interval {interval:g} (K = mean duration / interval = {shown})"
    samples = sum(len(d) for d in demos)
    if k > samples:
        raise ValueError(f"{option}: more intervals than the {samples} samples of the "
                         f"demonstrations; K must be at most {samples}")
    try:
        check_intervals(k)
    except ValueError as err:
        raise ValueError(f"{option}: {err}") from None
    return generalize(demos, n_intervals=k, kernel=args.kernel or "linear", anchor_ends=args.anchor_ends)


def _repeated(items) -> list:
    """The files that ``items`` names more than once (by their real path), sorted."""
    real = [os.path.realpath(item) for item in items]
    return sorted({item for item, path in zip(items, real) if real.count(path) > 1})


def _once(files, command: str) -> None:
    """ValueError naming the demonstrations given twice (a repetition would count twice)."""
    twice = _repeated(list(files))
    if twice:
        raise ValueError(f"cgda {command}: {', '.join(map(str, twice))} given more than once; give each "
                         "demonstration once")


def _check_feature_list(text: str | None, otherwise: str) -> None:
    """ValueError unless ``--features`` (``text``; None: not given) names a feature between every comma."""
    if text is not None and not all(f.strip() for f in text.split(",")):
        raise ValueError(f"--features {text!r}: give the features to compare, separated by commas "
                         f"(e.g. --features x,y,z), {otherwise}")


def _interval(args) -> float:
    """--interval (default 1 s); ValueError if --n-intervals is given too (one would be ignored)."""
    if args.interval is not None and args.n_intervals is not None:
        raise ValueError(f"--interval {args.interval:g} and --n-intervals {args.n_intervals}: give one "
                         "(K is the number of intervals, or the mean duration over the interval)")
    return 1.0 if args.interval is None else args.interval


def _generalize_options(args) -> dict:
    """The command line's generalization options, for leave-one-out's sets of
    demonstrations: K as --n-intervals gives it, else from each set's mean
    duration and --interval."""
    interval = _interval(args)
    k = {"n_intervals": args.n_intervals} if args.n_intervals is not None else {"interval": interval}
    return {**k, "kernel": args.kernel or "linear", "anchor_ends": args.anchor_ends}


def _check_output(path: str, option: str, suffixes, what: str, usual: str) -> None:
    """ValueError naming ``option`` unless ``path`` can be a file of one of
    ``suffixes`` (checked before any work, so nothing is written in vain)."""
    if Path(path).is_dir():
        raise ValueError(f"{option} {path}: is a folder; give the path of the {what} file to write")
    if Path(path).suffix.lower() not in suffixes:
        raise ValueError(f"{option} {path}: a {what} is written as {', '.join(sorted(suffixes))}; "
                         f"give a path ending in one of these, e.g. {usual}")


def _figure_suffixes() -> set[str]:
    """The suffixes of the figure files matplotlib writes (.png, .pdf, .svg, ...)."""
    from matplotlib.backend_bases import FigureCanvasBase

    return {f".{suffix}" for suffix in FigureCanvasBase.get_supported_filetypes()}


def cmd_generalize(args) -> int:
    from .outputs import Outputs

    outputs = Outputs("cgda generalize", args.files, overwrite=args.overwrite)
    _check_output(args.output, "-o", {".npz"}, "generalization", "g.npz")
    outputs.claim(args.output, "-o")
    if args.plot:
        _check_output(args.plot, "--plot", _figure_suffixes(), "figure", "g.png")
        outputs.claim(args.plot, "--plot")
    _once(args.files, "generalize")
    demos = _load(args.files, args)
    gen = _generalize(demos, args)
    writes = [(args.output, gen.save)]
    if args.plot:
        from .plotting import plot_generalization
        writes.append((args.plot, lambda path: plot_generalization(gen, demos, path,
                                                                   title=Path(args.output).stem)))
    outputs.write_all(writes)   # both or neither
    print(f"{gen} from {len(demos)} demonstrations -> {args.output}")
    if args.plot:
        print(f"plot -> {args.plot}")
    return 0


def cmd_select(args) -> int:
    """``cgda select``: which features and demonstrations are consistent (the
    lab's Dissimilarity Mapping Filtering)."""
    from ..core.selection import ALPHA, select

    from .outputs import Outputs

    outputs = Outputs("cgda select", args.files, overwrite=args.overwrite)
    if args.plot:
        _check_output(args.plot, "--plot", _figure_suffixes(), "figure", "selection.png")
        outputs.claim(args.plot, "--plot")
    if bool(args.files) == bool(args.xgnitive):
        raise ValueError("cgda select takes demonstration FILEs or --xgnitive ACTION:SENSOR, one of them")
    if args.dataset is not None and not args.xgnitive:
        raise ValueError("--dataset names the folder of --xgnitive's recordings: give --xgnitive too")
    alpha = ALPHA if args.alpha is None else args.alpha
    if args.xgnitive:
        from ..core.datasets import load_xgnitive

        action, sep, sensor = args.xgnitive.partition(":")
        if not sep:
            raise ValueError(f"--xgnitive {args.xgnitive!r}: expected ACTION:SENSOR, e.g. iron:teo/rightArm")
        demos = load_xgnitive(action, sensor, args.dataset)
        where = f"xgnitive {action} {sensor}"
    else:
        _once(args.files, "select")
        demos = _load(args.files, args)
        where = f"{len(demos)} demonstrations"
    result = select(demos, alpha=alpha, normalization=args.normalize)
    if args.plot:
        from .plotting import plot_selection
        outputs.write(args.plot, lambda path: plot_selection(
            result, path, title=f"{where}: normalization {args.normalize}, alpha {alpha:g}"))
    if args.json:
        print(json.dumps(result.to_dict()))
        return 0
    print(f"{where}, normalization {args.normalize}: a z-score above {alpha:g} is dropped")
    for name, d, z, kept in zip(result.names, result.feature_dissimilarity, result.feature_z,
                                result.feature_kept):
        print(f"  feature {name:<16} dissimilarity {d:<12.6g} z {z:+.2f}  {'kept' if kept else 'DROPPED'}")
    for source, d, z, kept in zip(result.sources, result.demo_dissimilarity, result.demo_z,
                                  result.demo_kept):
        print(f"  demonstration {source}: dissimilarity {d:.4f} z {z:+.2f}  {'kept' if kept else 'DROPPED'}")
    if args.plot:
        print(f"plot -> {args.plot}")
    return 0


#: The longest demonstration cgda spec takes, seconds (an hour: longer, the times are not seconds).
MAX_DEMONSTRATION_S = 3600.0
#: How much longer or shorter than the others a held-out repetition may last.
SAME_ACTION_SPAN = 3.0


def cmd_spec(args) -> int:
    """``cgda spec``: an action spec file from demonstration files, one of
    them held out as the yardstick, checked against the scene."""
    import gymnasium as gym
    import numpy as np

    from ..core.feature_space import check_metres
    from ..task.checks import check_start
    from ..task.spec import DEFAULT_JOINTS, ActionSpec

    _check_output(args.output, "-o", {".toml", ".json"}, "action spec", "push.toml")
    output = Path(args.output)
    name = output.stem
    _once(args.files, "spec")
    _check_feature_list(args.features, "auto, or leave the option out for all of them")
    auto = args.features == "auto"
    if not auto and (args.alpha is not None or args.normalize is not None):
        raise ValueError("--alpha and --normalize are for --features auto (cgda select's): give "
                         "--features auto, or leave them out")
    held = args.held_out if args.held_out is not None else args.files[-1]
    train = [f for f in args.files if f != held]
    if len(train) < 2:
        raise ValueError(f"cgda spec: {len(train)} demonstration(s) besides the held-out {held}; give at "
                         "least two to generalize and one more to hold out")
    from .outputs import Outputs

    outputs = Outputs("cgda spec", args.files, overwrite=args.overwrite)
    writes = [output, output.with_name(f"{name}-reference.npz"), output.with_name(f"{name}-held-out.npz")]
    for write in writes:
        outputs.claim(write, "-o")
    demos = _load(train, args)
    human = _load([held], args)[0]
    for path, demo in zip([*train, held], [*demos, human]):
        check_metres(demo.values, demo.names, f"{path}")
        if demo.duration > MAX_DEMONSTRATION_S:
            raise ValueError(f"{path}: lasts {demo.duration:g} s; times are seconds (milliseconds? "
                             "divide the time column by 1000)")
    typical = float(np.median([d.duration for d in demos]))
    if not typical / SAME_ACTION_SPAN <= human.duration <= typical * SAME_ACTION_SPAN:
        unit = " (milliseconds? divide its time column by 1000)" if human.duration > 100 * typical else ""
        raise ValueError(f"--held-out {held}: lasts {human.duration:g} s, the other demonstrations "
                         f"{typical:g} s (median): not a repetition of the same action in the same "
                         f"time unit{unit}")
    description = ""
    if auto:    # the lab's selection picks the features and the demonstrations
        demos, features, description = _auto_features(demos, args)
    reference = _generalize(demos, args)
    if not auto:
        features = tuple(args.features.split(",")) if args.features else tuple(reference.names)
    joints = tuple(args.joints.split(",")) if args.joints else DEFAULT_JOINTS
    try:
        spec = ActionSpec(name=name, reference=reference, features=features, held_out=human, joints=joints,
                          description=description)
    except ValueError as err:
        raise ValueError(f"-o {args.output}: the action is named after the file ({name!r}): {err}") from None
    env = gym.make("CGDA-v0", action=spec)
    try:
        check_start(spec, env.reset(seed=0)[1]["features"], env.unwrapped.features, env.unwrapped.judge)
    finally:
        env.close()
    path = spec.save(output)
    outputs.record(writes)
    if description:
        print(description)
    print(f"{name}: {reference} from {len(demos)} demonstrations, {held} held out -> {path}")
    print(f"execute it: cgda execute --action {path} --agent cmaes --until human-level")
    return 0


def _auto_features(demos: list, args) -> tuple[list, tuple, str]:
    """``--features auto``: the demonstrations and features that the lab's
    selection keeps (at --alpha, after --normalize), and a line saying what
    it dropped and why (the spec's description records it)."""
    from ..core.selection import ALPHA, select

    alpha = ALPHA if args.alpha is None else args.alpha
    normalize = args.normalize or "none"
    result = select(demos, alpha=alpha, normalization=normalize)
    kept = [demos[i] for i in result.demonstrations]
    if len(kept) < 2:
        raise ValueError(f"--features auto: the selection keeps {len(kept)} of the {len(demos)} "
                         "demonstrations; give more, or a larger --alpha")
    drops = [f"{n} (z {z:+.2f})" for n, z, k in zip(result.names, result.feature_z, result.feature_kept)
             if not k]
    gone = [f"{Path(s).name} (z {z:+.2f})" for s, z, k in zip(result.sources, result.demo_z,
                                                               result.demo_kept) if not k]
    line = (f"features by cgda select (alpha {alpha:g}, normalization {normalize}): "
            f"kept {', '.join(result.features)}; dropped {', '.join(drops) or 'none'}; "
            f"demonstrations dropped {', '.join(gone) or 'none'} (a z-score of the dissimilarity "
            "above alpha)")
    return kept, result.features, line


def _reference(spec: str, args):
    """ACTION (a registered action's name or a spec file) or NAME=FILE[,FILE...]:
    a saved generalization (.npz holding points) or demonstrations to generalize.
    Returns (name, generalization, the demonstrations or None)."""
    from ..core.generalization import Generalization

    name, sep, files = spec.partition("=")
    if not sep:
        from ..task.spec import get_action
        action = get_action(spec)  # an action by name, or its spec file
        return action.name, action.generalization, None
    if not name or not files:
        raise ValueError(f"--reference {spec!r}: expected ACTION or NAME=FILE[,FILE...]")
    paths = [f for f in files.split(",") if f]
    _once(paths, f"recognize --reference {name}=...")
    if len(paths) == 1 and paths[0].endswith(".npz") and _holds_points(paths[0]):
        return name, Generalization.load(paths[0]), None
    demos = _load(paths, args)
    return name, _generalize(demos, args), demos


def _holds_points(path: str) -> bool:
    """True if the .npz at ``path`` looks like a saved Generalization (it has
    ``points``), or is no readable archive at all: then Generalization.load
    says what is wrong with it, naming the file."""
    import zipfile

    if not Path(path).is_file():
        return False  # the trajectory loader names the missing file
    try:
        with zipfile.ZipFile(path) as archive:
            return "points.npy" in archive.namelist()
    except (zipfile.BadZipFile, OSError, ValueError):
        return True


def cmd_recognize(args) -> int:
    from ..core.recognition import confusion_table

    refs, demos = {}, {}
    for spec in args.reference:
        name, reference, shown = _reference(spec, args)
        if name in refs:
            raise ValueError(f"--reference {spec!r}: an action named {name!r} is given twice; "
                             "give each action once (NAME=FILE,FILE,... for several files)")
        refs[name], demos[name] = reference, shown
    given = [option for option, value in (("--interval", args.interval), ("--n-intervals", args.n_intervals),
                                          ("--kernel", args.kernel), ("--anchor-ends", args.anchor_ends or None))
             if value is not None]
    if given and all(shown is None for shown in demos.values()):
        raise ValueError(f"{', '.join(given)}: for references given as demonstrations "
                         "(--reference NAME=FILE,FILE,...), which are generalized here; every "
                         "reference here is already generalized: leave the option out")
    queries = _load(args.queries, args)
    _check_feature_list(args.features, "or leave the option out for all of them")
    features = args.features.split(",") if args.features else None
    for query in queries:
        for name, reference in refs.items():
            _check_same_features(query, name, reference, features)
    if args.accept is not None and not args.open_set:
        raise ValueError("--accept scales the acceptance thresholds of --open-set: give --open-set, "
                         "or leave --accept out")
    if args.online or args.open_set:
        return _recognize_open(refs, demos, queries, features, args)
    table = confusion_table([(None, q) for q in queries], refs,
                            features=features, window=args.window)
    if args.json:
        print(json.dumps({"queries": [
            {"source": q.source, "label": label, "scores": dict(zip(table.columns, map(float, row)))}
            for q, label, row in zip(queries, table.predicted, table.scores)]}))
        return 0
    for row, label in zip(table.rows, table.predicted):
        print(f"{row}: {label}")
    print()
    print(table.format())
    return 0


def _recognize_open(refs: dict, demos: dict, queries: list, features, args) -> int:
    """``cgda recognize --online`` and ``--open-set``: each query fed frame by
    frame (online) or whole; open-set with each action's acceptance thresholds."""
    if args.window is not None:
        raise ValueError("--window is for whole-query recognition; --online and --open-set align "
                         "without a band")
    names = features or list(next(iter(refs.values())).names)
    refs = {a: r.select(names) for a, r in refs.items()}
    queries = [q.select(names) for q in queries]
    longest = max(r.duration for r in refs.values())
    for query in queries:
        if query.duration > min(MAX_DEMONSTRATION_S, 100 * longest):
            raise ValueError(f"{query.source}: lasts {query.duration:g} s, the references at most "
                             f"{longest:g} s; times are seconds (milliseconds? divide the time column "
                             "by 1000)")
    thresholds, shown = _open_set_thresholds(refs, demos, names, args) if args.open_set else (None, {})
    out = [_recognized(query, refs, thresholds, args) for query in queries]
    if args.json:
        print(json.dumps({"queries": out, "thresholds": None if thresholds is None else
                          {a: dict(zip(names, map(float, t))) for a, t in thresholds.items()}}))
        return 0
    if args.open_set:
        for action in refs:
            print(f"{action}: accepts a query whose every feature's displacement is within "
                  f"{args.accept or ACCEPT_DEFAULT:g} times the largest leave-one-out D over its "
                  f"{len(shown[action])} demonstrations (and a small floor)")
        print()
    for item in out:
        line = f"{item['source']}: {item['label']}"
        if args.online:
            decided = ("never decided" if item["decided_at"] is None else
                       f"decided {item['decision']} at {100 * item['decided_at']:.0f} %")
            labels = ", ".join(f"{label} at {float(f):.0%}" for f, label in item["labels_at"].items())
            line += f" ({decided}; {labels})"
        print(line)
    return 0


def _open_set_thresholds(refs: dict, demos: dict, names, args):
    """(each action's acceptance thresholds from its demonstrations, the
    demonstrations), for --open-set."""
    from ..core.online import acceptance_thresholds

    for action, given in demos.items():
        twice = _repeated([d.source for d in given or ()])
        if twice:
            raise ValueError(f"--reference {action!r}: {twice[0]} is given twice; its thresholds come "
                             "from how its demonstrations differ: give each file once")
    shown = {a: [d.select(names) for d in demos[a]] for a in refs if demos[a] is not None}
    few = [a for a in refs if len(shown.get(a, ())) < 2]
    if few:
        raise ValueError(f"--reference {few[0]!r}: --open-set sets each action's acceptance thresholds "
                         "from its demonstrations (leave-one-out): give it as NAME=FILE,FILE,... with 2 "
                         "or more demonstrations, not a saved generalization or an action's name")
    accept = ACCEPT_DEFAULT if args.accept is None else args.accept
    return acceptance_thresholds(shown, accept=accept, **_generalize_options(args)), shown


def _recognized(query, refs: dict, thresholds, args) -> dict:
    """One query's entry of ``cgda recognize --online/--open-set``."""
    import numpy as np

    from ..core.online import StreamingRecognizer, recognize_open, stream

    if not args.online:
        label, scores = recognize_open(query, refs, thresholds)
        return {"source": query.source, "label": label, "scores": scores}
    rate = 1.0 / float(np.median(np.diff(query.times)))
    recognizer = StreamingRecognizer(refs, rate=rate, thresholds=thresholds, open_set=args.open_set)
    try:
        result = stream(query, recognizer)
    except ValueError as err:
        raise ValueError(f"{query.source}: {err}") from None
    return {"source": query.source, "label": result.label, "decided_at": result.decided_at,
            "decision": result.decision,
            "labels_at": {f: result.label_at(float(f)) for f in ("0.25", "0.5", "0.75", "1.0")},
            "scores": result.scores}


def _check_same_features(query, name: str, reference, features) -> None:
    """ValueError naming the query's file unless it and the reference have the
    features compared (all of them, in order, without ``--features``)."""
    wanted = list(features) if features else list(reference.names)
    missing = [f for f in wanted if f not in query.names]
    if not features and list(query.names) != wanted or missing:
        shared = [f for f in query.names if f in reference.names]
        hint = (f"compare the ones they share with --features {','.join(shared)}" if shared else
                "they share none: is it a recording of the same sensor?")
        raise ValueError(f"{query.source}: its features {list(query.names)} are not the "
                         f"{'features ' + str(wanted) + ' of' if features else 'features of'} the "
                         f"reference {name!r} ({list(reference.names)}): {hint}")


def cmd_loo(args) -> int:
    from ..core.datasets import XGNITIVE_ACTIONS, XGNITIVE_INTERVALS, load_xgnitive
    from ..core.recognition import leave_one_out

    setups = [("teo/rightArm", ["x", "y", "z"]), ("teo/rightArm", None), ("jr3", None)]
    if args.features and not args.sensor:
        raise ValueError("--features picks columns of --sensor's recordings: give --sensor too "
                         "(without either, cgda loo runs its three set-ups)")
    if args.sensor:
        setups = [(args.sensor, args.features.split(",") if args.features else None)]
    summary = []
    for sensor, features in setups:
        demos = {a: load_xgnitive(a, sensor, args.dataset) for a in XGNITIVE_ACTIONS}
        what = f"{sensor} [{','.join(features) if features else 'all columns'}]"
        for scale in (False, True):
            title = f"Leave-one-out recognition, {what}, {'standardized' if scale else 'raw'} features"
            table = leave_one_out(demos, features=features, scale=scale,
                                  interval=XGNITIVE_INTERVALS, title=title)
            print(table.format(), end="\n\n")
            summary.append((what, "standardized" if scale else "raw",
                            f"{int(table.correct.sum())}/{len(table.rows)}"))
    print("summary (correct / held-out demonstrations):")
    for what, scaling, acc in summary:
        print(f"  {what:<32} {scaling:<13} {acc}")
    return 0


def _resolution(text: str) -> tuple[int, int]:
    width, sep, height = text.lower().partition("x")
    if not sep or not width.isdigit() or not height.isdigit():
        raise argparse.ArgumentTypeError(f"resolution {text!r}: expected WIDTHxHEIGHT, e.g. 160x120")
    return int(width), int(height)


def _camera_kwargs(args) -> dict:
    from ..world.camera import KinectNoise
    width, height = args.resolution
    return {"width": width, "height": height, "backend": args.backend,
            "noise": KinectNoise() if args.noise else None}


def _add_camera_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("camera")
    g.add_argument("--backend", default="raycast", choices=("raycast", "opengl"))
    g.add_argument("--resolution", type=_resolution, default=(160, 120), help="WIDTHxHEIGHT (default 160x120)")
    g.add_argument("--noise", action="store_true", help="Kinect-like depth noise")


def cmd_demos(args) -> int:
    from ..task.demos import record_arm_demos, record_demos
    from ..core.generalization import generalize
    from .plotting import plot_generalization

    from ..task.spec import get_action
    from .outputs import Outputs

    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise ValueError(f"-o {out}: is a file; give the folder to write the demonstrations into")
    outputs = Outputs("cgda demos", overwrite=args.overwrite)
    name = get_action(args.action).name
    for k in range(1, args.n + 1):
        outputs.claim(out / f"{name}-{k}.csv", "-o")
        if args.arm:
            outputs.claim(out / f"{name}-{k}-arm.csv", "-o")
    figure = outputs.claim(out / f"{name}.png", "-o")
    arm_figure = outputs.claim(out / f"{name}-arm.png", "-o") if args.arm else None
    if args.arm:
        recorded = record_arm_demos(args.action, args.n, args.seed, **_camera_kwargs(args))
    else:
        recorded = [(demo, None) for demo in record_demos(args.action, args.n, args.seed,
                                                          **_camera_kwargs(args))]
    for demo, arm in recorded:
        path = outputs.write(out / f"{demo.source}.csv", demo.save)
        beside = ""
        if arm is not None:
            beside = f", the arm's -> {outputs.write(out / f'{arm.source}.csv', arm.save).name}"
        print(f"{path}: {len(demo)} frames over {demo.duration:.2f} s{beside}")
    demos = [demo for demo, _ in recorded]
    outputs.write(figure, lambda path: plot_generalization(
        generalize(demos), demos, path, title=f"{args.action}: {args.n} demonstrations (seed {args.seed})"))
    print(f"plot -> {figure}")
    if args.arm:
        arms = [arm for _, arm in recorded]
        outputs.write(arm_figure, lambda path: plot_generalization(
            generalize(arms), arms, path,
            title=f"{args.action}: the arm's points in {args.n} demonstrations (seed {args.seed})"))
        print(f"plot -> {arm_figure}")
    return 0


def _table_name(title: str) -> str:
    """A table's title up to its first comma outside parentheses:
    "Table III (x, y, z), raw features, seed 0" -> "Table III (x, y, z)"."""
    depth = 0
    for i, char in enumerate(title):
        depth += {"(": 1, ")": -1}.get(char, 0)
        if char == "," and depth == 0:
            return title[:i]
    return title


def cmd_demo_recognition(args) -> int:
    import numpy as np

    from .experiments import recognition_tables

    summary = []
    scales = (False, True)
    for seed in args.seeds:
        recognized = recognition_tables(seed, n=args.n, spatial=args.spatial, arm=args.arm,
                                        scales=scales, **_camera_kwargs(args))
        for scale, tables in zip(scales, recognized):
            for table in tables:
                print(table.format(), end="\n\n")
                summary.append((_table_name(table.title), "standardized" if scale else "raw",
                                seed, int(table.correct.sum()), len(table.rows),
                                float(np.min(table.margins))))
    print("summary (recognized / actions, smallest margin = second-best D / best D):")
    for name, scaling, seed, right, total, margin in summary:
        print(f"  {name:<24} {scaling:<13} seed {seed}: {right}/{total}, margin {margin:.2f}")
    return 0


def cmd_execute(args) -> int:
    from .config import RunConfig
    from ..task.judge import verdict_of
    from .options import key_values, with_robot, with_variant
    from .run import CHECKPOINT, RESULT, resume, run

    given = sorted(getattr(args, "given", set()) | ({"overwrite"} if args.overwrite else set()))
    if args.resume is not None:
        if not args.resume.strip():
            raise ValueError("--resume needs a folder: the output folder of the run to continue")
        others = [name for name in given if name != "max_evals"]
        if others:
            flags = ", ".join("--" + name.replace("_", "-") for name in others)
            raise ValueError(f"--resume {args.resume} continues that run with the settings in its "
                             f"run.json; it takes no other run options but a larger --max-evals "
                             f"(got {flags}): to change them, start a new run with --out")
        where = Path(args.resume)
    else:
        settings = {name: getattr(args, name) for name in _EXECUTE_FIELDS}
        config = RunConfig(**settings, agent_options=key_values(args.agent_option, "--agent-option"),
                           env=with_robot(with_variant(key_values(args.env, "--env"), args.variant),
                                          args.robot))
        where = config.out_dir
    extend = args.max_evals if args.resume is not None and "max_evals" in given else None
    stored = (where / RESULT).read_bytes() if (where / RESULT).is_file() and not args.overwrite else None
    try:
        result = resume(where, max_evals=extend) if args.resume is not None \
            else run(config, overwrite=args.overwrite)
    except KeyboardInterrupt:
        _quiet_interrupt()
        hint = f"; continue with: cgda execute --resume {where}" if (where / CHECKPOINT).is_file() else ""
        print(f"\ninterrupted{hint}", file=sys.stderr)
        return INTERRUPTED
    human = result["reference_discrepancy"]
    budget = result.get("stop", {}).get("max_evaluations", "")  # "40 (the next batch ... ; 28 run)"
    short = f" of {budget[:budget.index(' (')]} ({budget[budget.index('(') + 1:budget.index(';')]})" \
        if "(" in budget else ""
    score = result["score"]
    source = (score["human"] or {}).get("source", "held-out repetition")
    # (standard output escapes control characters: _Printable)
    print(f"{result['action']} by {result['agent']} (seed {result['seed']}): "
          f"{result['objective']} objective{_cost_label(result)} {result['best_objective']:.5g} "
          f"after {result['evaluations']} evaluations{short}{_start_note(result)}, "
          f"{result['wall_time_s']:.1f} s; "
          f"D = {result['best_discrepancy']:.5g}"
          + (f", the human's ({source}) {human:.5g}" if human else
             " (the action has no held-out repetition and no recorded spread)"))
    print(_measures(score))
    # recomputed from the numbers: a stored result's text is data, never display
    verdict = verdict_of(None if score["human"] is None else score["ratios"])
    print(verdict + ("" if score["human"] is None or not score["above_human"] else _advice(result, where)))
    if stored is not None and (where / RESULT).is_file() and (where / RESULT).read_bytes() == stored:
        print(f"(this run had finished: its {RESULT} reported, nothing run again; "
              "--overwrite runs it again)")
    print(f"results, plots -> {where}")
    return 0


def _start_note(result: dict) -> str:
    """`` from the replay (2 more episodes chose the start)``: where the search began."""
    start = result.get("start") or {}
    if not start or start.get("source") is None:
        return ""
    chose = start.get("episodes") or 0
    where = {"replay": "the replayed demonstration", "home": "the home pose"}.get(start["source"], start["source"])
    return f" from {where}" + (f" ({chose} more episodes chose it)" if chose else "")


def _quiet_interrupt() -> None:
    """After a first Ctrl-C, ignore further ones: the one line is all that is printed."""
    import signal

    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread
        pass


class _Given(argparse.Action):
    """Stores an option's value and notes that it was given (``--resume``
    refuses run options given beside it, even at their defaults)."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, self.const if self.nargs == 0 else values)
        namespace.given = getattr(namespace, "given", set()) | {self.dest}


class _GivenAppend(argparse.Action):
    """Appends an option's value (KEY=VALUE options, repeated) and notes that it was given."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, [*(getattr(namespace, self.dest, None) or []), values])
        namespace.given = getattr(namespace, "given", set()) | {self.dest}


#: RunConfig fields that are plain command-line options of cgda execute.
_EXECUTE_FIELDS = ("action", "agent", "seed", "max_evals", "batch", "workers", "backend",
                   "ray_address", "out", "video", "init", "until")


def cmd_robots(args) -> int:
    """``cgda robots [FILE ...]``: the built-in robots, a line each; or each
    robot file given, composed into the world and checked."""
    from ..world.robot import ROBOTS, get_robot

    if not args.files:
        width = max(map(len, ROBOTS))
        for name in ROBOTS:
            print(f"{name:<{width}}  {get_robot(name).description}")
        return 0
    from ..world.scene import Scene

    for file in args.files:
        scene = Scene(robot=file)
        robot, m = scene.robot, scene.model
        joints = robot.joints if robot.composed else scene.arm_joints
        home = scene.home_ctrl(joints)
        print(f"{file}: robot {robot.name!r}, checked: it reaches the object's start, starts clear "
              "of collisions, and the camera sees the object")
        print(f"  drives {len(joints)} joints: " + ", ".join(
            f"{j[len(robot.prefix):]} {a:+.3f}" for j, a in zip(joints, home)) + " (start, radians)")
        print(f"  model: {m.nbody} bodies, {m.njnt} joints, {m.nu} actuators; fingerprint "
              f"{robot.fingerprint[:12]}")
    return 0


def cmd_variants(args) -> int:
    """``cgda variants``: the scene variants, a line each."""
    from ..world.variants import VARIANTS

    width = max(map(len, VARIANTS))
    for name, variant in VARIANTS.items():
        print(f"{name:<{width}}  {variant.description}")
    return 0


def _add_run_options(p: argparse.ArgumentParser) -> None:
    from .config import RunConfig

    helps, defaults = RunConfig.help(), RunConfig.defaults()
    types = {"seed": int, "max_evals": int, "batch": int, "workers": int}
    for name in _EXECUTE_FIELDS:
        flag = "--" + name.replace("_", "-")
        if name == "video":
            p.add_argument(flag, action=_Given, nargs=0, const=True, default=False, help=helps[name])
        else:
            default = defaults[name]
            p.add_argument(flag, action=_Given, type=types.get(name, str), default=default,
                           help=helps[name] + (f" (default {default})" if default is not None else ""))
    p.add_argument("--agent-option", action=_GivenAppend, metavar="KEY=VALUE", help=helps["agent_options"])
    p.add_argument("--env", action=_GivenAppend, metavar="KEY=VALUE", help=helps["env"])
    p.add_argument("--variant", action=_Given, metavar="NAME", default=None,
                   help="a scene variant (cgda variants lists them; the same as --env variant=NAME)")
    p.add_argument("--robot", action=_Given, metavar="NAME|FILE", default=None,
                   help="the robot: teo (the default), other-arm, or a robot file (.toml) naming "
                        "any MuJoCo arm (cgda robots lists the built-in ones; the same as --env robot=...)")


def _measures(score: dict) -> str:
    """One line of a score's measures, each beside the human's where known."""
    ratios = score["ratios"]

    def beside(name, text):
        return text + (f" ({ratios[name]:.2f}x the human's)" if name in ratios else "")

    parts = [beside("time error", f"time error {score['time_error']:.3g}"),
             beside("path error", f"path error {score['path_error']:.3g}")]
    if score.get("stray_m") is not None:
        parts.append(beside("stray", f"strays {100 * score['stray_m']:.2g} cm"))
    line = "; ".join(parts) + f" (in {', '.join(score['path_features'])})"
    feature = ", ".join(f"{f} {ratios[f'D[{f}]']:.2f}x" for f in score["discrepancy_per_feature"]
                        if f"D[{f}]" in ratios)
    return line + (f"; D per feature over the human's: {feature}" if feature else "")


class _AgentOptionsHelp(argparse.Action):
    """``cgda execute --help-agents``: the built-in agents' options, from
    their docstrings' Args sections."""

    def __call__(self, parser, namespace, values, option_string=None):
        print(self.text())
        parser.exit()

    @staticmethod
    def text() -> str:
        import inspect

        import agents

        lines = ["agent options (--agent-option KEY=VALUE), from each agent's docstring:"]
        for name in ("ga", "cmaes", "random", "ppo", "sac", "replay"):
            made = agents.factory(name)
            doc = inspect.getdoc(made) or ""
            args = doc.split("Args:", 1)[1] if "Args:" in doc else ""
            entries, current = [], None
            for line in args.splitlines()[1:]:
                indent = len(line) - len(line.lstrip())
                if not line.strip() or indent < 4:  # the end of the Args section
                    break
                if indent == 4 and ":" in line:
                    key, _, text = line.strip().partition(":")
                    current = [key, text.strip()]
                    entries.append(current)
                elif current:
                    current[1] += " " + line.strip()
            defaults = {k: v.default for k, v in inspect.signature(made).parameters.items()
                        if v.default is not inspect.Parameter.empty and v.default is not None}
            options = [(key, text) for key, text in entries if key != "problem"]
            lines.append(f"  {name}:" + ("" if options else " no options" if entries else
                                          " see its docstring (python -c "
                                          f"\"import agents; help(agents.factory('{name}'))\")"))
            lines += [f"    {key}" + (f" (default {defaults[key]!r})" if key in defaults else "")
                      + f": {text}" for key, text in options]
        return "\n".join(lines)


def _cost_label(result: dict) -> str:
    """What the objective adds when the run gives an ``obstacle_cost`` (``--env obstacle_cost=C``)."""
    cost = result.get("config", {}).get("env", {}).get("obstacle_cost")
    return f" + {cost:g} x the share of frames touching an obstacle" if cost else ""


def _advice(result: dict, where=None) -> str:
    """What to try when a run is not at human level, from what the run measured:
    where it started, whether the reference leaves the arm's reach, its agent."""
    budget = result.get("budget")
    agent = result.get("agent")
    config = result.get("config") or {}
    start = result.get("start") or {}
    options = config.get("agent_options") or {}
    tips = []
    if start.get("reach"):
        tips.append(f"first, demonstrations the arm can follow ({start['reach']})")
    if agent == "replay":
        tips.append("a search from the replay: --agent cmaes or --agent ga (they start from it)")
    elif start.get("init") == "home":
        tips.append("--init best (the default): the search starts from the demonstration replayed "
                    "through the arm's kinematics when it scores better than home")
    if budget and agent != "replay":
        tips.append(f"a larger budget: cgda execute --resume {where} --max-evals {2 * budget} goes on "
                    "where this run stopped" if where is not None else f"--max-evals {2 * budget}")
    elif agent != "replay":
        tips.append("a larger --max-evals than the agent's own stop")
    other = {"ga": "cmaes", "cmaes": "ga"}.get(agent, "cmaes")
    tips.append(f"--agent {other}")
    if agent in ("ga", "cmaes"):
        example = "ga waypoint_share=0, the default" if agent == "ga" and options.get("waypoint_share") \
            else _ADVICE_EXAMPLES[agent]
        tips.append(f"the agent's options (--agent-option KEY=VALUE, e.g. {example}; cgda execute "
                    "--help-agents lists them)")
    return ". To try: " + "; ".join(tips)


#: an option worth trying per agent, for the advice of a run not at human level
_ADVICE_EXAMPLES = {
    "cmaes": "cmaes sigma0=0.3",
    "ga": ("ga waypoint_share=0.5: a waypoint's joints moved together, which a straight line "
           "such as LIFT's needs and which leaves WAX's circle late and ROTATE's turn off its place"),
}


def cmd_score(args) -> int:
    import json

    from .score import check_result, score_folder

    for folder in args.folders:
        result = score_folder(folder)
        if (Path(folder) / "result.json").is_file():   # the run's own record must agree with its files
            from .results import RunResult
            check_result(folder, RunResult.read(Path(folder) / "result.json").to_dict(), score=result)
        if args.json:
            print(json.dumps({"folder": folder, **result.to_dict()}))
            continue
        human = result.yardstick.discrepancy if result.yardstick is not None else None
        summary = result.to_dict()
        print(f"{folder}: D = {result.discrepancy:.5g}" + (f", the human's {human:.5g}" if human else ""))
        print("  " + _measures(summary))
        print("  " + summary["verdict"])
        if (Path(folder) / "run.json").is_file() and not (Path(folder) / "result.json").is_file():
            print("  (the run is unfinished, or its result.json is gone: this scores the execution "
                  "its files hold, which may be an earlier best than the run's last)")
    return 0


_OVERWRITE_HELP = ("replace files that cgda did not write, or that were changed since (without it "
                   "they are refused; files cgda wrote are replaced anyway, inputs never)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="cgda", description="Continuous Goal-Directed Actions")
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of an error (cgda COMMAND: error: ... without it)")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("generalize", help="generalize demonstrations into one trajectory")
    p.add_argument("files", nargs="+", metavar="FILE", help="demonstration trajectories")
    p.add_argument("-o", "--output", required=True, help="where to save the generalization (.npz)")
    p.add_argument("--plot", help="also save a figure of demos and generalization (.png)")
    p.add_argument("--overwrite", action="store_true", help=_OVERWRITE_HELP)
    _add_load_options(p)
    _add_generalize_options(p)
    p.set_defaults(run=cmd_generalize)

    p = sub.add_parser("select", help="which features and demonstrations are consistent "
                                      "(the lab's dissimilarity mapping filtering)")
    p.add_argument("files", nargs="*", metavar="FILE", help="demonstration trajectories")
    p.add_argument("--xgnitive", metavar="ACTION:SENSOR",
                   help="the lab's ICRA 2018 recordings instead of files, e.g. iron:teo/rightArm")
    p.add_argument("--dataset", help="with --xgnitive: the xgnitive-icra2018 folder (default: "
                   "$CGDA_XGNITIVE, else ../shared/datasets/xgnitive-icra2018)")
    p.add_argument("--alpha", type=_number(),
                   help="drop what has a z-score of its dissimilarity above this (default 0.5, the lab's)")
    p.add_argument("--normalize", choices=NORMALIZATIONS, default="none",
                   help="the columns first: each demonstration's to [0, 1] (minmax), to mean 0 and "
                        "variance 1 (standardize), or all divided by the column's maximum (whole); "
                        "default none")
    p.add_argument("--plot", help="also save the z-scores as bars with the threshold (.png)")
    p.add_argument("--overwrite", action="store_true", help=_OVERWRITE_HELP)
    p.add_argument("--json", action="store_true", help="the result as one JSON object")
    _add_load_options(p)
    p.set_defaults(run=cmd_select)

    p = sub.add_parser("spec", help="make an action (a spec file) from demonstration files, one held out")
    p.add_argument("files", nargs="+", metavar="FILE", help="demonstration trajectories (CSV, text or .npz)")
    p.add_argument("-o", "--output", required=True,
                   help="the spec file to write (.toml or .json); its name is the action's, and its "
                        "reference and held-out repetition are written beside it")
    p.add_argument("--held-out", metavar="FILE",
                   help="the demonstration kept aside as the yardstick (default: the last FILE)")
    p.add_argument("--features", help="comma-separated features compared (default: all the files have); "
                   "auto: those and the demonstrations that cgda select keeps (the spec records what "
                   "it dropped)")
    p.add_argument("--alpha", type=_number(),
                   help="with --features auto: cgda select's --alpha (default 0.5)")
    p.add_argument("--normalize", choices=NORMALIZATIONS,
                   help="with --features auto: cgda select's --normalize (default none)")
    p.add_argument("--joints", help="comma-separated arm joints driven (default: the shoulder and elbow)")
    p.add_argument("--overwrite", action="store_true", help=_OVERWRITE_HELP)
    _add_load_options(p)
    _add_generalize_options(p)
    p.set_defaults(run=cmd_spec, anchor_ends=True)

    p = sub.add_parser("recognize", help="classify trajectories against generalized actions")
    p.add_argument("--reference", action="append", required=True, metavar="ACTION|NAME=FILE[,FILE...]",
                   help="an action: a registered action's name or spec file, a saved "
                        "generalization, or demonstrations to generalize (repeat for each action)")
    p.add_argument("queries", nargs="+", metavar="QUERY", help="trajectories to recognize")
    p.add_argument("--features", help="compare only these comma-separated feature names")
    p.add_argument("--window", type=int, help="Sakoe-Chiba radius in samples (default: none)")
    p.add_argument("--online", action="store_true",
                   help="feed each query frame by frame, as a camera gives them: the label as it "
                        "unfolds, when it was decided, and the labels at 25, 50, 75 and 100 %% of it")
    p.add_argument("--open-set", action="store_true",
                   help="label 'none' a query beyond every action's acceptance thresholds (set from "
                        "each action's demonstrations, leave-one-out: give each as NAME=FILE,FILE,...)")
    p.add_argument("--accept", type=_number(above=0.0),
                   help=f"with --open-set: the thresholds, in units of the largest leave-one-out D "
                        f"of each feature's displacement (default {ACCEPT_DEFAULT:g})")
    p.add_argument("--json", action="store_true", help="the result as one JSON object")
    _add_load_options(p)
    _add_generalize_options(p)
    p.set_defaults(run=cmd_recognize)

    p = sub.add_parser("loo", help="leave-one-out recognition on the real xgnitive demonstrations")
    p.add_argument("--dataset", help="the xgnitive-icra2018 folder (default: $CGDA_XGNITIVE, "
                   "else ../shared/datasets/xgnitive-icra2018)")
    p.add_argument("--sensor", help="one sensor folder, e.g. teo/rightArm or jr3 (default: the "
                   "README's three set-ups)")
    p.add_argument("--features", help="with --sensor: comma-separated feature names")
    p.set_defaults(run=cmd_loo)

    p = sub.add_parser("demos", help="record scripted demonstrations of an action in simulation")
    p.add_argument("--action", required=True, help="an action with a scripted demonstrator: move, rotate, wax or paint")
    p.add_argument("-n", type=_integer(1, MAX_DEMOS), default=7,
                   help=f"repetitions (default 7, at most {MAX_DEMOS})")
    p.add_argument("--seed", type=_integer(0), default=0,
                   help="seeds the repetitions' variability (default 0)")
    p.add_argument("-o", "--output", required=True, help="folder for the CSV files (ACTION-1.csv, "
                   "ACTION-2.csv, ...) and the plot")
    p.add_argument("--overwrite", action="store_true", help=_OVERWRITE_HELP)
    p.add_argument("--arm", action="store_true", help="perform with the robot's arm, and write "
                   "beside each ACTION-k.csv the arm's ACTION-k-arm.csv: time and x, y, z of "
                   "shoulder, elbow, wrist and hand tip (shoulder_x ... hand_z), and ACTION-arm.png")
    _add_camera_options(p)
    p.set_defaults(run=cmd_demos)

    p = sub.add_parser("demo-recognition", help="the paper's recognition experiment (Tables II, III) "
                       "on scripted demonstrations")
    p.add_argument("--seeds", type=_integer(0), nargs="+", default=[0, 1, 2],
                   help="one experiment per seed (default 0 1 2)")
    p.add_argument("-n", type=_integer(2, MAX_DEMOS), default=7,
                   help="repetitions per action; the last is the query (default 7)")
    p.add_argument("--spatial", choices=("world-m", "camera-mm"), default="world-m",
                   help="x, y, z in the world frame in metres (default), or in the camera's "
                        "optical frame in millimetres, the paper's sensor units")
    p.add_argument("--arm", action="store_true", help="the demonstrations performed with the arm: "
                   "Table IV (the arm's shoulder, elbow, wrist and hand paths) beside Table II "
                   "(the object's features of the same repetitions)")
    _add_camera_options(p)
    p.set_defaults(run=cmd_demo_recognition)

    p = sub.add_parser("score", help="re-score cgda execute output folders from their files alone")
    p.add_argument("folders", nargs="+", metavar="DIR", help="cgda execute output folders")
    p.add_argument("--json", action="store_true", help="one JSON object per folder")
    p.set_defaults(run=cmd_score)

    p = sub.add_parser("execute", help="execute an action: optimize the robot's joint trajectory")
    p.add_argument("--help-agents", action=_AgentOptionsHelp, nargs=0,
                   help="print the built-in agents' options (for --agent-option) and exit")
    _add_run_options(p)
    p.add_argument("--resume", metavar="DIR", help="continue an interrupted run from its folder "
                   "(with its run.json's settings: no other run options)")
    p.add_argument("--overwrite", action="store_true", help="replace the run the output folder "
                   "holds (without it, a folder holding a run with other settings is refused)")
    p.set_defaults(run=cmd_execute)

    p = sub.add_parser("robots", help="list the built-in robots, or check robot files (--robot of "
                       "execute and bench)")
    p.add_argument("files", nargs="*", metavar="FILE", help="robot files (.toml) to compose and check")
    p.set_defaults(run=cmd_robots)
    p = sub.add_parser("variants", help="list the scene variants (--variant of execute and bench)")
    p.set_defaults(run=cmd_variants)

    from .bench import add_arguments as add_bench_arguments  # cgda bench: many runs and a report
    add_bench_arguments(sub.add_parser("bench", help="benchmark agents on actions over seeds, resumable, "
                                       "with a report"))
    for command in sub.choices.values():   # --debug after the command too (cgda execute ... --debug)
        command.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                             help="show the traceback of an error")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``cgda ARGV`` in this process and return its exit status; the
    SIGINT handler is left as it was found (after a Ctrl-C the command
    ignores further ones while it reports)."""
    import signal

    previous = signal.getsignal(signal.SIGINT)
    try:
        return _main(argv)
    finally:
        if previous is not None:
            try:
                signal.signal(signal.SIGINT, previous)
            except ValueError:  # not the main thread: nothing was changed
                pass


def entry() -> None:
    """The ``cgda`` console script: a second Ctrl-C while the process winds
    down is ignored, so the one line of a Ctrl-C is all that is printed."""
    sys.exit(_main(None))


#: Where an unexpected error is to be reported (the last line of defence of :func:`_main`).
REPORT_TO = ("please report it, with the command and this line, to the cgda-gym developers "
             "(the repository's issues); --debug shows the traceback")


#: The values of MUJOCO_GL that MuJoCo takes on Linux (mujoco.rendering's own list).
MUJOCO_GL_VALUES = ("egl", "osmesa", "glfw", "glx", "enable", "enabled", "on", "true", "1", "",
                    "disable", "disabled", "off", "false", "0")


def _check_environment() -> None:
    """ValueError naming the environment variable that MuJoCo would refuse
    deep inside a run (a user's setting, not a bug of ours)."""
    gl = os.environ.get("MUJOCO_GL")
    if gl is not None and sys.platform.startswith("linux") and gl.lower().strip() not in MUJOCO_GL_VALUES:
        raise ValueError(f"the environment variable MUJOCO_GL={gl!r} is not one MuJoCo takes: use "
                         "egl (headless, software or GPU), osmesa or glfw, or unset it (cgda then "
                         "picks egl when there is no display)")


class _Printable:
    """Standard output with control characters escaped (newlines and tabs
    kept): what a command prints of a file's header, a file's name or a
    stored text can never drive the terminal."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text: str) -> int:
        return self._stream.write(printable(text, keep="\n\t"))

    def __getattr__(self, name):
        return getattr(self._stream, name)


def _main(argv: list[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    stdout = sys.stdout
    sys.stdout = _Printable(stdout)
    try:
        return _run(args)
    finally:
        sys.stdout = stdout


def _run(args) -> int:
    try:
        _check_environment()
        return args.run(args)
    except KeyboardInterrupt:
        _quiet_interrupt()
        print(f"\ncgda {args.command}: interrupted", file=sys.stderr)
        return INTERRUPTED
    except BrokenPipeError:   # the reader of the output went away (cgda ... | head): as other tools, quietly
        sys.stdout = open(os.devnull, "w")
        return 141
    except (ValueError, KeyError, OSError) as err:
        if args.debug:
            raise
        message = err.args[0] if isinstance(err, KeyError) and err.args else command_line(err)
        print(f"cgda {args.command}: error: {printable(message)}", file=sys.stderr)
        return 2
    except Exception as err:   # the last line of defence: a bug of ours, never a traceback
        if args.debug:
            raise
        print(f"cgda {args.command}: internal error: {type(err).__name__}: {printable(err)}; "
              f"{REPORT_TO}", file=sys.stderr)
        return 70   # EX_SOFTWARE


if __name__ == "__main__":
    entry()
