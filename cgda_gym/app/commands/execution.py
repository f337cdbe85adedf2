"""``cgda execute`` (its run options, ``--resume``, ``--help-agents``),
``cgda score``, ``cgda robots`` and ``cgda variants``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ...errors import UserError
from .summary import advice, budget_note, cost_label, measures, start_note

#: Exit status after Ctrl-C (128 + SIGINT), as shells report it.
INTERRUPTED = 130


def cmd_execute(args) -> int:
    from ..config import RunConfig
    from ...task.judge import verdict_of
    from ..options import env_options, key_values, with_robot, with_variant
    from ..run import CHECKPOINT, RESULT, resume, run

    given = sorted(getattr(args, "given", set()) | ({"overwrite"} if args.overwrite else set()))
    if args.resume is not None:
        if not args.resume.strip():
            raise UserError("--resume needs a folder: the output folder of the run to continue")
        others = [name for name in given if name != "max_evals"]
        if others:
            flags = ", ".join("--" + name.replace("_", "-") for name in others)
            raise UserError(f"--resume {args.resume} continues that run with the settings in its "
                            f"run.json; it takes no other run options but a larger --max-evals "
                            f"(got {flags}): to change them, start a new run with --out")
        where = Path(args.resume)
    else:
        settings = {name: getattr(args, name) for name in _EXECUTE_FIELDS}
        config = RunConfig(**settings, agent_options=key_values(args.agent_option, "--agent-option"),
                           env=with_robot(with_variant(env_options(args.env), args.variant),
                                          args.robot))
        where = config.out_dir
    extend = args.max_evals if args.resume is not None and "max_evals" in given else None
    stored = (where / RESULT).read_bytes() if (where / RESULT).is_file() and not args.overwrite else None
    try:
        result = resume(where, max_evals=extend) if args.resume is not None \
            else run(config, overwrite=args.overwrite)
    except KeyboardInterrupt:
        quiet_interrupt()
        hint = f"; continue with: cgda execute --resume {where}" if (where / CHECKPOINT).is_file() else ""
        print(f"\ninterrupted{hint}", file=sys.stderr)
        return INTERRUPTED
    human = result["reference_discrepancy"]
    score = result["score"]
    source = (score["human"] or {}).get("source", "held-out repetition")
    # (standard output escapes control characters: cli._Printable)
    print(f"{result['action']} by {result['agent']} (seed {result['seed']}): "
          f"{result['objective']} objective{cost_label(result)} {result['best_objective']:.5g} "
          f"after {result['evaluations']} evaluations{budget_note(result)}{start_note(result)}, "
          f"{result['wall_time_s']:.1f} s; "
          f"D = {result['best_discrepancy']:.5g}"
          + (f", the human's ({source}) {human:.5g}" if human else
             " (the action has no held-out repetition and no recorded spread)"))
    print(measures(score))
    # recomputed from the numbers: a stored result's text is data, never display
    verdict = verdict_of(None if score["human"] is None else score["ratios"])
    print(verdict + ("" if score["human"] is None or not score["above_human"] else advice(result, where)))
    if stored is not None and (where / RESULT).is_file() and (where / RESULT).read_bytes() == stored:
        print(f"(this run had finished: its {RESULT} reported, nothing run again; "
              "--overwrite runs it again)")
    print(f"results, plots -> {where}")
    return 0


def quiet_interrupt() -> None:
    """After a first Ctrl-C, ignore further ones: the one line is all that is printed."""
    import signal

    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread
        pass


#: RunConfig fields that are plain command-line options of cgda execute.
_EXECUTE_FIELDS = ("action", "agent", "seed", "max_evals", "batch", "workers", "backend",
                   "ray_address", "out", "video", "init", "until")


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


def add_run_options(p: argparse.ArgumentParser) -> None:
    from ..config import RunConfig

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


class AgentOptionsHelp(argparse.Action):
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


def cmd_score(args) -> int:
    import json

    from ..score import check_result, score_folder

    for folder in args.folders:
        result = score_folder(folder)
        if (Path(folder) / "result.json").is_file():   # the run's own record must agree with its files
            from ..results import RunResult
            check_result(folder, RunResult.read(Path(folder) / "result.json").to_dict(), score=result)
        if args.json:
            print(json.dumps({"folder": folder, **result.to_dict()}))
            continue
        human = result.yardstick.discrepancy if result.yardstick is not None else None
        summary = result.to_dict()
        print(f"{folder}: D = {result.discrepancy:.5g}" + (f", the human's {human:.5g}" if human else ""))
        print("  " + measures(summary))
        print("  " + summary["verdict"])
        if (Path(folder) / "run.json").is_file() and not (Path(folder) / "result.json").is_file():
            print("  (the run is unfinished, or its result.json is gone: this scores the execution "
                  "its files hold, which may be an earlier best than the run's last)")
    return 0


def cmd_robots(args) -> int:
    """``cgda robots [FILE ...]``: the built-in robots, a line each; or each
    robot file given, composed into the world and checked."""
    from ...world.robot import ROBOTS, get_robot

    if not args.files:
        width = max(map(len, ROBOTS))
        for name in ROBOTS:
            print(f"{name:<{width}}  {get_robot(name).description}")
        return 0
    from ...world.scene import Scene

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
    from ...world.variants import VARIANTS

    width = max(map(len, VARIANTS))
    for name, variant in VARIANTS.items():
        print(f"{name:<{width}}  {variant.description}")
    return 0
