"""``cgda execute``: execute an action by optimizing the robot's joint trajectory.

Writes into the output folder:

* ``run.json``: the settings (so that ``--resume`` needs nothing else);
* ``checkpoint.pkl``: the agent after every evaluation batch (resumable);
* ``result.json``: action, agent, seed, best_discrepancy, evaluations,
  wall_time_s, history, best_genome, reference_discrepancy and their ratio;
* ``convergence.png`` (the paper's Fig. 4: best D against evaluations) and
  ``features.png`` (Fig. 5: per feature, reference against executed);
* with ``video``, ``video/`` holds an episode of the best genome.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

__all__ = ["execute", "resume", "reference_discrepancy"]

CHECKPOINT = "checkpoint.pkl"


def checkpointable(agent: str) -> bool:
    """Whether the loop pickles agent ``agent`` (stable-baselines3 models are not)."""
    from agents.registry import factory
    return getattr(factory(agent), "checkpointable", True)


def reference_discrepancy(env) -> float:
    """D of the held-out human repetition of a built-in action against the
    environment's reference, sampled like an episode (the held-out recording
    resampled at the episode's normalized frame times): how close a human
    repetition comes."""
    from ..core.dtw import discrepancy
    from ..task.references import load_held_out

    demo = load_held_out(env.action_name).select(list(env.features))
    tau = env.sample_times / env.sample_times[-1]
    resampled = np.column_stack([np.interp(tau, demo.tau, demo.values[:, d])
                                 for d in range(demo.n_features)])
    return discrepancy(resampled, env._ref)


def execute(action: str = "wax", agent: str = "ga", seed: int = 0, max_evals: int | None = None,
            workers: int = 1, out: str | os.PathLike = "runs/execute", video: bool = False,
            progress: bool = True, agent_options: dict | None = None,
            env_kwargs: dict | None = None) -> dict:
    """Run an agent on ``CGDA-v0`` and write the results into ``out``; returns
    the result dictionary (also in ``out/result.json``)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    settings = {"action": action, "agent": agent, "seed": seed, "max_evals": max_evals,
                "workers": workers, "video": video, "agent_options": agent_options or {},
                "env_kwargs": env_kwargs or {}}
    (out / "run.json").write_text(json.dumps(settings, indent=2))
    return _run(settings, out, progress, None)


def resume(out: str | os.PathLike, progress: bool = True) -> dict:
    """Continue the run in ``out`` from its checkpoint."""
    from agents import load_checkpoint

    out = Path(out)
    if not (out / "run.json").is_file():
        raise FileNotFoundError(f"{out}: no run.json here; is this a cgda execute output folder?")
    settings = json.loads((out / "run.json").read_text())
    if not checkpointable(settings["agent"]):
        raise ValueError(f"{out}: {settings['agent']} runs are not checkpointed and cannot be "
                         "resumed; start the run again")
    state = load_checkpoint(out / CHECKPOINT) if (out / CHECKPOINT).is_file() else None
    return _run(settings, out, progress, state)


def _run(settings: dict, out: Path, progress: bool, state) -> dict:
    import agents
    from ..task.evaluation import TrajectoryEvaluator

    env_kwargs = {"action": settings["action"], **settings["env_kwargs"]}
    with TrajectoryEvaluator(env_kwargs, workers=settings["workers"]) as evaluate:
        if state is None:
            agent, elapsed = agents.make(settings["agent"], evaluate.genome_size, settings["seed"],
                                         x0=evaluate.home_genome, env_kwargs=env_kwargs,
                                         **settings["agent_options"]), 0.0
        else:
            agent, elapsed = state
        run = agents.optimize(agent, evaluate, max_evals=settings["max_evals"], progress=progress,
                              checkpoint=out / CHECKPOINT, elapsed=elapsed)
    if run.agent.result.genome is None:
        raise ValueError(f"the budget of {settings['max_evals']} evaluations is smaller than "
                         f"{settings['agent']}'s first batch of candidates: give more --max-evals")
    return _report(settings, run, env_kwargs, out)


def _report(settings: dict, run, env_kwargs: dict, out: Path) -> dict:
    from ..task.demos import ACTIONS
    from ..task.env import CGDAEnv
    from ..task.evaluation import rollout

    result = run.agent.result
    env = CGDAEnv(**env_kwargs)
    best_d, info = rollout(env, result.genome)
    reference = reference_discrepancy(env) if env.action_name in ACTIONS else None
    summary = {
        "action": settings["action"], "agent": settings["agent"], "seed": settings["seed"],
        "best_discrepancy": result.value, "evaluations": result.evaluations,
        "wall_time_s": run.wall_time_s, "history": [list(h) for h in result.history],
        "best_genome": result.genome.tolist(), "reference_discrepancy": reference,
        "ratio_to_reference": result.value / reference if reference else None,
        "stop": {k: str(v) for k, v in run.stop.items()},
        "features": list(env.features), "joints": list(env.joints),
    }
    if abs(best_d - result.value) > 1e-9 * max(1.0, abs(best_d)):
        raise RuntimeError(f"the best genome replays to D = {best_d}, not the {result.value} "
                           "it was scored: the evaluation is not deterministic")
    (out / "result.json").write_text(json.dumps(summary, indent=2))
    _plots(summary, env, info["trajectory"], out)
    if settings.get("video"):
        _video(env_kwargs, result.genome, out / "video")
    env.close()
    return summary


def _plots(summary: dict, env, executed, out: Path) -> None:
    from .plotting import _pyplot

    plt = _pyplot()
    history = np.array(summary["history"])
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.step(history[:, 0], history[:, 1], where="post", color="C3")
    if summary["reference_discrepancy"]:
        ax.axhline(summary["reference_discrepancy"], color="0.4", ls="--", label="held-out human repetition")
        ax.legend()
    ax.set(xlabel="evaluations", ylabel="best discrepancy D", yscale="log",
           title=f"{summary['action']}: {summary['agent']}, seed {summary['seed']}")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "convergence.png", dpi=110)
    plt.close(fig)

    n = len(env.features)
    fig, axes = plt.subplots(n, 1, figsize=(6, 1.9 * n + 0.6), sharex=True, squeeze=False)
    for d, ax in enumerate(axes[:, 0]):
        ax.plot(env.sample_times, env._ref[:, d], color="0.4", lw=2, label="reference (generalization)")
        ax.plot(executed.times, executed.values[:, d], color="C3", label="executed (camera)")
        ax.set_ylabel(env.features[d])
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize="small")
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{summary['action']}: D = {summary['best_discrepancy']:.4g}")
    fig.tight_layout()
    fig.savefig(out / "features.png", dpi=110)
    plt.close(fig)


def _video(env_kwargs: dict, genome, folder: Path) -> None:
    import gymnasium as gym
    from gymnasium.wrappers import RecordVideo

    from ..task.evaluation import rollout

    env = RecordVideo(gym.make("CGDA-v0", render_mode="rgb_array", **env_kwargs), str(folder),
                      episode_trigger=lambda e: True, disable_logger=True)
    rollout(env, genome)  # steps through the wrapper, which records
    env.close()
