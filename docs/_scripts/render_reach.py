"""Draw where the robot can carry the block: ``docs/_static/reach.png``
(run by hand, not by the docs build; a few seconds, no rendering)::

    python docs/_scripts/render_reach.py [--samples 20000]

The default arm's three joints (shoulder pitch and roll, elbow pitch, the
joints a spec drives by default) are drawn uniformly within their control
ranges; for each pose the block's centre, held as it is at the start of an
episode, is placed by the arm's forward kinematics. The picture shows those
centres from above (x, y) and from the side (y, z), with where the camera
sees the block at reset and the paths of the four actions' references.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

STATIC = Path(__file__).resolve().parents[1] / "_static"


def reachable(samples: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(centres (samples, 3), the centre at the start (3,)) of the held block."""
    import mujoco

    from cgda_gym.task.env import CGDAEnv
    from cgda_gym.world.kinematics import frame_in_body

    env = CGDAEnv(action="wax")
    env.reset(seed=0)
    scene, joints = env.scene, env.joints
    model, data = scene.model, scene.data
    obj = model.body("object").id
    held = frame_in_body(data, scene.hand, data.xpos[obj].copy(), np.eye(3))
    start = held.pose(data)[0].copy()
    qpos = data.qpos.copy()
    adr = scene.qpos_indices(joints)
    low, high = (np.asarray(v) for v in zip(*(model.jnt_range[model.joint(j).id] for j in joints)))
    rng = np.random.default_rng(seed)
    work = mujoco.MjData(model)
    centres = np.empty((samples, 3))
    for i, angles in enumerate(rng.uniform(low, high, (samples, len(joints)))):
        work.qpos[:] = qpos
        work.qpos[adr] = angles
        mujoco.mj_kinematics(model, work)
        centres[i] = held.pose(work)[0]
    env.close()
    return centres, start


def main(argv=None) -> int:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import cgda_gym as cg

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=20000)
    args = parser.parse_args(argv)
    centres, start = reachable(args.samples)
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    for ax, (i, j) in zip(axes, ((0, 1), (1, 2))):
        ax.scatter(centres[:, i], centres[:, j], s=1, color="0.75", label="reachable (3 joints)")
        for name, colour in zip(("move", "rotate", "wax", "paint"), ("C0", "C1", "C2", "C3")):
            ref = cg.get_action(name).generalization
            if set("xyz") <= set(ref.names):
                path = ref.g(np.linspace(0, 1, 100))[:, [ref.names.index(f) for f in "xyz"]]
                ax.plot(path[:, i], path[:, j], color=colour, lw=2, label=name)
        ax.plot(start[i], start[j], "k*", ms=12, label="the block at reset")
        ax.set_xlabel(f"{'xyz'[i]} [m]")
        ax.set_ylabel(f"{'xyz'[j]} [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    axes[0].set_title("from above")
    axes[1].set_title("from the side (looking along x)")
    axes[0].legend(fontsize="small", loc="best")
    fig.suptitle("Where the default arm can carry the held block (cgda-gym 0.10)")
    fig.tight_layout()
    out = STATIC / "reach.png"
    fig.savefig(out, dpi=100)
    print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
