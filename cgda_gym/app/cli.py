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

This module builds the parser and runs a command, catching what it raises;
the commands themselves are in :mod:`cgda_gym.app.commands`.
"""

from __future__ import annotations

import argparse
import os
import sys

from ..errors import UserError
from ..validation import printable
from .commands.arguments import (ACCEPT_DEFAULT, MAX_DEMOS, NORMALIZATIONS, OVERWRITE_HELP, add_auto_options,
                                 add_camera_options, add_generalize_options, add_load_options, integer,
                                 number)
from .commands.data import cmd_demos, cmd_generalize, cmd_select, cmd_spec
from .commands.execution import (INTERRUPTED, AgentOptionsHelp, add_run_options, cmd_execute, cmd_robots,
                                 cmd_score, cmd_variants, quiet_interrupt)
from .commands.recognition import cmd_demo_recognition, cmd_loo, cmd_recognize
from .naming import command_line
from .process import keep_mujoco_log_on_console, wind_down_on_sigterm

__all__ = ["main"]

#: What the command line reports as the user's error, in one line ``cgda COMMAND: error: ...``:
#: a UserError, and an OSError (a file system's error, which names the path). Anything else is a
#: bug of ours, reported as one (``--debug`` for its traceback).
USER_ERRORS = (UserError, OSError)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="cgda", description="Continuous Goal-Directed Actions")
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of an error (cgda COMMAND: error: ... without it)")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("generalize", help="generalize demonstrations into one trajectory")
    p.add_argument("files", nargs="+", metavar="FILE", help="demonstration trajectories")
    p.add_argument("-o", "--output", required=True, help="where to save the generalization (.npz)")
    p.add_argument("--plot", help="also save a figure of demos and generalization (.png)")
    p.add_argument("--features", help="comma-separated features generalized (default: all the files "
                   "have); auto: those and the demonstrations that cgda select keeps")
    add_auto_options(p, "the features and demonstrations cgda select keeps")
    p.add_argument("--overwrite", action="store_true", help=OVERWRITE_HELP)
    add_load_options(p)
    add_generalize_options(p)
    p.set_defaults(run=cmd_generalize)

    p = sub.add_parser("select", help="which features and demonstrations are consistent "
                                      "(the lab's dissimilarity mapping filtering)")
    p.add_argument("files", nargs="*", metavar="FILE", help="demonstration trajectories")
    p.add_argument("--xgnitive", metavar="ACTION:SENSOR",
                   help="the lab's ICRA 2018 recordings instead of files, e.g. iron:teo/rightArm")
    p.add_argument("--dataset", help="with --xgnitive: the xgnitive-icra2018 folder (default: "
                   "$CGDA_XGNITIVE, else ../shared/datasets/xgnitive-icra2018)")
    p.add_argument("--alpha", type=number(),
                   help="drop what has a z-score of its dissimilarity above this (default 0.5, the lab's)")
    p.add_argument("--normalize", choices=NORMALIZATIONS, default="none",
                   help="the columns first: each demonstration's to [0, 1] (minmax), to mean 0 and "
                        "variance 1 (standardize), or all divided by the column's maximum (whole); "
                        "default none")
    p.add_argument("--plot", help="also save the z-scores as bars with the threshold (.png)")
    p.add_argument("--overwrite", action="store_true", help=OVERWRITE_HELP)
    p.add_argument("--json", action="store_true", help="the result as one JSON object")
    add_load_options(p)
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
    add_auto_options(p, "the features and demonstrations cgda select keeps")
    p.add_argument("--joints", help="comma-separated arm joints driven (default: the shoulder and elbow)")
    p.add_argument("--overwrite", action="store_true", help=OVERWRITE_HELP)
    add_load_options(p)
    add_generalize_options(p)
    p.set_defaults(run=cmd_spec, anchor_ends=True)

    p = sub.add_parser("recognize", help="classify trajectories against generalized actions")
    p.add_argument("--reference", action="append", required=True, metavar="ACTION|NAME=FILE[,FILE...]",
                   help="an action: a registered action's name or spec file, a saved "
                        "generalization, or demonstrations to generalize (repeat for each action)")
    p.add_argument("queries", nargs="+", metavar="QUERY", help="trajectories to recognize")
    p.add_argument("--features", help="compare only these comma-separated feature names; auto: "
                   "those that cgda select keeps for every action, and each action's demonstrations "
                   "that it keeps (every --reference given as NAME=FILE,FILE,...)")
    add_auto_options(p, "the features kept for every action, and each action's demonstrations")
    p.add_argument("--window", type=int, help="Sakoe-Chiba radius in samples (default: none)")
    p.add_argument("--online", action="store_true",
                   help="feed each query frame by frame, as a camera gives them: the label as it "
                        "unfolds, when it was decided, and the labels at 25, 50, 75 and 100 %% of it")
    p.add_argument("--open-set", action="store_true",
                   help="label 'none' a query beyond every action's acceptance thresholds (set from "
                        "each action's demonstrations, leave-one-out: give each as NAME=FILE,FILE,...)")
    p.add_argument("--accept", type=number(above=0.0),
                   help=f"with --open-set: the thresholds, in units of the largest leave-one-out D "
                        f"of each feature's displacement (default {ACCEPT_DEFAULT:g})")
    p.add_argument("--json", action="store_true", help="the result as one JSON object")
    add_load_options(p)
    add_generalize_options(p)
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
    p.add_argument("-n", type=integer(1, MAX_DEMOS), default=7,
                   help=f"repetitions (default 7, at most {MAX_DEMOS})")
    p.add_argument("--seed", type=integer(0), default=0,
                   help="seeds the repetitions' variability (default 0)")
    p.add_argument("-o", "--output", required=True, help="folder for the CSV files (ACTION-1.csv, "
                   "ACTION-2.csv, ...) and the plot")
    p.add_argument("--overwrite", action="store_true", help=OVERWRITE_HELP)
    p.add_argument("--arm", action="store_true", help="perform with the robot's arm, and write "
                   "beside each ACTION-k.csv the arm's ACTION-k-arm.csv: time and x, y, z of "
                   "shoulder, elbow, wrist and hand tip (shoulder_x ... hand_z), and ACTION-arm.png")
    add_camera_options(p)
    p.set_defaults(run=cmd_demos)

    p = sub.add_parser("demo-recognition", help="the paper's recognition experiment (Tables II, III) "
                       "on scripted demonstrations")
    p.add_argument("--seeds", type=integer(0), nargs="+", default=[0, 1, 2],
                   help="one experiment per seed (default 0 1 2)")
    p.add_argument("-n", type=integer(2, MAX_DEMOS), default=7,
                   help="repetitions per action; the last is the query (default 7)")
    p.add_argument("--spatial", choices=("world-m", "camera-mm"), default="world-m",
                   help="x, y, z in the world frame in metres (default), or in the camera's "
                        "optical frame in millimetres, the paper's sensor units")
    p.add_argument("--arm", action="store_true", help="the demonstrations performed with the arm: "
                   "Table IV (the arm's shoulder, elbow, wrist and hand paths) beside Table II "
                   "(the object's features of the same repetitions)")
    p.add_argument("--features", choices=("auto",),
                   help="auto: one more table, of the features that cgda select keeps for every "
                        "action (with --arm, of the object's and the arm's together) and each "
                        "action's demonstrations that it keeps")
    add_auto_options(p, "the features kept for every action, and each action's demonstrations")
    add_camera_options(p)
    p.set_defaults(run=cmd_demo_recognition)

    p = sub.add_parser("score", help="re-score cgda execute output folders from their files alone")
    p.add_argument("folders", nargs="+", metavar="DIR", help="cgda execute output folders")
    p.add_argument("--json", action="store_true", help="one JSON object per folder")
    p.set_defaults(run=cmd_score)

    p = sub.add_parser("execute", help="execute an action: optimize the robot's joint trajectory")
    p.add_argument("--help-agents", action=AgentOptionsHelp, nargs=0,
                   help="print the built-in agents' options (for --agent-option) and exit")
    add_run_options(p)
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
    down is ignored, so the one line of a Ctrl-C is all that is printed. A
    SIGTERM (``kill``, a batch system's time limit) winds down as a Ctrl-C
    does: checkpoint written, lock released, nothing half-written left."""
    wind_down_on_sigterm()
    sys.exit(_main(None))


#: Where an unexpected error is to be reported (the last line of defence of :func:`_main`).
REPORT_TO = ("please report it, with the command and this line, to the cgda-gym developers "
             "(the repository's issues); --debug shows the traceback")


#: The values of MUJOCO_GL that MuJoCo takes on Linux (mujoco.rendering's own list).
MUJOCO_GL_VALUES = ("egl", "osmesa", "glfw", "glx", "enable", "enabled", "on", "true", "1", "",
                    "disable", "disabled", "off", "false", "0")


def _check_environment() -> None:
    """UserError naming the environment variable that MuJoCo would refuse
    deep inside a run (a user's setting, not a bug of ours); matplotlib is
    set to its file backend, and MuJoCo's warnings (an unstable simulation)
    go to the console alone, never to a MUJOCO_LOG.TXT in the folder the
    command was started from."""
    # cgda only writes figures (matplotlib's Agg): a backend of the user's, valid or not, is not used
    os.environ["MPLBACKEND"] = "Agg"
    gl = os.environ.get("MUJOCO_GL")
    if gl is not None and sys.platform.startswith("linux") and gl.lower().strip() not in MUJOCO_GL_VALUES:
        raise UserError(f"the environment variable MUJOCO_GL={gl!r} is not one MuJoCo takes: use "
                        "egl (headless, software or GPU), osmesa or glfw, or unset it (cgda then "
                        "picks egl when there is no display)")
    keep_mujoco_log_on_console()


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
    for stream in (sys.stdout, sys.stderr):   # a terminal in ASCII (PYTHONIOENCODING=ascii) gets \xe9
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")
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
        quiet_interrupt()
        print(f"\ncgda {args.command}: interrupted", file=sys.stderr)
        return INTERRUPTED
    except BrokenPipeError:   # the reader of the output went away (cgda ... | head): as other tools, quietly
        sys.stdout = open(os.devnull, "w")
        return 141
    except USER_ERRORS as err:
        if args.debug:
            raise
        message = command_line(err)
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
