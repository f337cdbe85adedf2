"""``cgda recognize`` (whole, online or open-set), ``cgda loo`` (leave-one-out
on the lab's recordings) and ``cgda demo-recognition`` (the paper's tables on
scripted demonstrations)."""

from __future__ import annotations

import json
from pathlib import Path

from ...errors import UserError
from .arguments import ACCEPT_DEFAULT, camera_kwargs
from .inputs import (MAX_DEMONSTRATION_S, auto_features, auto_settings, check_feature_list, generalize_demos,
                     generalize_options, load_demos, once, repeated)

def cmd_recognize(args) -> int:
    from ...core.recognition import confusion_table

    refs, demos = {}, {}
    for spec in args.reference:
        name, reference, shown = _reference(spec, args)
        if name in refs:
            raise UserError(f"--reference {spec!r}: an action named {name!r} is given twice; "
                            "give each action once (NAME=FILE,FILE,... for several files)")
        refs[name], demos[name] = reference, shown
    given = [option for option, value in (("--interval", args.interval), ("--n-intervals", args.n_intervals),
                                          ("--kernel", args.kernel), ("--anchor-ends", args.anchor_ends or None))
             if value is not None]
    if given and all(shown is None for shown in demos.values()):
        raise UserError(f"{', '.join(given)}: for references given as demonstrations "
                        "(--reference NAME=FILE,FILE,...), which are generalized here; every "
                        "reference here is already generalized: leave the option out")
    queries = load_demos(args.queries, args)
    check_feature_list(args.features, "auto, or leave the option out for all of them")
    selection = None
    if auto_features(args):
        refs, demos, selection = _auto_references(demos, args)
        features = list(selection.features)
    else:
        features = args.features.split(",") if args.features else None
    for query in queries:
        for name, reference in refs.items():
            _check_same_features(query, name, reference, features)
    _check_same_units(queries, refs)
    _check_work(queries, refs, features, args.window)
    if args.accept is not None and not args.open_set:
        raise UserError("--accept scales the acceptance thresholds of --open-set: give --open-set, "
                        "or leave --accept out")
    if args.online or args.open_set:
        return _recognize_open(refs, demos, queries, features, args)
    table = confusion_table([(None, q) for q in queries], refs,
                            features=features, window=args.window)
    if args.json:
        found = {"queries": [
            {"source": q.source, "label": label, "scores": dict(zip(table.columns, map(float, row)))}
            for q, label, row in zip(queries, table.predicted, table.scores)]}
        if selection is not None:
            found["selection"] = {"features": features,
                                  "actions": {a: s.to_dict() for a, s in selection.selections.items()}}
        print(json.dumps(found))
        return 0
    if selection is not None:
        print(selection.describe(), end="\n\n")
    for row, label in zip(table.rows, table.predicted):
        print(f"{row}: {label}")
    print()
    print(table.format())
    return 0


def _auto_references(demos: dict, args) -> tuple[dict, dict, object]:
    """``--features auto``: each action generalized again from the
    demonstrations that the lab's selection keeps, with the features it keeps
    for every action (:func:`~cgda_gym.core.selection.select_for_actions`)."""
    from ...core.selection import select_for_actions

    given = [name for name, shown in demos.items() if shown is None]
    if given:
        raise UserError(f"--features auto selects from each action's demonstrations: give "
                        f"{', '.join(given)} as NAME=FILE,FILE,... (demonstration files), not as a "
                        "generalization or an action")
    selection = select_for_actions(demos, **auto_settings(args))
    kept = selection.apply(demos)
    short = [f"{a} ({len(d)})" for a, d in kept.items() if len(d) < 2]
    if short:
        raise UserError(f"--features auto: the selection keeps fewer than two demonstrations of "
                        f"{', '.join(short)}; give more, or a larger --alpha")
    return {a: generalize_demos(d, args) for a, d in kept.items()}, kept, selection


def _reference(spec: str, args):
    """ACTION (a registered action's name or a spec file) or NAME=FILE[,FILE...]:
    a saved generalization (.npz holding points) or demonstrations to generalize.
    Returns (name, generalization, the demonstrations or None)."""
    from ...core.generalization import Generalization

    name, sep, files = spec.partition("=")
    if not sep:
        from ...task.registry import get_action
        action = get_action(spec)  # an action by name, or its spec file
        return action.name, action.generalization, None
    if not name or not files:
        raise UserError(f"--reference {spec!r}: expected ACTION or NAME=FILE[,FILE...]")
    paths = [f for f in files.split(",") if f]
    once(paths, f"recognize --reference {name}=...")
    if len(paths) == 1 and paths[0].endswith(".npz") and _holds_points(paths[0]):
        return name, Generalization.load(paths[0]), None
    demos = load_demos(paths, args)
    return name, generalize_demos(demos, args), demos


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


def _check_work(queries: list, refs: dict, features, window) -> None:
    """UserError naming the query whose warping matrices (N samples against
    each reference sampled at N, per feature; a band of 2 w + 1 with
    --window w) exceed :data:`~cgda_gym.limits.MAX_DTW_CELLS`."""
    from ... import limits

    for query in queries:
        n = len(query)
        per_feature = n * min(n, 2 * window + 1) if window is not None else n * n
        cells = per_feature * sum(len(features or r.names) for r in refs.values())
        if cells > limits.MAX_DTW_CELLS:
            raise UserError(f"{query.source}: {n:,} samples against {len(refs)} references of as many "
                            f"would take {cells:.2g} warping cells, more than the "
                            f"{limits.MAX_DTW_CELLS:.2g} of cgda_gym.limits.MAX_DTW_CELLS (minutes of "
                            "work): give fewer samples (resample the query), or a band with --window")


def _check_same_units(queries: list, refs: dict) -> None:
    """UserError naming the files when one query's or reference's position
    (the largest norm of its x, y, z) is a hundred times another's:
    millimetres compared with metres would be labelled all the same. Any one
    unit is fine, the camera's millimetres too; a coordinate that stays near
    0 in one action is no sign of another unit, so the norm is compared."""
    import numpy as np

    from ...core.feature_space import MIXED_UNITS

    sizes = []
    for where, names, values in ([(q.source, q.names, q.values) for q in queries]
                                 + [(f"--reference {n}", r.names, r.points) for n, r in refs.items()]):
        if {"x", "y", "z"} <= set(names) and len(values):
            xyz = np.asarray(values)[:, [list(names).index(f) for f in ("x", "y", "z")]]
            size = float(np.linalg.norm(xyz, axis=1).max())
            if size > 0:
                sizes.append((size, where))
    if len(sizes) > 1 and max(sizes)[0] > MIXED_UNITS * min(sizes)[0]:
        (big, big_at), (small, small_at) = max(sizes), min(sizes)
        raise UserError(f"{big_at}: its x, y, z reach {big:g} from the origin, but only {small:g} in "
                        f"{small_at}: the queries and the references are in different units "
                        "(millimetres among metres?); give them all in one unit")


def _check_same_features(query, name: str, reference, features) -> None:
    """ValueError naming the query's file unless it and the reference have the
    features compared (all of them, in order, without ``--features``)."""
    wanted = list(features) if features else list(reference.names)
    missing = [f for f in wanted if f not in query.names]
    if not features and list(query.names) != wanted or missing:
        shared = [f for f in query.names if f in reference.names]
        hint = (f"compare the ones they share with --features {','.join(shared)}" if shared else
                "they share none: is it a recording of the same sensor?")
        raise UserError(f"{query.source}: its features {list(query.names)} are not the "
                        f"{'features ' + str(wanted) + ' of' if features else 'features of'} the "
                        f"reference {name!r} ({list(reference.names)}): {hint}")


def _recognize_open(refs: dict, demos: dict, queries: list, features, args) -> int:
    """``cgda recognize --online`` and ``--open-set``: each query fed frame by
    frame (online) or whole; open-set with each action's acceptance thresholds."""
    if args.window is not None:
        raise UserError("--window is for whole-query recognition; --online and --open-set align "
                        "without a band")
    names = features or list(next(iter(refs.values())).names)
    refs = {a: r.select(names) for a, r in refs.items()}
    queries = [q.select(names) for q in queries]
    longest = max(r.duration for r in refs.values())
    for query in queries:
        if query.duration > min(MAX_DEMONSTRATION_S, 100 * longest):
            raise UserError(f"{query.source}: lasts {query.duration:g} s, the references at most "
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
    from ...core.online import acceptance_thresholds

    for action, given in demos.items():
        twice = repeated([d.source for d in given or ()])
        if twice:
            raise UserError(f"--reference {action!r}: {twice[0]} is given twice; its thresholds come "
                            "from how its demonstrations differ: give each file once")
    shown = {a: [d.select(names) for d in demos[a]] for a in refs if demos[a] is not None}
    few = [a for a in refs if len(shown.get(a, ())) < 2]
    if few:
        raise UserError(f"--reference {few[0]!r}: --open-set sets each action's acceptance thresholds "
                        "from its demonstrations (leave-one-out): give it as NAME=FILE,FILE,... with 2 "
                        "or more demonstrations, not a saved generalization or an action's name")
    accept = ACCEPT_DEFAULT if args.accept is None else args.accept
    return acceptance_thresholds(shown, accept=accept, **generalize_options(args)), shown


def _recognized(query, refs: dict, thresholds, args) -> dict:
    """One query's entry of ``cgda recognize --online/--open-set``."""
    import numpy as np

    from ...core.online import StreamingRecognizer, recognize_open, stream

    if not args.online:
        label, scores = recognize_open(query, refs, thresholds)
        return {"source": query.source, "label": label, "scores": scores}
    rate = 1.0 / float(np.median(np.diff(query.times)))
    recognizer = StreamingRecognizer(refs, rate=rate, thresholds=thresholds, open_set=args.open_set)
    try:
        result = stream(query, recognizer)
    except UserError as err:
        raise UserError(f"{query.source}: {err}") from None
    return {"source": query.source, "label": result.label, "decided_at": result.decided_at,
            "decision": result.decision,
            "labels_at": {f: result.label_at(float(f)) for f in ("0.25", "0.5", "0.75", "1.0")},
            "scores": result.scores}


def cmd_loo(args) -> int:
    from ...core.datasets import XGNITIVE_ACTIONS, XGNITIVE_INTERVALS, load_xgnitive
    from ...core.recognition import leave_one_out

    check_feature_list(args.features, "or leave the option out for all columns")
    setups = [("teo/rightArm", ["x", "y", "z"]), ("teo/rightArm", None), ("jr3", None)]
    if args.features and not args.sensor:
        raise UserError("--features picks columns of --sensor's recordings: give --sensor too "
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


def cmd_demo_recognition(args) -> int:
    import numpy as np

    from ..experiments import recognition_tables

    summary = []
    scales = (False, True)
    selection = auto_settings(args) if auto_features(args) else None
    twice = sorted({s for s in args.seeds if args.seeds.count(s) > 1})
    if twice:
        raise UserError(f"--seeds {' '.join(map(str, twice))} given more than once; give each seed once")
    for seed in args.seeds:
        recognized = recognition_tables(seed, n=args.n, spatial=args.spatial, arm=args.arm,
                                        scales=scales, selection=selection, **camera_kwargs(args))
        for scale, tables in zip(scales, recognized):
            for table in tables:
                print(table.format(), end="\n\n")
                summary.append((table_name(table.title), "standardized" if scale else "raw",
                                seed, int(table.correct.sum()), len(table.rows),
                                float(np.min(table.margins))))
    print("summary (recognized / actions, smallest margin = second-best D / best D):")
    for name, scaling, seed, right, total, margin in summary:
        print(f"  {name:<24} {scaling:<13} seed {seed}: {right}/{total}, margin {margin:.2f}")
    return 0


def table_name(title: str) -> str:
    """A table's title up to its first comma outside parentheses:
    "Table III (x, y, z), raw features, seed 0" -> "Table III (x, y, z)"."""
    depth = 0
    for i, char in enumerate(title):
        depth += {"(": 1, ")": -1}.get(char, 0)
        if char == "," and depth == 0:
            return title[:i]
    return title
