"""The environment pages, as Gymnasium's are made (``docs/_scripts/gen_mds.py``
there): ``CGDA-v0``'s page is its class docstring, headed by a table of its
spaces from a live instance; each registered built-in action gets a page from
its :class:`~cgda_gym.task.spec.ActionSpec`, its environment and its pictures
(``docs/_static/actions/``, made by ``render_images.py``).

    python docs/_scripts/gen_environments.py [OUT]     # default: docs/generated
"""

from __future__ import annotations

import inspect
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
STATIC = ROOT / "docs" / "_static" / "actions"


def _space(space) -> str:
    return f"`Box({space.low.min():g}, {space.high.max():g}, {space.shape}, {space.dtype})`" \
        if space.shape and len(set(space.low)) == 1 else f"`Box(shape={space.shape}, {space.dtype})`"


def env_page() -> str:
    from cgda_gym.task.env import CGDAEnv

    env = CGDAEnv()
    doc = inspect.cleandoc(CGDAEnv.__doc__)
    lines = ["# CGDA-v0", "",
             "![The scene](../../_static/scene.png)", "",
             "| | |", "|---|---|",
             f"| Action Space | {_space(env.action_space)} (the default action, `wax`) |",
             f"| Observation Space | `Box({env.observation_space.shape}, float32)` (`wax`) |",
             '| import | `gymnasium.make("CGDA-v0", action="wax")` |',
             f"| entry point | `cgda_gym.task.env:CGDAEnv` |",
             f"| vector entry point | `cgda_gym.task.vector_env:CGDAVectorEnv` |",
             f"| render modes | {', '.join(env.metadata['render_modes'])} |",
             "", "This page is the class docstring of `cgda_gym.task.env.CGDAEnv`.", "", doc, ""]
    env.close()
    return "\n".join(lines)


def _in_place(spec) -> str:
    from cgda_gym.core.paths import SPATIAL

    if not spec.in_place:
        return "no"
    if set(SPATIAL) <= set(spec.features):
        return "yes: the object should stay where it is, and the score measures how far its centre strays"
    return ("yes: the object should stay where it is (its centre is not among the features compared, "
            "so the score does not measure its stray)")


def _yardstick(yardstick, path_features) -> str:
    """The yardstick's measures, as an episode's frames sample it."""
    if yardstick is None:
        return "none"
    parts = [f"the {yardstick.source}: D = {yardstick.discrepancy:.4g}"]
    if yardstick.time_error is not None:
        parts.append(f"time error {yardstick.time_error:.3g} and path error {yardstick.path_error:.3g} "
                     f"(in {', '.join(path_features)}, units of the reference's spread)")
    if yardstick.stray is not None:
        parts.append(f"its centre strays {100 * yardstick.stray:.2g} cm")
    return "; ".join(parts) + ", sampled as an episode's frames are"


def action_page(spec) -> str:
    import gymnasium as gym
    import numpy as np

    from cgda_gym.core.feature_space import UNITS
    from cgda_gym.task.judge import EXECUTION_OBJECTIVE

    env = gym.make(spec.gym_id)
    base = env.unwrapped
    yardstick = base.judge.yardstick  # the held-out human repetition at the episode's frames
    gen = spec.generalization
    start = spec.start
    if start.grasped:
        how = "the object welded in the hand, the arm at `home`"
    else:
        how = "the object released" + (f" at {list(start.object_position)} (m, world frame)"
                                        if start.object_position else "")
        how += ", held still (the fixture)" if start.fixed else ""
        how += ("; the arm at " + ", ".join(f"`{j}` {a:.4g} rad" for j, a in start.arm)) if start.arm else ""
    rows = [("Gymnasium id", f'`gymnasium.make("{spec.gym_id}")` or `gymnasium.make("CGDA-v0", action="{spec.name}")`'),
            ("command line", f"`cgda execute --action {spec.name}`"),
            ("what it is", spec.description),
            ("features compared", ", ".join(f"`{f}` ({UNITS[f]})" for f in spec.features)),
            ("path features", ", ".join(f"`{f}`" for f in (spec.path_features or spec.features))),
            ("joints driven", ", ".join(f"`{j}`" for j in spec.joints)),
            ("tracked body", f"`{spec.tracked_body}`"),
            ("start", how),
            ("paints", "yes: the nozzle on the back of the hand sprays the tracked body's tiles"
             if spec.paints else "no"),
            ("in place", _in_place(spec)),
            ("reference", f"K = {len(gen.points)} interval averages over {gen.duration:.3g} s, "
             f"generalized from {gen.n_demos} scripted demonstrations"),
            ("episode", f"{base.n_waypoints} waypoints, {len(base.sample_times)} camera frames at "
             f"{1 / base.frame_dt:g} Hz"),
            ("Action Space", _space(env.action_space)),
            ("Observation Space", f"`Box({env.observation_space.shape}, float32)`"),
            ("the yardstick", _yardstick(yardstick, base.judge.path_features))]
    env.close()
    lines = [f"# {spec.name}: {spec.gym_id}", "", "| | |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in rows]
    lines.append("")
    if (STATIC / f"{spec.name}-execution.png").is_file():
        lines += ["## An execution", "",
                  f"![{spec.name} executed](../../_static/actions/{spec.name}-execution.png)", "",
                  "Six moments of CMA-ES's execution as `cgda execute --agent cmaes --until "
                  "human-level` gives it (seed 0, objective "
                  f"`{EXECUTION_OBJECTIVE}`, from the better of home and the replayed "
                  "demonstration, stopped when first at human level on every measure; drawn by "
                  "cgda-gym 0.10), from a free camera near the object "
                  "(`docs/_scripts/render_images.py`).", ""]
    if (STATIC / f"{spec.name}-reference.png").is_file():
        lines += ["## The reference and the human yardstick", "",
                  f"![{spec.name} reference](../../_static/actions/{spec.name}-reference.png)", "",
                  "The reference generalization against rescaled time, and the held-out human "
                  "repetition: scored as an execution is, it is the yardstick of every "
                  "execution's measures ({doc}`../../concepts`).", ""]
    lines += ["## Try it", "", "```sh",
              f"cgda execute --action {spec.name} --agent cmaes --max-evals 1500",
              "```", ""]
    return "\n".join(lines)


def main(out: Path | str = ROOT / "docs" / "generated") -> list[str]:
    from cgda_gym.task import actions

    out = Path(out) / "environments"
    out.mkdir(parents=True, exist_ok=True)
    (out / "cgda-v0.md").write_text(env_page(), encoding="utf-8")
    names = ["cgda-v0"]
    for spec in actions.BUILTIN:
        (out / f"{spec.name}.md").write_text(action_page(spec), encoding="utf-8")
        names.append(spec.name)
    module = inspect.cleandoc(actions.__doc__)
    index = ["# Environments and actions", "",
             "One environment, `CGDA-v0`, takes the action as an argument; every registered "
             "action also has an id of its own, `CGDA-<Name>-v0`. The built-in actions, from "
             "the docstring of `cgda_gym.task.actions`:", "", "```{eval-rst}", module, "```", "",
             "```{toctree}", ":maxdepth: 1", ""] + names + ["```", ""]
    (out / "index.md").write_text("\n".join(index), encoding="utf-8")
    return names


if __name__ == "__main__":
    print("\n".join(main(*sys.argv[1:])))
