"""What a checkpoint of an RL run costs: the state written after every tell
(:mod:`agents.snapshot`) against the training it follows.

For PPO and SAC on WAX (4 environments, the ``rl`` preset's), one chunk of
training (100 episodes, 1,000 steps) is timed, then the checkpoint written
after it: ``get_state()``, packing and the atomic write (fsync included).
SAC's state holds its replay buffer, which grows with the run, so SAC's is
also timed with the buffer as full as it is at the end of the preset's
100,000 steps (and at a quarter and a half of that; the rows are copies of
the real ones, which does not change the cost of writing them). Reported as
milliseconds and as a fraction of one chunk's training, both within one run
(the machine is shared and noisy: compare the ratios).

    python benchmarks/bench_checkpoint.py
    python benchmarks/bench_checkpoint.py --repeats 5 --n-envs 4
"""

from __future__ import annotations

import argparse
import functools
import tempfile
import time
from pathlib import Path

import numpy as np


def _write(agent, log, path, repeats: int) -> tuple[float, int]:
    """(median seconds, bytes) of writing the agent's checkpoint ``repeats`` times."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        log.save(path, 0.0, state=agent.get_state())
        times.append(time.perf_counter() - start)
    return float(np.median(times)), (path.with_name(log.state["file"])).stat().st_size


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--n-envs", type=int, default=4)
    args = parser.parse_args(argv)

    import agents
    from agents.checkpoint import Checkpoint, agent_class
    from cgda_gym.task.env import CGDAEnv
    from cgda_gym.task.evaluation import TrajectoryEvaluator

    with TrajectoryEvaluator({"action": "wax"}) as evaluate, tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "checkpoint.npz"
        for name in ("ppo", "sac"):
            problem = agents.Problem(dimension=evaluate.genome_size, seed=0,
                                     make_env=functools.partial(CGDAEnv, action="wax", ground_truth=False))
            agent = agents.make(name, problem, n_envs=args.n_envs)
            agent.ask()  # set up and warm up
            start = time.perf_counter()
            genome = agent.ask()
            chunk = time.perf_counter() - start
            agent.tell(genome, evaluate(genome))
            log = Checkpoint(agent=agent_class(agent), dimension=agent.dimension)
            log.record(genome, [0.0], agent.result.evaluations)
            rows = [None]
            if name == "sac":
                rows += [25_000 // args.n_envs * k for k in (1, 2, 4)]  # steps / n_envs rows
            for fill in rows:
                label = name
                if fill is not None:
                    buffer = agent.model.replay_buffer
                    for key in ("observations", "next_observations", "actions", "rewards", "dones",
                                "timeouts"):
                        array = getattr(buffer, key)
                        array[:fill] = np.resize(array[:buffer.pos], (fill, *array.shape[1:]))
                    buffer.pos = fill
                    label = f"sac, buffer of {fill * args.n_envs:,} steps"
                seconds, size = _write(agent, log, path, args.repeats)
                print(f"{label:34s} state {size / 2**20:7.1f} MiB, write {seconds * 1e3:7.1f} ms "
                      f"= {seconds / chunk:6.1%} of a chunk's training ({chunk:.2f} s)")
            agent.eval_env.close()


if __name__ == "__main__":
    main()
