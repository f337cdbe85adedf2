"""A run's report: the stored result of a finished run, checked against its
folder (:func:`finished`), and, once a run has ended, what it writes (:func:`report`):
the scored files, ``result.json`` (:class:`~cgda_gym.app.results.RunResult`),
the plots, the video and ``index.md``, with the :func:`provenance` of the
result (package and library versions, the git commit of the checkout).
"""

from __future__ import annotations

import functools
import json
import platform
import subprocess
from pathlib import Path

from .config import ConfigError, RunConfig
from .naming import named
from .run_files import CHECKPOINT, FILES, INDEX, PLOTS, RESULT, SETTINGS, VIDEO

__all__ = ["finished", "beyond_a_larger_budget", "report", "provenance"]


def finished(config: RunConfig, out: Path) -> dict | None:
    """The stored result when ``out`` holds this run finished (None if it has
    no result.json); ConfigError when its result.json is not this run's."""
    path = out / RESULT
    if not path.is_file():
        return None
    from .results import ResultError, RunResult

    def again(say):
        return f"add {say('overwrite', True)} to run it again, or give another {say('out')}"

    try:
        result = RunResult.read(path).to_dict()
    except ResultError as err:
        raise named(ConfigError, lambda say, err=err: f"{say.of(err)}: {again(say)}") from None
    recorded = result["config"]
    differences = config.differences(recorded)
    wrong = beyond_a_larger_budget(differences)
    if len(wrong) < len(differences):
        return None   # the run was given a larger budget since (--resume --max-evals): unfinished again
    if wrong:
        raise named(ConfigError, lambda say: f"{path} was written for " + "; ".join(
            f"{key} {old!r}, {SETTINGS} says {new!r}" for key, old, new in wrong) + f": {again(say)}")
    for key in ("agent", "seed"):   # (its action is the spec's name, the config's may be its file)
        if result[key] != recorded.get(key):
            raise named(ConfigError, lambda say: f"{path}: its {key} is {result[key]!r}, its config's "
                        f"{recorded.get(key)!r}: {again(say)}")
    from .score import check_result

    checkpoint = None
    if (out / CHECKPOINT).is_file():
        from agents.checkpoint import CheckpointError, read_checkpoint
        try:
            checkpoint = read_checkpoint(out / CHECKPOINT)
        except CheckpointError as err:
            raise named(ConfigError, lambda say, err=err: f"{err}: {again(say)}") from None
    try:
        check_result(out, result, checkpoint)
    except (ValueError, OSError) as err:
        raise named(ConfigError, lambda say, err=err: say.of(err)) from None
    return result


def beyond_a_larger_budget(wrong: list) -> list:
    """The differences ``wrong`` (of :meth:`RunConfig.differences`) but for a
    budget that grew (a run extended by ``--resume --max-evals``)."""
    return [(key, old, new) for key, old, new in wrong
            if not (key == "max_evals" and isinstance(old, int) and isinstance(new, int) and new > old)]


def report(config: RunConfig, spec, outcome, out: Path, *, start, first) -> dict:
    """Report the ended run ``outcome`` into ``out`` (its best genome replayed,
    scored, plotted, with ``start`` and ``first``, when it first reached human
    level): the result dictionary, written last as result.json."""
    from agents.checkpoint import write_atomically

    from ..core.io import fingerprint
    from ..task.env import CGDAEnv
    from ..task.evaluation import rollout
    from ..task.objectives import get_objective
    from .plotting import path_plane, plot_convergence, plot_features
    from .results import RunResult
    from .score import write_artifacts

    result = outcome.agent.result
    env = CGDAEnv(action=spec, **config.env)
    try:
        value, info = rollout(env, result.genome)
        if abs(value - result.value) > 1e-9 * max(1.0, abs(value)):
            raise RuntimeError(f"the best genome replays to {env.objective} = {value}, not the "
                               f"{result.value} it was scored: the evaluation is not deterministic")
        executed = info["trajectory"]
        judge = env.judge
        score = write_artifacts(out, spec, judge, executed)
        yardstick = score.yardstick
        human_d = None if yardstick is None else yardstick.discrepancy
        human_objective = judge.human_objective()
        summary = RunResult(
            action=spec.name, agent=config.agent, seed=config.seed, objective=env.objective,
            best_objective=result.value, human_objective=human_objective,
            best_discrepancy=score.discrepancy, reference_discrepancy=human_d,
            ratio_to_reference=score.ratios.get("D"), evaluations=result.evaluations,
            budget=config.max_evals, wall_time_s=outcome.wall_time_s,
            history=[list(h) for h in result.history], best_genome=result.genome.tolist(),
            stop={k: str(v) for k, v in outcome.stop.items()}, score=score.to_dict(),
            budget_stop=None if outcome.budget is None else outcome.budget.to_dict(),
            features=list(env.features), joints=list(env.joints),
            reference_sha256=fingerprint(env.reference.select(list(env.features))),
            config=json.loads(config.to_json()), provenance=provenance(),
            first_at_human_level=first, start=start.to_dict())
        title = f"{spec.name}: {config.agent}, seed {config.seed}"
        plot_convergence(result.history, out / PLOTS[0], human=human_objective, title=title,
                         ylabel=f"best {get_objective(env.objective).label}"
                                + (" + obstacle cost" if env.obstacle_cost else "") + " so far",
                         last=result.evaluations)
        human = judge.human_samples
        plot_features(env.sample_times, env.reference_samples, executed.times, executed.values,
                      env.features, out / PLOTS[1],
                      human=None if human is None else (env.sample_times, human),
                      plane=path_plane(env.reference_samples, env.features, score.path_features),
                      title=f"{spec.name}: D = {score.discrepancy:.4g}; {score.verdict()}")
        if config.video:
            _video(spec, config.env, result.genome, out / VIDEO)
    finally:
        env.close()
    (out / INDEX).write_text(f"# {title}\n\n{score.verdict()}\n\n" + "".join(
        f"- `{name}`: {what}\n" for name, what in FILES.items() if (out / name).exists() or name == RESULT),
        encoding="utf-8")
    # last, so that a folder with a result.json is a finished run, plots and all
    write_atomically(out / RESULT, lambda f: f.write(summary.to_json().encode("utf-8")))
    return summary.to_dict()


def _video(spec, env_kwargs: dict, genome, folder: Path) -> None:
    """An episode of ``genome`` as ``folder/best.mp4``: every camera frame
    (``render_mode="rgb_array_list"``), played at the simulation's pace, from
    the env's ``camera_name`` (``--env camera_name=closeup``)."""
    import gymnasium as gym
    import numpy as np
    from moviepy.video.io.ImageSequenceClip import ImageSequenceClip

    env = gym.make("CGDA-v0", action=spec, **{**env_kwargs, "render_mode": "rgb_array_list"})
    try:
        base = env.unwrapped
        env.reset(seed=0)
        frames = env.render()
        for action in np.asarray(genome, dtype=np.float64).reshape(base.n_waypoints, len(base.joints)):
            *_, terminated, truncated, _ = env.step(action)
            frames += env.render()
            if terminated or truncated:
                break
        fps = env.metadata["render_fps"]
    finally:
        env.close()
    folder.mkdir(exist_ok=True)
    ImageSequenceClip(frames, fps=fps).write_videofile(str(folder / "best.mp4"), logger=None)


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

    from .. import ENV_ID, __version__
    info = {"cgda_gym": __version__, "env_id": ENV_ID, "python": platform.python_version(),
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

