"""``cgda generalize``, ``cgda select``, ``cgda spec`` and ``cgda demos``:
demonstrations in, a generalization, a selection, an action spec or
recorded demonstrations out."""

from __future__ import annotations

import json
from pathlib import Path

from ...errors import UserError
from .arguments import camera_kwargs
from .inputs import (auto_features, auto_settings, check_feature_list, check_list, check_output,
                     check_seconds, figure_suffixes, generalize_demos, load_demos, once)

def cmd_generalize(args) -> int:
    from ..outputs import Outputs

    outputs = Outputs("cgda generalize", args.files, overwrite=args.overwrite)
    check_output(args.output, "-o", {".npz"}, "generalization", "g.npz")
    outputs.claim(args.output, "-o")
    if args.plot:
        check_output(args.plot, "--plot", figure_suffixes(), "figure", "g.png")
        outputs.claim(args.plot, "--plot")
    once(args.files, "generalize")
    check_feature_list(args.features, "auto, or leave the option out for all of them")
    auto = auto_features(args)
    demos = load_demos(args.files, args)
    description = ""
    if auto:    # the lab's selection picks the features and the demonstrations
        kept, features, description = _auto_features(demos, args)
        demos = [d.select(features) for d in kept]
    elif args.features:
        demos = [d.select(args.features.split(",")) for d in demos]
    gen = generalize_demos(demos, args)
    writes = [(args.output, gen.save)]
    if args.plot:
        from ..plotting import plot_generalization
        writes.append((args.plot, lambda path: plot_generalization(gen, demos, path,
                                                                   title=Path(args.output).stem)))
    outputs.write_all(writes)   # both or neither
    if description:
        print(description)
    print(f"{gen} from {len(demos)} demonstrations -> {args.output}")
    if args.plot:
        print(f"plot -> {args.plot}")
    return 0


def cmd_select(args) -> int:
    """``cgda select``: which features and demonstrations are consistent (the
    lab's Dissimilarity Mapping Filtering)."""
    from ...core.selection import ALPHA, select

    from ..outputs import Outputs

    outputs = Outputs("cgda select", args.files, overwrite=args.overwrite)
    if args.plot:
        check_output(args.plot, "--plot", figure_suffixes(), "figure", "selection.png")
        outputs.claim(args.plot, "--plot")
    if bool(args.files) == bool(args.xgnitive):
        raise UserError("cgda select takes demonstration FILEs or --xgnitive ACTION:SENSOR, one of them")
    if args.dataset is not None and not args.xgnitive:
        raise UserError("--dataset names the folder of --xgnitive's recordings: give --xgnitive too")
    alpha = ALPHA if args.alpha is None else args.alpha
    if args.xgnitive:
        from ...core.datasets import load_xgnitive

        action, sep, sensor = args.xgnitive.partition(":")
        if not sep:
            raise UserError(f"--xgnitive {args.xgnitive!r}: expected ACTION:SENSOR, e.g. iron:teo/rightArm")
        demos = load_xgnitive(action, sensor, args.dataset)
        where = f"xgnitive {action} {sensor}"
    else:
        once(args.files, "select")
        demos = load_demos(args.files, args)
        where = f"{len(demos)} demonstrations"
    result = select(demos, alpha=alpha, normalization=args.normalize)
    if args.plot:
        from ..plotting import plot_selection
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


#: How much longer or shorter than the others a held-out repetition may last.
SAME_ACTION_SPAN = 3.0


def cmd_spec(args) -> int:
    """``cgda spec``: an action spec file from demonstration files, one of
    them held out as the yardstick, checked against the scene."""
    import gymnasium as gym
    import numpy as np

    from ...core.feature_space import check_metres
    from ...task.checks import check_start
    from ...task.spec import DEFAULT_JOINTS, ActionSpec

    check_output(args.output, "-o", {".toml", ".json"}, "action spec", "push.toml")
    output = Path(args.output)
    name = output.stem
    once(args.files, "spec")
    check_feature_list(args.features, "auto, or leave the option out for all of them")
    check_list(args.joints, "--joints", "the arm joints to drive", ",".join(DEFAULT_JOINTS),
               f"or leave the option out for the default {','.join(DEFAULT_JOINTS)}")
    auto = auto_features(args)
    held = args.held_out if args.held_out is not None else args.files[-1]
    train = [f for f in args.files if f != held]
    if len(train) < 2:
        raise UserError(f"cgda spec: {len(train)} demonstration(s) besides the held-out {held}; give at "
                        "least two to generalize and one more to hold out")
    from ..outputs import Outputs

    inputs = [*args.files, *([args.held_out] if args.held_out is not None else [])]
    outputs = Outputs("cgda spec", inputs, overwrite=args.overwrite)
    writes = [output, output.with_name(f"{name}-reference.npz"), output.with_name(f"{name}-held-out.npz")]
    for write in writes:
        outputs.claim(write, "-o")
    demos = load_demos(train, args)
    human = load_demos([held], args)[0]
    for path, demo in zip([*train, held], [*demos, human]):
        check_metres(demo.values, demo.names, f"{path}")
        check_seconds(demo.duration, f"{path}")
    typical = float(np.median([d.duration for d in demos]))
    if not typical / SAME_ACTION_SPAN <= human.duration <= typical * SAME_ACTION_SPAN:
        unit = " (milliseconds? divide its time column by 1000)" if human.duration > 100 * typical else ""
        raise UserError(f"--held-out {held}: lasts {human.duration:g} s, the other demonstrations "
                        f"{typical:g} s (median): not a repetition of the same action in the same "
                        f"time unit{unit}")
    description = ""
    if auto:    # the lab's selection picks the features and the demonstrations
        demos, features, description = _auto_features(demos, args)
    reference = generalize_demos(demos, args)
    if not auto:
        features = tuple(args.features.split(",")) if args.features else tuple(reference.names)
    joints = tuple(args.joints.split(",")) if args.joints else DEFAULT_JOINTS
    try:
        spec = ActionSpec(name=name, reference=reference, features=features, held_out=human, joints=joints,
                          description=description)
    except ValueError as err:
        raise UserError(f"-o {args.output}: the action is named after the file ({name!r}): {err}") from None
    env = gym.make("CGDA-v0", action=spec)
    try:
        check_start(spec, env.reset(seed=0)[1]["features"], env.unwrapped.features, env.unwrapped.judge)
    finally:
        env.close()
    path = spec.save(output, overwrite=True)   # Outputs has said which files may be replaced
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
    from ...core.selection import select

    settings = auto_settings(args)
    alpha, normalize = settings["alpha"], settings["normalization"]
    result = select(demos, **settings)
    kept = [demos[i] for i in result.demonstrations]
    if len(kept) < 2:
        raise UserError(f"--features auto: the selection keeps {len(kept)} of the {len(demos)} "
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


def cmd_demos(args) -> int:
    from ...task.demos import record_arm_demos, record_demos
    from ...core.generalization import generalize
    from ..plotting import plot_generalization

    from ...task.registry import get_action
    from ..outputs import Outputs

    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise UserError(f"-o {out}: is a file; give the folder to write the demonstrations into")
    outputs = Outputs("cgda demos", overwrite=args.overwrite)
    name = get_action(args.action).name
    for k in range(1, args.n + 1):
        outputs.claim(out / f"{name}-{k}.csv", "-o")
        if args.arm:
            outputs.claim(out / f"{name}-{k}-arm.csv", "-o")
    figure = outputs.claim(out / f"{name}.png", "-o")
    arm_figure = outputs.claim(out / f"{name}-arm.png", "-o") if args.arm else None
    stale = _stale_demos(out, name, args.n, args.arm)
    if stale and not args.overwrite:
        raise UserError(f"-o {out}: holds {', '.join(p.name for p in stale[:3])}"
                        f"{f' and {len(stale) - 3} more' if len(stale) > 3 else ''} beyond these {args.n}, "
                        f"which {name}-*.csv would read with them: give another -o, or add --overwrite "
                        "to remove them")
    for path in stale:
        outputs.claim(path, "-o")
    if args.arm:
        recorded = record_arm_demos(args.action, args.n, args.seed, **camera_kwargs(args))
    else:
        recorded = [(demo, None) for demo in record_demos(args.action, args.n, args.seed,
                                                          **camera_kwargs(args))]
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
    for path in stale:   # claimed above: --overwrite, and no input
        path.unlink()
    return 0


def _stale_demos(out: Path, name: str, n: int, arm: bool) -> list[Path]:
    """The files ``NAME-K.csv`` and ``NAME-K-arm.csv`` in ``out`` that this
    recording would not replace: those of K above ``n``, and (without
    ``arm``) every arm's, which would pair with the new object files."""
    import re

    pattern = re.compile(rf"^{re.escape(name)}-(\d+)(-arm)?\.csv$")
    found = [(int(m.group(1)), p) for p in (out.iterdir() if out.is_dir() else [])
             if (m := pattern.match(p.name)) and p.is_file()]
    return [p for k, p in sorted(found) if k > n or (not arm and p.name.endswith("-arm.csv"))]
