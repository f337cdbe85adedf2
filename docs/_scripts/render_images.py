"""Render the pictures of the README and the docs into docs/_static/ (run by
hand, not by the docs build: it optimizes each built-in action, about a minute
each on one core, and needs MuJoCo's offscreen rendering, ``MUJOCO_GL=egl`` on
a headless machine)::

    MUJOCO_GL=egl python docs/_scripts/render_images.py [--evals 1500] [--actions wax ...]

* ``scene.png``: the scene from the ``overview`` camera at the start of an episode;
* ``variants/<name>.png``: the same in each scene variant (``cgda variants``);
* ``actions/<name>-execution.png``: six moments of CMA-ES's execution as
  ``cgda execute --agent cmaes --until human-level`` gives it (seed 0, at most
  ``--evals`` episodes, from the better of home and the replayed demonstration,
  the execution objective :data:`~cgda_gym.task.judge.EXECUTION_OBJECTIVE`,
  ``human-level+excess``), from a close free camera on the object;
* ``actions/<name>-reference.png``: the action's reference generalization and
  its held-out human repetition, per feature;
* ``robots/<robot>.png`` and ``robots/<robot>-wax.png``: a robot file's robot
  (``--robots FILE ...``, default ``examples/robots/pusher.toml``) at the start,
  and six moments of CMA-ES's WAX on it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

STATIC = Path(__file__).resolve().parents[1] / "_static"
FRAMES = 6


def _close_camera(env, mujoco):
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = env.unwrapped.data.xpos[env.unwrapped.model.body("object").id] + [0.0, -0.1, 0.05]
    cam.distance, cam.azimuth, cam.elevation = 1.1, 200.0, -15.0
    return cam


def render_execution(name: str, evals: int, out: Path, robot: str | None = None,
                     image: str | None = None) -> None:
    import imageio.v3 as iio
    import mujoco

    import tempfile

    import gymnasium as gym
    from cgda_gym.app.run import execute
    from cgda_gym.task.judge import EXECUTION_OBJECTIVE

    with tempfile.TemporaryDirectory() as folder:   # as cgda execute runs it: from the better start
        result = execute(action=name, agent="cmaes", seed=0, max_evals=evals, out=Path(folder) / "run",
                         progress=False, until="human-level", env_kwargs={"robot": robot} if robot else {})
    genome = np.asarray(result["best_genome"])
    env = gym.make("CGDA-v0", action=name, robot=robot)
    base = env.unwrapped
    env.reset(seed=0)
    cam = _close_camera(env, mujoco)
    renderer = mujoco.Renderer(base.model, height=300, width=300)
    waypoints = genome.reshape(base.n_waypoints, len(base.joints))
    keep = set(np.linspace(0, base.n_waypoints, FRAMES).round().astype(int))
    frames = []
    for k in range(base.n_waypoints + 1):
        if k in keep:
            renderer.update_scene(base.data, camera=cam)
            frames.append(renderer.render().copy())
        if k < base.n_waypoints:
            _, _, _, _, info = env.step(waypoints[k])
    renderer.close()
    gap = np.full((300, 4, 3), 255, dtype=np.uint8)
    strip = np.concatenate([x for f in frames for x in (f, gap)][:-1], axis=1)
    iio.imwrite(out / (image or f"{name}-execution.png"), strip)
    score = base.judge.score(info["trajectory"])
    print(f"{name}: best {EXECUTION_OBJECTIVE} objective {result['best_objective']:.4g} after "
          f"{result['evaluations']} episodes from {result['start']['source']}, first at human level "
          f"after {(result['first_at_human_level'] or {}).get('evaluations')}, D {score.discrepancy:.4g}; "
          f"{score.verdict()}")


def render_reference(name: str, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import cgda_gym as cg
    from cgda_gym.core.feature_space import UNITS

    spec = cg.get_action(name)
    features = list(spec.features)
    tau = np.linspace(0.0, 1.0, 200)
    ref = spec.generalization.select(features)
    fig, axes = plt.subplots(len(features), 1, figsize=(6.4, 1.5 + 1.4 * len(features)), sharex=True,
                             squeeze=False)
    for i, (ax, feature) in enumerate(zip(axes[:, 0], features)):
        ax.plot(tau, ref.g(tau)[:, i], color="tab:red", lw=2, label="reference (generalization)")
        if spec.human is not None:
            human = spec.human.select([feature])
            ax.plot(human.tau, human.values[:, 0], color="grey", lw=1, label="held-out human repetition")
        ax.set_ylabel(f"{feature} [{UNITS[feature]}]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    axes[-1, 0].set_xlabel("rescaled time τ (0: start, 1: end)")
    fig.suptitle(f"{name}: {spec.description}", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / f"{name}-reference.png", dpi=80)
    plt.close(fig)


def render_scene(path: Path, variant: str | None = None, robot: str | None = None) -> None:
    import gymnasium as gym
    import imageio.v3 as iio

    import cgda_gym  # noqa: F401

    env = gym.make("CGDA-v0", action="wax", render_mode="rgb_array", render_resolution=(560, 420),
                   variant=variant, robot=robot)
    env.reset(seed=0)
    iio.imwrite(path, env.render())
    env.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--evals", type=int, default=1500)
    parser.add_argument("--actions", nargs="*", default=["move", "rotate", "wax", "paint"])
    parser.add_argument("--skip-executions", action="store_true")
    parser.add_argument("--robots", nargs="*", default=[str(Path(__file__).resolve().parents[2] / "examples"
                                                            / "robots" / "pusher.toml")])
    args = parser.parse_args()
    (STATIC / "actions").mkdir(parents=True, exist_ok=True)
    (STATIC / "variants").mkdir(parents=True, exist_ok=True)
    render_scene(STATIC / "scene.png")
    from cgda_gym.world.variants import VARIANTS
    for variant in VARIANTS:
        render_scene(STATIC / "variants" / f"{variant}.png", variant)
    from cgda_gym.world.robot import get_robot
    for robot in args.robots:
        (STATIC / "robots").mkdir(parents=True, exist_ok=True)
        name = get_robot(robot).name
        render_scene(STATIC / "robots" / f"{name}.png", robot=robot)
        if not args.skip_executions:
            render_execution("wax", args.evals, STATIC / "robots", robot, f"{name}-wax.png")
    for name in args.actions:
        render_reference(name, STATIC / "actions")
        if not args.skip_executions:
            render_execution(name, args.evals, STATIC / "actions")


if __name__ == "__main__":
    main()
