"""One run pipeline: execute an action by optimizing the robot's joint
trajectory, from a :class:`~cgda_gym.app.config.RunConfig`.

:func:`run` writes into the config's output folder:

* ``run.json``: the config (so that ``--resume`` needs nothing else);
* ``checkpoint.pkl``: the agent after every evaluation batch (resumable);
* ``result.json``: action, agent, seed, best_discrepancy, evaluations,
  wall_time_s, history, best_genome, reference_discrepancy (the held-out human
  repetition's D) and their ratio, and the provenance: package and library
  versions, the git commit when there is one, the sha256 of the reference;
* ``convergence.png`` (the paper's Fig. 4: best D against evaluations) and
  ``features.png`` (Fig. 5: per feature, reference against executed);
* with ``video``, ``video/`` holds an episode of the best genome.
"""

from __future__ import annotations

import functools
import json
import os
import platform
import subprocess
from dataclasses import replace
from pathlib import Path

from .config import ConfigError, RunConfig

__all__ = ["run", "execute", "resume", "provenance", "CHECKPOINT"]

CHECKPOINT = "checkpoint.pkl"


def execute(action: str = "wax", agent: str = "ga", seed: int = 0, max_evals: int | None = None,
            workers: int = 1, out: str | os.PathLike | None = None, video: bool = False,
            progress: bool = True, agent_options: dict | None = None,
            env_kwargs: dict | None = None, **settings) -> dict:
    """:func:`run` with the config's fields as keyword arguments."""
    config = RunConfig(action=os.fspath(action), agent=agent, seed=seed, max_evals=max_evals,
                       workers=workers, out=os.fspath(out) if out is not None else None, video=video,
                       agent_options=agent_options or {}, env=env_kwargs or {}, **settings)
    return run(config, progress=progress)


def resume(out: str | os.PathLike, progress: bool = True) -> dict:
    """Continue the run in ``out`` from its checkpoint."""
    out = Path(out)
    settings = out / "run.json"
    if not settings.is_file():
        raise FileNotFoundError(f"{out}: no run.json here; is this a cgda execute output folder?")
    config = RunConfig.from_json(settings.read_text(), where=str(settings))
    if config.out_dir.resolve() != out.resolve():
        config = replace(config, out=os.fspath(out))  # the folder moved since
    return run(config, progress=progress, resume=True)


def run(config: RunConfig, *, progress: bool = True, resume: bool = False) -> dict:
    """Run ``config``: optimize, then report into its folder; returns the
    result dictionary (also in ``result.json``). With ``resume``, continue
    from the folder's checkpoint (a fresh start if there is none yet)."""
    import agents
    from agents.loop import load_checkpoint

    from ..task.evaluation import TrajectoryEvaluator
    from ..task.spec import get_action

    out = config.out_dir
    spec = get_action(config.action)
    state = None
    if resume:
        if not agents.factory(config.agent).checkpointable:
            raise ConfigError(f"{out}: {config.agent} runs are not checkpointed and cannot be "
                              "resumed; start the run again")
        if (out / CHECKPOINT).is_file():
            state = load_checkpoint(out / CHECKPOINT)
    else:
        out.mkdir(parents=True, exist_ok=True)
        (out / "run.json").write_text(config.to_json())
    with TrajectoryEvaluator({"action": spec, **config.env}, workers=config.workers,
                             backend=config.backend) as evaluate:
        if state is None:
            problem = agents.Problem(dimension=evaluate.genome_size, seed=config.seed,
                                     x0=evaluate.home_genome, make_env=evaluate.make_env,
                                     batch=config.batch)
            agent, elapsed = agents.make(config.agent, problem, **config.agent_options), 0.0
        else:
            agent, elapsed = state
        outcome = agents.optimize(agent, evaluate, max_evals=config.max_evals, progress=progress,
                                  checkpoint=out / CHECKPOINT if agent.checkpointable else None,
                                  elapsed=elapsed)
    if outcome.agent.result.genome is None:
        raise ConfigError(f"the budget of {config.max_evals} evaluations is smaller than "
                          f"{config.agent}'s first batch of candidates: give more --max-evals")
    return _report(config, spec, outcome, out)


def _report(config: RunConfig, spec, outcome, out: Path) -> dict:
    from ..core.io import fingerprint
    from ..task.env import CGDAEnv
    from ..task.evaluation import rollout
    from .plotting import plot_convergence, plot_features

    result = outcome.agent.result
    env = CGDAEnv(action=spec, **config.env)
    best_d, info = rollout(env, result.genome)
    if abs(best_d - result.value) > 1e-9 * max(1.0, abs(best_d)):
        raise RuntimeError(f"the best genome replays to D = {best_d}, not the {result.value} "
                           "it was scored: the evaluation is not deterministic")
    human = spec.human_discrepancy(env.sample_times / env.sample_times[-1], env.features)
    summary = {
        "action": spec.name, "agent": config.agent, "seed": config.seed,
        "best_discrepancy": result.value, "evaluations": result.evaluations,
        "wall_time_s": outcome.wall_time_s, "history": [list(h) for h in result.history],
        "best_genome": result.genome.tolist(), "reference_discrepancy": human,
        "ratio_to_reference": result.value / human if human else None,
        "stop": {k: str(v) for k, v in outcome.stop.items()},
        "features": list(env.features), "joints": list(env.joints),
        "reference_sha256": fingerprint(env.reference),
        "provenance": provenance(),
    }
    (out / "result.json").write_text(json.dumps(summary, indent=2))
    title = f"{spec.name}: {config.agent}, seed {config.seed}"
    plot_convergence(result.history, out / "convergence.png", human=human, title=title)
    executed = info["trajectory"]
    plot_features(env.sample_times, env.reference_samples, executed.times, executed.values,
                  env.features, out / "features.png", title=f"{spec.name}: D = {result.value:.4g}")
    if config.video:
        _video(spec, config.env, result.genome, out / "video")
    env.close()
    return summary


def _video(spec, env_kwargs: dict, genome, folder: Path) -> None:
    import gymnasium as gym
    from gymnasium.wrappers import RecordVideo

    from ..task.evaluation import rollout

    env = RecordVideo(gym.make("CGDA-v0", action=spec, render_mode="rgb_array", **env_kwargs),
                      str(folder), episode_trigger=lambda e: True, disable_logger=True)
    rollout(env, genome)  # steps through the wrapper, which records
    env.close()


@functools.cache
def provenance() -> dict:
    """What produced a result: package and library versions, the platform, and
    the git commit of the source checkout when there is one."""
    from importlib.metadata import PackageNotFoundError, version

    def installed(name):
        try:
            return version(name)
        except PackageNotFoundError:
            return None

    from .. import __version__
    info = {"cgda_gym": __version__, "python": platform.python_version(),
            "platform": platform.platform()}
    for name in ("mujoco", "numpy", "numba", "scipy", "gymnasium", "cma", "stable-baselines3"):
        info[name] = installed(name)
    info["git_commit"] = _git_commit(Path(__file__).resolve().parents[2])
    return info


def _git_commit(folder: Path) -> str | None:
    if not (folder / ".git").exists():
        return None
    try:
        out = subprocess.run(["git", "-C", str(folder), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=5, stdin=subprocess.DEVNULL)
        dirty = subprocess.run(["git", "-C", str(folder), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=5, stdin=subprocess.DEVNULL)
    except (OSError, subprocess.SubprocessError):
        return None
    if out.returncode != 0:
        return None
    return out.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")

