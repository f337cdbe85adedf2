"""Does ROTATE's objective prefer turning the block in place? A hand-made check.

The robot holds the block, and ROTATE drives the shoulder's roll, the elbow
and the wrist's yaw, whose axis runs through the block: holding the first two
at home and ramping the yaw turns the block where it is. This script sweeps
the yaw's last waypoint (a linear ramp from home, 41 values), keeps the best
by the execution objective, and prints its objective, its paper's D, each
feature's D and how far the block's centre strays from its start, beside the
same figures of the held-out human repetition, and the paper's D taken in
units of each feature's spread (the path error's scales, 1 cm for the
centroid). Compare them with the ``paper`` preset's ROTATE runs
(``best_objective`` and ``discrepancy_per_feature`` in their result.json): an
objective that agents lower further by carrying the block about is one that
does not see the block leave its place.

    python benchmarks/rotate_in_place.py
"""

from __future__ import annotations

import numpy as np


def main() -> None:
    from cgda_gym.core.dtw import discrepancy
    from cgda_gym.core.paths import feature_scales
    from cgda_gym.task.env import CGDAEnv
    from cgda_gym.task.evaluation import TrajectoryEvaluator, rollout
    from cgda_gym.task.judge import EXECUTION_OBJECTIVE

    options = {"action": "rotate", "objective": EXECUTION_OBJECTIVE}
    env = CGDAEnv(**options)
    yaw = list(env.joints).index("wrist_yaw")
    with TrajectoryEvaluator(options) as evaluate:
        home = evaluate.home_genome.reshape(env.n_waypoints, -1)
        ramp = np.linspace(0.1, 1.0, env.n_waypoints)
        genomes = []
        for end in np.linspace(-1.0, 1.0, 41):
            genome = home.copy()
            genome[:, yaw] = home[0, yaw] + (end - home[0, yaw]) * ramp
            genomes.append(genome.reshape(-1))
        values = evaluate(np.array(genomes))
    best = int(np.argmin(values))
    value, info = rollout(env, genomes[best])
    executed = info["trajectory"]
    human = env.judge.human_samples
    _, human_per_feature = discrepancy(human, env.reference_samples, per_feature=True)
    centre = [executed.names.index(k) for k in ("x", "y", "z")]

    def strays(values) -> float:
        xyz = np.asarray(values)[:, centre]
        return float(np.linalg.norm(xyz - xyz[0], axis=1).max())

    print(f"in place (yaw ramp to {np.linspace(-1, 1, 41)[best]:+.2f}): {EXECUTION_OBJECTIVE} = "
          f"{value:.4f}, paper's D = {info['discrepancy']:.4f}, centre strays "
          f"{100 * strays(executed.values):.1f} cm")
    print("  D per feature:", ", ".join(f"{f} {d:.4f} ({d / h:.2f}x the human's)" for f, d, h in
                                       zip(env.features, info["discrepancy_per_feature"],
                                           human_per_feature)))
    print(f"human repetition: centre strays {100 * strays(human):.1f} cm")
    scales = feature_scales(env.reference, env.features)  # the path error's units
    print("D in units of each feature's spread (sum of D_f / scale_f): in place "
          f"{np.sum(info['discrepancy_per_feature'] / scales):.3f}, human repetition "
          f"{np.sum(human_per_feature / scales):.3f}")
    env.close()


if __name__ == "__main__":
    main()
