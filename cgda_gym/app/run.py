"""One run pipeline: execute an action by optimizing the robot's joint
trajectory, from a :class:`~cgda_gym.app.config.RunConfig`.

:func:`run` writes into the config's output folder:

* ``run.json``: the config (so that ``--resume`` needs nothing else);
* ``checkpoint.npz`` (and, for long runs, ``checkpoint-part0001.npz``, ...):
  the run's settings and the log of every batch asked and the values told,
  after every tell (:mod:`agents.checkpoint`: data, never code; resuming
  replays the log into a fresh agent);
* ``result.json``: the :class:`~cgda_gym.app.results.RunResult`: the best
  genome, its objective and the human's, the paper's D, the score (every
  measure of :class:`~cgda_gym.task.judge.Score` over the human's, the
  verdict), why the run stopped, the config and the provenance (package and
  library versions, the git commit when there is one, the reference's sha256);
* ``reference.npz``, ``human.npz`` (when the action has one), ``executed.npz``
  and ``score.json``: what the execution was scored against, loadable with
  the public loaders; ``cgda score DIR`` re-scores the folder from them
  (:mod:`cgda_gym.app.score`);
* ``convergence.png`` (the paper's Fig. 4: the best objective against
  evaluations, drawn to the last one) and ``features.png`` (Fig. 5: per
  feature, with units, reference, execution and human repetition against time);
* ``index.md``: the verdict and what each of these files is (:data:`FILES`);
* with ``video``, ``video/best.mp4``: the best genome's episode, a frame per
  camera frame at the simulation's pace, from the env's ``camera_name``.

* ``inputs/``: for an action given as a file, a copy of its spec (with its
  reference and held-out repetition) or of its saved generalization; run.json
  records, under ``inputs``, the action as given, its absolute path, that
  copy, the sha256 of the reference and of the held-out repetition, and the
  sha256 of every file of the copy (``copies_sha256``): ``--resume`` refuses
  a folder whose copy was edited since, naming the file.

``run.json``, the checkpoints and ``result.json`` are written atomically
(temporary files of unique names). A folder belongs to one run:

* while a run writes there it holds the folder's lock (``.cgda-lock``,
  :mod:`cgda_gym.app.folders`): a second run (or bench) asking for it is
  refused at once, the message naming the holder;
* a fresh run takes a new or empty folder; a folder holding other files and
  no run is refused (``overwrite=True`` runs beside them), and one holding
  files of the names above but no run.json is always refused: no file a run
  did not write is ever removed or written over;
* a fresh run into a folder that holds one with other settings is refused
  (``overwrite=True`` replaces the run's own files), the same settings
  finished just report the stored result unless the reference or held-out
  repetition changed since (named; ``overwrite=True`` runs again), and
  unfinished ask for ``--resume``, which runs on the folder's copies of the
  inputs from whatever directory it is started.

This module orchestrates; the parts are modules of their own: the folder's
file names (:mod:`~cgda_gym.app.run_files`), who owns the folder and what in
it (:mod:`~cgda_gym.app.folders`), the record of the inputs
(:mod:`~cgda_gym.app.run_inputs`) and the report (:mod:`~cgda_gym.app.run_report`).
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import replace
from pathlib import Path

from .. import limits
from ..errors import UserError
from ..validation import check_int
from .config import INPUTS, ConfigError, RunConfig
from .folders import FolderLock, claim, drop_if_empty, refuse_links, remove_ours, remove_temporaries
from .milestones import MILESTONES, HumanLevelWatch
from .naming import named
from .run_files import CHECKPOINT, LEGACY_CHECKPOINT, RESULT, SETTINGS, settings_text
from .run_inputs import copy_inputs, recorded_spec, spec_of
from .run_report import beyond_a_larger_budget, finished, provenance, report

__all__ = ["run", "execute", "resume", "provenance", "CHECKPOINT", "RESULT", "SETTINGS"]


def execute(action: str = "wax", agent: str = "ga", seed: int = 0, max_evals: int | None = None,
            workers: int = 1, out: str | os.PathLike | None = None, *, video: bool = False,
            progress: bool = True, agent_options: dict | None = None,
            env_kwargs: dict | None = None, overwrite: bool = False, **settings) -> dict:
    """:func:`run` with the config's fields as keyword arguments."""
    config = RunConfig(action=os.fspath(action), agent=agent, seed=seed, max_evals=max_evals,
                       workers=workers, out=os.fspath(out) if out is not None else None, video=video,
                       agent_options=agent_options or {}, env=env_kwargs or {}, **settings)
    return run(config, progress=progress, overwrite=overwrite)


def resume(out: str | os.PathLike, *, progress: bool = True, max_evals: int | None = None) -> dict:
    """Continue the run in ``out`` from its checkpoint (its result, if it
    finished), on the folder's own copies of its inputs: the folder it is
    started from does not matter. ``max_evals`` larger than the run's budget
    extends it, finished or not: its checkpoint is replayed and the search
    goes on to the new budget (run.json then records it)."""
    if not isinstance(out, (str, os.PathLike)) or not os.fspath(out):
        raise ConfigError(f"resume needs a run's folder, got {out!r}")
    out = Path(out)
    settings = out / SETTINGS
    if not out.is_dir():
        what = "not a folder" if out.exists() else "no such folder"
        raise FileNotFoundError(f"{out}: {what}; give a cgda execute output folder")
    if not settings.is_file():
        raise FileNotFoundError(f"{out}: no {SETTINGS} here; is this a cgda execute output folder?")
    config = RunConfig.from_json(settings_text(settings), where=str(settings))
    if config.out_dir.resolve() != out.resolve():
        config = replace(config, out=os.fspath(out))  # the folder moved since
    if max_evals is not None:
        check_int(max_evals, "max_evals", 1, limits.MAX_BUDGET, error=ConfigError)
        if config.max_evals is None or max_evals <= config.max_evals:
            raise named(ConfigError, lambda say: f"{say('max_evals', max_evals)} on {say('resume')} extends "
                        f"a run's budget, so it must be above the run's {config.max_evals} (a plain "
                        f"{say('resume')} continues a run extended before)" if config.max_evals is not None
                        else f"{out}: the run has no budget (it ran to its agent's own stop); start a "
                        f"new run with {say('max_evals')}")
    return run(config, progress=progress, resume=True, extend_to=max_evals)


def run(config: RunConfig, *, progress: bool = True, resume: bool = False,
        overwrite: bool = False, extend_to: int | None = None) -> dict:
    """Run ``config``: optimize, then report into its folder; returns the
    result dictionary (also in ``result.json``).

    The folder is the run's alone while it runs (:class:`~cgda_gym.app.folders.FolderLock`:
    another process asking for it is refused at once, naming this one). A
    fresh run takes an empty or new folder, or one holding this run; a folder
    holding other files is refused, and even with ``overwrite`` no file the
    run did not write is ever removed or written over.

    Args:
        config: the run's settings.
        progress: show a progress bar.
        resume: ``config`` is the folder's run.json: continue from the
            folder's checkpoint (a fresh start if there is none yet), after
            checking that it was written for these settings, on the folder's
            copies of the spec, reference and held-out repetition.
        overwrite: replace a run with other settings (or this one, finished or
            not) that the folder holds; without it such a folder is refused,
            unless it holds this run finished with the same inputs: then its
            result is returned as stored, nothing recomputed.
    """
    out = config.out_dir
    if out.exists() and not out.is_dir():
        raise named(ConfigError, lambda say: f"{say('out', out)}: exists and is not a folder; give a "
                    "folder's path")
    made = False
    if not resume:
        made = not out.exists()
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise named(ConfigError, lambda say, err=err: f"{say('out', out)}: cannot create the folder "
                        f"({err.strerror or err})") from None
    try:
        with FolderLock(out, "cgda execute"):
            return _run_held(config, out, progress=progress, resume=resume, overwrite=overwrite,
                             extend_to=extend_to)
    finally:
        drop_if_empty(out, made=made)  # a run that could not start leaves no folder behind


def _run_held(config: RunConfig, out: Path, *, progress: bool, resume: bool, overwrite: bool,
              extend_to: int | None) -> dict:
    """:func:`run` once the folder is held (``extend_to``: a resumed run's new budget)."""
    import agents

    remove_temporaries(out)
    refuse_links(out)

    if resume:
        if not agents.factory(config.agent).checkpointable:
            raise ConfigError(f"{out}: {config.agent} runs are not checkpointed and cannot be "
                              "resumed; start the run again")
        spec = recorded_spec(config, out)
        if extend_to is not None:   # the run goes on to a larger budget: it is unfinished again
            config = replace(config, max_evals=extend_to)
        stored = finished(config, out)
        if stored is not None:
            return stored
        checkpoint = _checkpoint_of(config, out)
    else:
        stored = claim(config, out, overwrite=overwrite)
        if stored is not None:
            return stored
        checkpoint = None
    # everything that checks the settings, before anything is written
    if not resume:
        spec = spec_of(config)
    evaluate = _evaluator(config, spec)
    with evaluate:
        from ..task.checks import check_start
        from .start import choose_start, plays_once, problem_for

        features = evaluate.env.reset(seed=0)[1]["features"]  # an episode can start (the camera sees it)
        if config.video:   # the video is rendered after the search: a renderer that cannot start says so now
            from ..world.camera import open_renderer

            open_renderer(evaluate.env.unwrapped.model, 64, 48).close()
        if config.env.get("variant", spec.variant) == spec.variant:   # the scene the action was made in
            check_start(spec, features, evaluate.env.unwrapped.features, evaluate.env.unwrapped.judge)
        once = plays_once(config.agent)
        if once and config.init != "best":
            raise named(ConfigError, lambda say: f"{say('init', config.init)}: {config.agent} plays the "
                        "demonstration once and searches nothing, so it has no start to choose: leave "
                        f"{say('init')} out")
        began = time.perf_counter()
        start = choose_start("home" if once else config.init, evaluate)
        if once and evaluate.demonstration is None:
            raise ConfigError(f"{config.agent}: no demonstration to replay ({evaluate.demonstration_error})")
        problem = problem_for(config, evaluate, start)
        try:
            agent = agents.make(config.agent, problem, **config.agent_options)
        except UserError:
            raise
        except (TypeError, ValueError) as err:   # the options reach the agent's library (SB3, pycma) as given
            hint = ("; the options each agent takes: cgda execute --help-agents"
                    if "unexpected keyword" in str(err) else "")
            raise ConfigError(f"agent options {dict(config.agent_options)}: {err}{hint}") from None
        except MemoryError:
            raise ConfigError(f"agent options {dict(config.agent_options)}: {config.agent} would "
                              "not fit in memory; give a smaller population or batch") from None
        if not resume:
            _start(config, spec, out, overwrite=overwrite)
        # after _start, which removes an overwritten run's milestones.json
        elapsed = (0.0 if checkpoint is None else checkpoint.wall_time_s) + time.perf_counter() - began
        watch = HumanLevelWatch(evaluate.env, folder=out, elapsed=elapsed, stop=config.until == "human-level")
        if watch.first is not None and watch.first["evaluations"] > (0 if checkpoint is None
                                                                     else checkpoint.evaluations):
            raise named(ConfigError, lambda say: f"{out / MILESTONES}: it says the run was at human level "
                        f"after {watch.first['evaluations']} evaluations, more than its checkpoint's "
                        f"{0 if checkpoint is None else checkpoint.evaluations}: not this run's; remove "
                        f"it (the run finds it again) or start again with {say('overwrite', True)}")
        if extend_to is not None and config.until is not None and watch.first is not None:
            raise named(ConfigError, lambda say: f"{out}: the run stopped at {say('until', config.until)} "
                        f"(after {watch.first['evaluations']} evaluations), so a larger budget would "
                        f"stop where it did; start a new run without {say('until')}")
        if resume and extend_to is not None:   # every check has passed
            _record_budget(out, extend_to)
        for note in (start.note, start.reach):
            if note and progress:
                print(note)
        try:
            outcome = agents.optimize(agent, evaluate, max_evals=config.max_evals, progress=progress,
                                      checkpoint=out / CHECKPOINT if agent.checkpointable else None,
                                      settings=config.settings(None if checkpoint is None
                                                               else checkpoint.settings),
                                      resume=checkpoint is not None, callback=watch,
                                      may_differ=("max_evals",))   # _checkpoint_of checked the budget
        except BaseException:
            if not resume and not (out / CHECKPOINT).exists():
                # it failed before its first tell: nothing to continue, nothing kept (the retry its
                # error advises is then a fresh run, not one refused for the folder it left behind)
                remove_ours(out)
            raise
    if outcome.agent.result.genome is None:
        if not resume:
            remove_ours(out)
        from .start import too_small_a_budget

        raise named(ConfigError, lambda say: f"{too_small_a_budget(config, outcome.agent)}: give more "
                    f"{say('max_evals')}")
    if outcome.stop.pop("callback", None):
        outcome.stop["human_level"] = (f"at human level on every measure after "
                                       f"{watch.first['evaluations']} evaluations (--until human-level)")
    return report(config, spec, outcome, out, start=start, first=watch.first)


def _record_budget(out: Path, max_evals: int) -> None:
    """The folder's run.json with the budget ``max_evals`` (a run extended,
    once every check has passed). Its result.json of the smaller budget stays
    until the extended run writes its own: a run interrupted meanwhile is
    unfinished (``--resume`` goes on), and nothing it reported is lost."""
    from agents.checkpoint import write_atomically

    raw = json.loads(settings_text(out / SETTINGS))
    raw["max_evals"] = max_evals
    text = json.dumps(raw, indent=2) + "\n"
    write_atomically(out / SETTINGS, lambda f: f.write(text.encode("utf-8")))


def _evaluator(config: RunConfig, spec):
    """The run's TrajectoryEvaluator; ConfigError naming the options when the
    environment does not take them."""
    from ..task.evaluation import TrajectoryEvaluator, make_env

    options = {"backend": config.backend}
    if config.ray_address is not None:
        options["ray_address"] = config.ray_address
    try:
        make_env(action=spec, **config.env).close()   # here, so a refusal says whose it is
    except UserError as err:   # what the action or the options ask of the world
        given = {k: v for k, v in config.env.items() if k != "objective"}
        where = f"action {config.action!r}" + (f" with the environment options {given}" if given else "")
        raise ConfigError(f"{where}: {err}") from None
    except TypeError:
        pass   # said below, with the options CGDA-v0 takes
    try:
        return TrajectoryEvaluator({"action": spec, **config.env}, workers=config.workers, **options)
    except TypeError as err:
        import inspect

        from ..task.env import CGDAEnv

        known = [p for p in inspect.signature(CGDAEnv).parameters if p != "action"]
        raise ConfigError(f"environment options {dict(config.env)}: {err} (CGDA-v0 takes "
                          f"{', '.join(known)})") from None


def _start(config: RunConfig, spec, out: Path, *, overwrite: bool) -> None:
    """Clear what an earlier run left (with ``overwrite``: only the run's own
    files), copy the inputs, then write run.json."""
    from agents.checkpoint import write_atomically

    try:
        if overwrite and (out / SETTINGS).is_file():
            remove_ours(out)
        inputs = copy_inputs(config, spec, out)
        text = json.dumps({**json.loads(config.to_json()), INPUTS: inputs}, indent=2) + "\n"
        write_atomically(out / SETTINGS, lambda f: f.write(text.encode("utf-8")))
    except OSError as err:
        raise named(ConfigError, lambda say, err=err: f"{say('out', out)}: cannot write there "
                    f"({err.strerror or err})") from None


def _checkpoint_of(config: RunConfig, out: Path):
    """The folder's checkpoint, checked against ``config`` (None when the run
    was stopped before its first tell)."""
    from agents.checkpoint import read_checkpoint

    if not (out / CHECKPOINT).is_file():
        if (out / LEGACY_CHECKPOINT).is_file():
            raise named(ConfigError, lambda say: f"{out / LEGACY_CHECKPOINT} is a pickled checkpoint of "
                        "cgda-gym 0.1, which is not read (loading it could run code): start the run again "
                        f"with {f'cgda execute ... --out {out} --overwrite' if say.flags else 'overwrite=True'}")
        return None
    checkpoint = read_checkpoint(out / CHECKPOINT)
    wrong = beyond_a_larger_budget(config.differences(checkpoint.settings))
    if wrong:
        raise named(ConfigError, lambda say: f"{CHECKPOINT} was written for " + "; ".join(
            f"{key} {old!r}, {SETTINGS} says {new!r}" for key, old, new in wrong)
            + f" (in {out}): the folder mixes two runs; start again with {say('overwrite', True)}")
    return checkpoint
