"""The argparse types (an integer or a number within bounds, a resolution)
and the option groups that several ``cgda`` commands share: reading
trajectory files, generalization, the camera, ``--overwrite``."""

from __future__ import annotations

import argparse

from ...validation import check_int

#: The most repetitions ``cgda demos`` and ``cgda demo-recognition`` record per action.
MAX_DEMOS = 1000


def integer(minimum: int, maximum: int | None = None):
    """An argparse type: an integer within [minimum, maximum], else a message saying the range."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        return check_int(value, "", minimum, maximum, error=argparse.ArgumentTypeError)
    return parse


def number(above: float | None = None):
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


OVERWRITE_HELP = ("replace files that cgda did not write, or that were changed since (without it "
                   "they are refused; files cgda wrote are replaced anyway, inputs never)")


def add_load_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("reading trajectory files")
    g.add_argument("--time-column", help="index or header name of the time column "
                   "(default: the column named time, else 0)")
    g.add_argument("--columns", help="comma-separated indices or names of the feature "
                   "columns (default: all but time)")
    g.add_argument("--names", help="comma-separated names for the feature columns")


def add_generalize_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("generalization")
    g.add_argument("--interval", type=float, default=None,
                   help="seconds per interval; K = mean duration / interval (default 1)")
    g.add_argument("--n-intervals", type=int, help="the number of intervals K itself")
    g.add_argument("--kernel", default=None, help="radial basis function (default linear)")
    g.add_argument("--anchor-ends", action="store_true",
                   help="start and end at the demonstrations' mean first and last frames (beyond "
                        "the paper; the shipped references do; default: the paper's clamped ends)")


def add_auto_options(p: argparse.ArgumentParser, what: str) -> None:
    """``--alpha`` and ``--normalize`` of ``--features auto``; ``what`` says
    what the selection picks for the command."""
    g = p.add_argument_group(f"--features auto: {what}")
    g.add_argument("--alpha", type=number(), help="cgda select's --alpha (default 0.5)")
    g.add_argument("--normalize", choices=NORMALIZATIONS, help="cgda select's --normalize (default none)")


def _resolution(text: str) -> tuple[int, int]:
    width, sep, height = text.lower().partition("x")
    if not sep or not width.isdigit() or not height.isdigit():
        raise argparse.ArgumentTypeError(f"resolution {text!r}: expected WIDTHxHEIGHT, e.g. 160x120")
    return int(width), int(height)


def camera_kwargs(args) -> dict:
    from ...world.camera import KinectNoise
    width, height = args.resolution
    return {"width": width, "height": height, "backend": args.backend,
            "noise": KinectNoise() if args.noise else None}


def add_camera_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("camera")
    g.add_argument("--backend", default="raycast", choices=("raycast", "opengl"))
    g.add_argument("--resolution", type=_resolution, default=(160, 120), help="WIDTHxHEIGHT (default 160x120)")
    g.add_argument("--noise", action="store_true", help="Kinect-like depth noise")
