"""Demonstrations read and generalized as the command line's options say
(``--time-column``, ``--columns``, ``--names``, ``--interval``,
``--n-intervals``, ``--kernel``, ``--anchor-ends``), a demonstration given
twice refused, and an output path checked before any work is done."""

from __future__ import annotations

import os
from pathlib import Path

from ...errors import UserError
from ...writes import check_name_length

#: The longest demonstration cgda spec takes, seconds (an hour: longer, the times are not seconds).
MAX_DEMONSTRATION_S = 3600.0


def _columns(text: str | None):
    """'2,3,4' -> [2, 3, 4]; 'x,y' -> ['x', 'y']; None -> None."""
    if text is None:
        return None
    items = [s.strip() for s in text.split(",") if s.strip()]
    return [int(s) if s.lstrip("-").isdigit() else s for s in items]


def load_demos(paths, args):
    from ...core.trajectory import FeatureTrajectory

    check_list(args.columns, "--columns", "the feature columns (indices or header names)", "1,2,3",
               "or leave the option out for all but the time column")
    time_column = _columns(args.time_column)
    names = None
    if args.names is not None:
        names = [n.strip() for n in args.names.split(",")]
        if not all(names):
            raise UserError(f"--names {args.names!r}: give a name for every feature column, "
                            "separated by commas (e.g. --names x,y,z)")
    return [FeatureTrajectory.load(p, time_column=time_column[0] if time_column else None,
                                   columns=_columns(args.columns), names=names)
            for p in paths]


def generalize_demos(demos, args):
    """Generalize with the command line's options; K is bounded by the samples
    there are (more intervals than samples leave some empty)."""
    from ...core.generalization import check_intervals, generalize, n_intervals_for

    if not demos:
        raise UserError("generalize needs at least one demonstration")
    from ...core.feature_space import check_same_units

    check_same_units(demos)
    check_same_time_unit(demos)
    interval = _interval(args)
    if args.n_intervals is not None:
        k, option = args.n_intervals, f"--n-intervals {args.n_intervals}"
    else:
        k = n_intervals_for([d.duration for d in demos], interval)
        mean = sum(d.duration for d in demos) / len(demos)
        if interval > mean:   # K would be below 1 by the paper's rule: the least, 2, is no answer to it
            raise UserError(f"--interval {interval:g}: longer than the demonstrations (they last {mean:g} s "
                            "on average); give a shorter interval, or --n-intervals K")
        shown = k if k < 10 ** 9 else f"{float(k):.3g}"
        option = f"--interval {interval:g} (K = mean duration / interval = {shown})"
    samples = sum(len(d) for d in demos)
    if k > samples:
        raise UserError(f"{option}: more intervals than the {samples} samples of the "
                        f"demonstrations; K must be at most {samples}")
    try:
        check_intervals(k)
    except ValueError as err:
        raise UserError(f"{option}: {err}") from None
    return generalize(demos, n_intervals=k, kernel=_kernel(args), anchor_ends=args.anchor_ends)


#: How many times longer than another a demonstration of the same action may last
#: before its times are taken for another unit (milliseconds among seconds: 1000).
MIXED_TIME_UNITS = 100.0


def check_seconds(duration: float, where: str) -> None:
    """UserError naming ``where`` for a demonstration longer than an hour:
    its times are not seconds."""
    if duration > MAX_DEMONSTRATION_S:
        raise UserError(f"{where}: lasts {duration:g} s; times are seconds (milliseconds? divide the "
                        "time column by 1000)")


def check_same_time_unit(demos) -> None:
    """UserError naming the files when one demonstration lasts a hundred
    times another (milliseconds among seconds), or longer than an hour."""
    for d in demos:
        check_seconds(d.duration, d.source or "a demonstration")
    timed = sorted((d.duration, d.source or "a demonstration") for d in demos if d.duration > 0)
    if len(timed) > 1 and timed[-1][0] > MIXED_TIME_UNITS * timed[0][0]:
        (short, short_at), (longest, long_at) = timed[0], timed[-1]
        raise UserError(f"{long_at}: lasts {longest:g} s, but {short_at} only {short:g} s: the "
                        "demonstrations' times are in different units (milliseconds among "
                        "seconds?); give them all in seconds")


def _kernel(args) -> str:
    """--kernel (default linear); an empty one is no kernel, not the default."""
    return "linear" if args.kernel is None else args.kernel


def _interval(args) -> float:
    """--interval (default 1 s); ValueError if --n-intervals is given too (one would be ignored)."""
    if args.interval is not None and args.n_intervals is not None:
        raise UserError(f"--interval {args.interval:g} and --n-intervals {args.n_intervals}: give one "
                        "(K is the number of intervals, or the mean duration over the interval)")
    return 1.0 if args.interval is None else args.interval


def generalize_options(args) -> dict:
    """The command line's generalization options, for leave-one-out's sets of
    demonstrations: K as --n-intervals gives it, else from each set's mean
    duration and --interval."""
    interval = _interval(args)
    k = {"n_intervals": args.n_intervals} if args.n_intervals is not None else {"interval": interval}
    return {**k, "kernel": _kernel(args), "anchor_ends": args.anchor_ends}


def repeated(items) -> list:
    """The files that ``items`` names more than once (by their real path), sorted."""
    real = [os.path.realpath(item) for item in items]
    return sorted({item for item, path in zip(items, real) if real.count(path) > 1})


def once(files, command: str) -> None:
    """ValueError naming the demonstrations given twice (a repetition would count twice)."""
    twice = repeated(list(files))
    if twice:
        raise UserError(f"{', '.join(map(str, twice))} given more than once to {command}; give each "
                        "demonstration once")


def check_list(text: str | None, option: str, what: str, example: str, otherwise: str) -> None:
    """ValueError unless the comma-separated ``option`` (``text``; None: not
    given) names an item between every comma: ``''`` (an unset shell
    variable) is refused, never read as all or as the default."""
    if text is not None and not all(f.strip() for f in text.split(",")):
        raise UserError(f"{option} {text!r}: give {what}, separated by commas (e.g. {option} {example}), "
                        f"{otherwise}")


def check_feature_list(text: str | None, otherwise: str) -> None:
    """ValueError unless ``--features`` (``text``; None: not given) names a feature between every comma."""
    check_list(text, "--features", "the features to compare", "x,y,z", otherwise)


def check_output(path: str, option: str, suffixes, what: str, usual: str) -> None:
    """ValueError naming ``option`` unless ``path`` can be a file of one of
    ``suffixes`` (checked before any work, so nothing is written in vain)."""
    if Path(path).is_dir():
        raise UserError(f"{option} {path}: is a folder; give the path of the {what} file to write")
    check_name_length(path)
    if Path(path).suffix.lower() not in suffixes:
        raise UserError(f"{option} {path}: a {what} is written as {', '.join(sorted(suffixes))}; "
                        f"give a path ending in one of these, e.g. {usual}")


def figure_suffixes() -> set[str]:
    """The suffixes of the figure files matplotlib writes (.png, .pdf, .svg, ...)."""
    from matplotlib.backend_bases import FigureCanvasBase

    return {f".{suffix}" for suffix in FigureCanvasBase.get_supported_filetypes()}


def auto_features(args) -> bool:
    """True for ``--features auto``; UserError for ``--alpha`` or
    ``--normalize`` without it."""
    auto = args.features == "auto"
    if not auto and (args.alpha is not None or args.normalize is not None):
        raise UserError("--alpha and --normalize are for --features auto (cgda select's): give "
                        "--features auto, or leave them out")
    return auto


def auto_settings(args) -> dict:
    """The selection's ``alpha`` and ``normalization`` of ``--features auto``."""
    from ...core.selection import ALPHA

    return {"alpha": ALPHA if args.alpha is None else args.alpha, "normalization": args.normalize or "none"}
