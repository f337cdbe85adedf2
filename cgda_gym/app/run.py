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
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import platform
import shutil
import subprocess
import time
from dataclasses import replace
from pathlib import Path

from .. import limits
from ..validation import check_int, parse_document, read_text
from .config import INPUTS, ConfigError, RunConfig
from .folders import LOCK
from .milestones import MILESTONES, HumanLevelWatch
from .results import RESULT_FILE

__all__ = ["run", "execute", "resume", "provenance", "CHECKPOINT", "RESULT", "SETTINGS"]

SETTINGS = "run.json"
CHECKPOINT = "checkpoint.npz"
RESULT = RESULT_FILE
#: The pickled checkpoint of cgda-gym 0.1: recognised, never loaded.
LEGACY_CHECKPOINT = "checkpoint.pkl"
PLOTS = ("convergence.png", "features.png")
VIDEO = "video"
INDEX = "index.md"
#: What each file of a run folder is (the folder's index.md).
FILES = {
    SETTINGS: "the run's settings (RunConfig); `cgda execute --resume FOLDER` needs nothing else",
    CHECKPOINT: "every batch asked and the values told, after every tell (data, never code); "
                "`--resume` continues from it",
    RESULT: "the result (RunResult, format 2): the best genome, its objective, the paper's D, the score "
            "with every measure over the human's and the verdict, why it stopped, provenance",
    "reference.npz": "the reference it was scored against (a Generalization, in the run's features)",
    "human.npz": "the held-out human repetition, the yardstick (a FeatureTrajectory), if the action has one",
    "executed.npz": "what the camera saw of the best genome's execution (a FeatureTrajectory)",
    "score.json": "how the score was set (path features, in place); `cgda score FOLDER` recomputes it",
    PLOTS[0]: "the best objective against evaluations, to the last evaluation (the paper's Fig. 4)",
    PLOTS[1]: "each feature against time: reference, execution, human repetition (the paper's Fig. 5)",
    VIDEO: "with --video: best.mp4, the best genome's episode at the camera's rate (--env camera_name=closeup "
           "for a close-up)",
    INPUTS: "for an action given as a file: copies of its spec, reference and held-out repetition",
    MILESTONES: "when the best execution first reached human level on every measure (episodes, seconds)",
}
#: What a run writes into its folder (besides checkpoint-part*.npz and
#: checkpoint-state*.npz): a fresh run never writes into a folder holding any of
#: these without a run.json, and --overwrite removes only these. INPUTS is the
#: folder of a run's copies of its inputs and the key of run.json's record of
#: them (config.INPUTS).
OUTPUTS = (*FILES, LEGACY_CHECKPOINT, INDEX, "error.txt")
#: run.json's record (under ``inputs``) of the sha256 of every file copied into INPUTS.
COPIES = "copies_sha256"
#: What cgda bench writes into a job's folder when the job fails.
BENCH_ERROR = "error.txt"


def execute(action: str = "wax", agent: str = "ga", seed: int = 0, max_evals: int | None = None,
            workers: int = 1, out: str | os.PathLike | None = None, video: bool = False,
            progress: bool = True, agent_options: dict | None = None,
            env_kwargs: dict | None = None, overwrite: bool = False, **settings) -> dict:
    """:func:`run` with the config's fields as keyword arguments."""
    config = RunConfig(action=os.fspath(action), agent=agent, seed=seed, max_evals=max_evals,
                       workers=workers, out=os.fspath(out) if out is not None else None, video=video,
                       agent_options=agent_options or {}, env=env_kwargs or {}, **settings)
    return run(config, progress=progress, overwrite=overwrite)


def resume(out: str | os.PathLike, progress: bool = True, *, max_evals: int | None = None) -> dict:
    """Continue the run in ``out`` from its checkpoint (its result, if it
    finished), on the folder's own copies of its inputs: the folder it is
    started from does not matter. ``max_evals`` larger than the run's budget
    extends it, finished or not: its checkpoint is replayed and the search
    goes on to the new budget (run.json then records it)."""
    if not isinstance(out, (str, os.PathLike)) or not os.fspath(out):
        raise ConfigError(f"resume needs a run's folder, got {out!r}")
    out = Path(out)
    settings = out / SETTINGS
    if not settings.is_file():
        raise FileNotFoundError(f"{out}: no {SETTINGS} here; is this a cgda execute output folder?")
    config = RunConfig.from_json(_read_text(settings), where=str(settings))
    if config.out_dir.resolve() != out.resolve():
        config = replace(config, out=os.fspath(out))  # the folder moved since
    if max_evals is not None:
        check_int(max_evals, "max_evals", 1, limits.MAX_BUDGET, error=ConfigError)
        if config.max_evals is None or max_evals <= config.max_evals:
            raise ConfigError(f"--max-evals {max_evals} on --resume extends a run's budget, so it must "
                              f"be above the run's {config.max_evals} (a plain --resume continues a run "
                              "extended before)" if config.max_evals is not None
                              else f"{out}: the run has no budget (it ran to its agent's own stop); "
                              "start a new run with --max-evals")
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
    from .folders import FolderLock

    out = config.out_dir
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a folder; give a folder's path")
    made = False
    if not resume:
        made = not out.exists()
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise ConfigError(f"--out {out}: cannot create the folder ({err.strerror or err})") from None
    try:
        with FolderLock(out, "cgda execute"):
            return _run_held(config, out, progress=progress, resume=resume, overwrite=overwrite,
                             extend_to=extend_to)
    finally:
        _drop_if_empty(out, made)  # a run that could not start leaves no folder behind


def _run_held(config: RunConfig, out: Path, *, progress: bool, resume: bool, overwrite: bool,
              extend_to: int | None) -> dict:
    """:func:`run` once the folder is held (``extend_to``: a resumed run's new budget)."""
    import agents

    _remove_temporaries(out)
    _refuse_links(out)

    if resume:
        if not agents.factory(config.agent).checkpointable:
            raise ConfigError(f"{out}: {config.agent} runs are not checkpointed and cannot be "
                              "resumed; start the run again")
        spec = _recorded_spec(config, out)
        if extend_to is not None:   # the run goes on to a larger budget: it is unfinished again
            config = replace(config, max_evals=extend_to)
        finished = _finished(config, out)
        if finished is not None:
            return finished
        checkpoint = _checkpoint_of(config, out)
    else:
        finished = _claim(config, out, overwrite)
        if finished is not None:
            return finished
        checkpoint = None
    # everything that checks the settings, before anything is written
    if not resume:
        spec = _spec_of(config)
    evaluate = _evaluator(config, spec)
    with evaluate:
        from ..task.checks import check_start
        from .start import choose_start, plays_once, problem_for

        features = evaluate.env.reset(seed=0)[1]["features"]  # an episode can start (the camera sees it)
        if config.env.get("variant", spec.variant) == spec.variant:   # the scene the action was made in
            check_start(spec, features, evaluate.env.unwrapped.features, evaluate.env.unwrapped.judge)
        once = plays_once(config.agent)
        if once and config.init != "best":
            raise ConfigError(f"--init {config.init}: {config.agent} plays the demonstration once and "
                              "searches nothing, so it has no start to choose: leave --init out")
        began = time.perf_counter()
        start = choose_start("home" if once else config.init, evaluate)
        if once and evaluate.demonstration is None:
            raise ConfigError(f"{config.agent}: no demonstration to replay ({evaluate.demonstration_error})")
        problem = problem_for(config, evaluate, start)
        try:
            agent = agents.make(config.agent, problem, **config.agent_options)
        except TypeError as err:
            raise ConfigError(f"agent options {dict(config.agent_options)}: {err}") from None
        except MemoryError:
            raise ConfigError(f"agent options {dict(config.agent_options)}: {config.agent} would "
                              "not fit in memory; give a smaller population or batch") from None
        if not resume:
            _start(config, spec, out, overwrite)
        # after _start, which removes an overwritten run's milestones.json
        elapsed = (0.0 if checkpoint is None else checkpoint.wall_time_s) + time.perf_counter() - began
        watch = HumanLevelWatch(evaluate.env, folder=out, elapsed=elapsed, stop=config.until == "human-level")
        if watch.first is not None and watch.first["evaluations"] > (0 if checkpoint is None
                                                                     else checkpoint.evaluations):
            raise ConfigError(f"{out / MILESTONES}: it says the run was at human level after "
                              f"{watch.first['evaluations']} evaluations, more than its checkpoint's "
                              f"{0 if checkpoint is None else checkpoint.evaluations}: not this run's; "
                              "remove it (the run finds it again) or start again with --overwrite")
        if extend_to is not None and config.until is not None and watch.first is not None:
            raise ConfigError(f"{out}: the run stopped at --until {config.until} (after "
                              f"{watch.first['evaluations']} evaluations), so a larger budget would "
                              "stop where it did; start a new run without --until")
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
                _unstart(out)   # it failed before its first tell: nothing to continue, nothing kept
            raise
    if outcome.agent.result.genome is None:
        if not resume:
            _unstart(out)
        from .start import too_small_a_budget

        raise ConfigError(f"{too_small_a_budget(config, outcome.agent)}: give more --max-evals")
    if outcome.stop.pop("callback", None):
        outcome.stop["human_level"] = (f"at human level on every measure after "
                                       f"{watch.first['evaluations']} evaluations (--until human-level)")
    return _report(config, spec, outcome, out, start=start, first=watch.first)


def _refuse_links(out: Path) -> None:
    """ConfigError when the run folder holds a symbolic link: the run writes
    its files in place, so a link would send a write outside the folder."""
    for path in sorted(out.rglob("*")):
        if path.is_symlink():
            raise ConfigError(f"{path}: a symbolic link in the run folder {out}; a run folder holds "
                              "only the files its run wrote: remove the link")


def _remove_temporaries(out: Path) -> None:
    """Remove the temporary files that a write into ``out`` killed midway left
    (``write_atomically``'s ``.NAME.XXXXXXXX.tmp`` of the run's own files):
    the folder is held, so no writer of ours is at work there."""
    part = f"{Path(CHECKPOINT).stem}-"
    for entry in out.iterdir():
        if not (entry.name.startswith(".") and entry.name.endswith(".tmp") and entry.is_file()):
            continue
        base = entry.name[1:].rsplit(".", 2)[0]   # .checkpoint.npz.k3j2h1g0.tmp -> checkpoint.npz
        if base in OUTPUTS or (base.startswith(part) and base.endswith(".npz")):
            entry.unlink(missing_ok=True)


def _unstart(out: Path) -> None:
    """Remove what a fresh run wrote into ``out`` (run.json, inputs/, ...)
    when it fails before anything was run: the retry its error advises is
    then a fresh run, not one refused for the folder it left behind."""
    for name in _ours(out):
        path = out / name
        shutil.rmtree(path) if path.is_dir() else path.unlink(missing_ok=True)


def _record_budget(out: Path, max_evals: int) -> None:
    """The folder's run.json with the budget ``max_evals`` (a run extended,
    once every check has passed). Its result.json of the smaller budget stays
    until the extended run writes its own: a run interrupted meanwhile is
    unfinished (``--resume`` goes on), and nothing it reported is lost."""
    from agents.checkpoint import write_atomically

    raw = json.loads(_read_text(out / SETTINGS))
    raw["max_evals"] = max_evals
    text = json.dumps(raw, indent=2) + "\n"
    write_atomically(out / SETTINGS, lambda f: f.write(text.encode("utf-8")))


def _spec_of(config: RunConfig):
    """The action's spec as this command names it (ConfigError-like messages
    from the spec loader pass through)."""
    from ..task.spec import get_action

    return get_action(config.action)


def _evaluator(config: RunConfig, spec):
    """The run's TrajectoryEvaluator; ConfigError naming the options when the
    environment does not take them."""
    from ..task.evaluation import TrajectoryEvaluator

    options = {"backend": config.backend}
    if config.ray_address is not None:
        options["ray_address"] = config.ray_address
    try:
        return TrajectoryEvaluator({"action": spec, **config.env}, workers=config.workers, **options)
    except TypeError as err:
        import inspect

        from ..task.env import CGDAEnv

        known = [p for p in inspect.signature(CGDAEnv).parameters if p != "action"]
        raise ConfigError(f"environment options {dict(config.env)}: {err} (CGDA-v0 takes "
                          f"{', '.join(known)})") from None


def _read_text(path: Path) -> str:
    return read_text(path, what="run.json", error=ConfigError)


def _ours(out: Path) -> list[str]:
    """The names in ``out`` that a run writes (and may remove with --overwrite)."""
    stem = Path(CHECKPOINT).stem
    return sorted(p.name for p in out.iterdir()
                  if p.name in OUTPUTS or (p.name.startswith(f"{stem}-") and p.suffix == ".npz"))


def _claim(config: RunConfig, out: Path, overwrite: bool) -> dict | None:
    """Check that ``out`` (held) can take a fresh run of ``config``; the
    stored result when it holds this run finished."""
    again = "add --overwrite to replace it, or give another --out"
    if not (out / SETTINGS).is_file():
        # not a run's folder: a fresh run writes only into one without files of its own
        theirs = sorted(p.name for p in out.iterdir() if p.name not in (LOCK, BENCH_ERROR))
        clash = [name for name in _ours(out) if name != BENCH_ERROR]
        if clash:
            raise ConfigError(f"{out} holds {', '.join(clash)}, which a run writes, but no "
                              f"{SETTINGS}: not a run's files, so they are never written over "
                              "(not even with --overwrite): give another --out")
        if theirs and not overwrite:
            shown = ", ".join(theirs[:5]) + (f" and {len(theirs) - 5} more" if len(theirs) > 5 else "")
            raise ConfigError(f"{out} is not empty ({shown}) and holds no run: give an empty or new "
                              "--out, or add --overwrite to run there beside those files (which "
                              "are kept)")
        return None
    try:
        existing = RunConfig.from_json(_read_text(out / SETTINGS), where=str(out / SETTINGS))
    except ConfigError as err:
        if not _a_run_json(out / SETTINGS):  # marks no run of ours: nothing there is ours to replace
            raise ConfigError(f"{err}; it is not a cgda run's {SETTINGS}, so the folder is never "
                              "written over: give another --out") from None
        if overwrite:
            return None  # a run of ours that this version cannot read
        raise ConfigError(f"{err}; {again}") from None
    if overwrite:
        return None
    wrong = config.differences(existing.settings())
    if wrong:
        raise ConfigError(f"{out} holds a run with other settings (" + "; ".join(
            f"{key} {old!r} there, {new!r} here" for key, old, new in wrong) + f"): {again}")
    changed = _changed_inputs(config, out, _spec_of(config))
    if changed:
        raise ConfigError(f"{out} holds this run, but since it ran {changed}: add --overwrite to "
                          "run it again on what is there now, or give another --out")
    finished = _finished(config, out)
    if finished is not None:
        return finished
    raise ConfigError(f"{out} holds this run, unfinished: continue it with "
                      f"cgda execute --resume {out} (or add --overwrite to start it again)")


def _a_run_json(path: Path) -> bool:
    """Whether ``path`` looks like a run.json of some cgda-gym version: a JSON
    object naming an action and an agent."""
    try:
        raw = parse_document(read_text(path), str(path))
    except ValueError:
        return False
    return isinstance(raw, dict) and {"action", "agent"} <= set(raw)


def _drop_if_empty(out: Path, made: bool) -> None:
    """Remove the folder made for a run that could not start, if it is still empty."""
    if made and out.is_dir() and not any(out.iterdir()):
        out.rmdir()


def _start(config: RunConfig, spec, out: Path, overwrite: bool) -> None:
    """Clear what an earlier run left (with ``overwrite``: only the run's own
    files), copy the inputs, then write run.json."""
    from agents.checkpoint import write_atomically

    try:
        if overwrite and (out / SETTINGS).is_file():
            for name in _ours(out):
                if (out / name).is_dir():
                    shutil.rmtree(out / name)
                else:
                    (out / name).unlink()
        inputs = _copy_inputs(config, spec, out)
        text = json.dumps({**json.loads(config.to_json()), INPUTS: inputs}, indent=2) + "\n"
        write_atomically(out / SETTINGS, lambda f: f.write(text.encode("utf-8")))
    except OSError as err:
        raise ConfigError(f"--out {out}: cannot write there ({err.strerror or err})") from None


# ------------------------------------------------------------------ the inputs a run saw
def _digest(value) -> str | None:
    """The sha256 of a file's bytes, or of a loaded reference or trajectory."""
    from ..core.generalization import Generalization
    from ..core.io import fingerprint

    if value is None:
        return None
    if isinstance(value, (str, os.PathLike)):
        from .outputs import file_sha256

        return file_sha256(value)
    if isinstance(value, Generalization):
        return fingerprint(value)
    digest = hashlib.sha256()  # a FeatureTrajectory
    for part in (value.times, value.values, "\0".join(value.names).encode("utf-8")):
        digest.update(part if isinstance(part, bytes) else part.astype("<f8").tobytes())
    return digest.hexdigest()


def _digests(config: RunConfig, spec) -> dict:
    return {"reference_sha256": _digest(spec.reference), "held_out_sha256": _digest(spec.held_out),
            "world_sha256": _world_fingerprint(config, spec)}


def _world_fingerprint(config: RunConfig, spec) -> str:
    """The sha256 of the scene a run executes in: its variant's, and with a
    robot file's robot, that robot's too."""
    from ..world.scene import robot_of

    variant = _variant_of(config, spec)
    robot = robot_of(variant, config.env.get("robot", spec.robot))
    if not robot.composed:
        return variant.fingerprint   # cgda's own robots (the variant names the scene): as 0.9 to 0.11
    return hashlib.sha256((variant.fingerprint + robot.fingerprint).encode("ascii")).hexdigest()


def _variant_of(config: RunConfig, spec):
    """The scene variant the run executes in (its --variant, else its action's)."""
    from ..world.variants import get_variant

    return get_variant(config.env.get("variant", spec.variant))


#: variants whose world changed since run.json began recording it (cgda-gym 0.9): a run
#: of an older version in one of them does not resume
_WORLD_CHANGED = ("blocked",)


def _copy_inputs(config: RunConfig, spec, out: Path) -> dict:
    """Copy the action's spec (with its reference and held-out repetition)
    into ``out/inputs/`` when it came from a file; what run.json records."""
    inputs = {"action": config.action, **_digests(config, spec)}
    given = Path(config.action)
    if given.suffix in (".toml", ".json", ".npz") and given.is_file():
        inputs["action_path"] = os.fspath(given.resolve())
        folder = out / INPUTS
        if folder.exists():
            shutil.rmtree(folder)
        folder.mkdir()
        if given.suffix == ".npz":
            shutil.copyfile(given, folder / given.name)
            inputs["copy"] = f"{INPUTS}/{given.name}"
        else:
            copy = spec.with_options(demonstrator=None).save(folder / f"{spec.name}{given.suffix}")
            inputs["copy"] = f"{INPUTS}/{copy.name}"
        # every file of the copy (the spec and what it names), so that --resume refuses an edited one
        inputs[COPIES] = {p.name: _digest(p) for p in sorted(folder.iterdir()) if p.is_file()}
    return inputs


def _check_copies(out: Path, recorded: dict) -> None:
    """ConfigError naming the file unless every copy in ``out/inputs/`` that
    run.json records is there with the bytes it had (a run.json of an older
    version records none: nothing to check)."""
    copies = recorded.get(COPIES)
    if copies is None:
        return
    if not isinstance(copies, dict):
        raise ConfigError(f"{out / SETTINGS}: inputs.{COPIES} must be an object of file names and "
                          f"sha256 digests, got {copies!r}: start the run again with --overwrite")
    for name, digest in copies.items():
        path = out / INPUTS / name
        if Path(name).name != name or not path.is_file():
            raise ConfigError(f"{path}: the copy of the run's input that {SETTINGS} records is "
                              "missing: start the run again with --overwrite")
        if _digest(path) != digest:
            raise ConfigError(f"{path}: edited since the run copied it (its sha256 is not the one "
                              f"{SETTINGS} records): the run continues only on the inputs it began "
                              "with; put the copy back, or start the run again with --overwrite")


def _recorded_inputs(out: Path) -> dict | None:
    try:
        raw = parse_document(_read_text(out / SETTINGS), str(out / SETTINGS))
    except ValueError:
        return None
    inputs = raw.get(INPUTS) if isinstance(raw, dict) else None
    return inputs if isinstance(inputs, dict) else None


def _changed_inputs(config: RunConfig, out: Path, spec) -> str | None:
    """What changed in the inputs (as ``spec`` has them now) since the run in
    ``out`` recorded them; None if nothing did (or the run recorded none)."""
    recorded = _recorded_inputs(out)
    if recorded is None:
        return None
    now = _digests(config, spec)
    variant = _variant_of(config, spec).name
    if "world_sha256" not in recorded and variant not in _WORLD_CHANGED:
        now.pop("world_sha256")   # run.json of an older version records no world: nothing to check
    changed = [key.removesuffix("_sha256").replace("_", "-") for key in now
               if recorded.get(key) != now[key]]
    if not changed:
        return None
    # what each input is, for the message: a file's path, the scene's variant
    where = {name: f" {os.fspath(value)}" if isinstance(value, (str, os.PathLike)) else ""
             for name, value in (("reference", spec.reference), ("held-out", spec.held_out))}
    robot = config.env.get("robot", spec.robot)
    where["world"] = f" ({variant} scene{f', robot {robot}' if robot not in (None, 'teo') else ''})"
    return " and ".join(f"the {name}{where[name]} changed (its sha256 is not the one run.json records)"
                        for name in changed)


def _recorded_spec(config: RunConfig, out: Path):
    """The spec of the run in ``out``, from the folder's own copy when it
    made one (a spec file, a saved generalization), else by name."""
    from ..task.spec import get_action

    recorded = _recorded_inputs(out) or {}
    copy = recorded.get("copy")
    if not isinstance(copy, str):
        spec = get_action(config.action)
        # the same action (another name: the checkpoint's check says which) whose reference or
        # scene changed under the run (another version of cgda-gym)
        changed = _changed_inputs(config, out, spec) if recorded.get("action") == config.action else None
        if changed:
            raise ConfigError(f"{out}: since the run began, {changed}: the run continues only in "
                              "the world it began in; start it again with --overwrite")
        return spec
    path = out / copy
    if not path.is_file() or Path(copy).parts[0] != INPUTS or ".." in Path(copy).parts:
        raise ConfigError(f"{out}: run.json names the copy {copy!r} of its action, which is not in "
                          f"{out / INPUTS}: start the run again with --overwrite")
    _check_copies(out, recorded)
    spec = get_action(path)
    changed = _changed_inputs(config, out, spec)
    if changed:
        raise ConfigError(f"{out}: in the folder's copy of its inputs, {changed}: start the run "
                          "again with --overwrite")
    return spec


def _finished(config: RunConfig, out: Path) -> dict | None:
    """The stored result when ``out`` holds this run finished (None if it has
    no result.json); ConfigError when its result.json is not this run's."""
    path = out / RESULT
    if not path.is_file():
        return None
    from .results import ResultError, RunResult

    again = "add --overwrite to run it again, or give another --out"
    try:
        result = RunResult.read(path).to_dict()
    except ResultError as err:
        raise ConfigError(f"{err}: {again}") from None
    recorded = result["config"]
    differences = config.differences(recorded)
    wrong = _beyond_a_larger_budget(differences)
    if len(wrong) < len(differences):
        return None   # the run was given a larger budget since (--resume --max-evals): unfinished again
    if wrong:
        raise ConfigError(f"{path} was written for " + "; ".join(
            f"{key} {old!r}, {SETTINGS} says {new!r}" for key, old, new in wrong) + f": {again}")
    for key in ("agent", "seed"):   # (its action is the spec's name, the config's may be its file)
        if result[key] != recorded.get(key):
            raise ConfigError(f"{path}: its {key} is {result[key]!r}, its config's {recorded.get(key)!r}: {again}")
    from .score import check_result

    checkpoint = None
    if (out / CHECKPOINT).is_file():
        from agents.checkpoint import CheckpointError, read_checkpoint
        try:
            checkpoint = read_checkpoint(out / CHECKPOINT)
        except CheckpointError as err:
            raise ConfigError(f"{err}: {again}") from None
    try:
        check_result(out, result, checkpoint)
    except (ValueError, OSError) as err:
        raise ConfigError(str(err)) from None
    return result


def _beyond_a_larger_budget(wrong: list) -> list:
    """The differences ``wrong`` (of :meth:`RunConfig.differences`) but for a
    budget that grew (a run extended by ``--resume --max-evals``)."""
    return [(key, old, new) for key, old, new in wrong
            if not (key == "max_evals" and isinstance(old, int) and isinstance(new, int) and new > old)]


def _checkpoint_of(config: RunConfig, out: Path):
    """The folder's checkpoint, checked against ``config`` (None when the run
    was stopped before its first tell)."""
    from agents.checkpoint import read_checkpoint

    if not (out / CHECKPOINT).is_file():
        if (out / LEGACY_CHECKPOINT).is_file():
            raise ConfigError(f"{out / LEGACY_CHECKPOINT} is a pickled checkpoint of cgda-gym 0.1, "
                              "which is not read (loading it could run code): start the run again "
                              f"with cgda execute ... --out {out} --overwrite")
        return None
    checkpoint = read_checkpoint(out / CHECKPOINT)
    wrong = _beyond_a_larger_budget(config.differences(checkpoint.settings))
    if wrong:
        raise ConfigError(f"{CHECKPOINT} was written for " + "; ".join(
            f"{key} {old!r}, {SETTINGS} says {new!r}" for key, old, new in wrong)
            + f" (in {out}): the folder mixes two runs; start again with --overwrite")
    return checkpoint


def _report(config: RunConfig, spec, outcome, out: Path, *, start, first) -> dict:
    from agents.checkpoint import write_atomically

    from ..core.io import fingerprint
    from ..task.env import CGDAEnv
    from ..task.evaluation import rollout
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
                         ylabel=f"best {_objective_label(env.objective)}"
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


def _objective_label(objective: str) -> str:
    return {"paper": "D", "dependent": "dependent D", "human-units": "D + dependent D, in human units",
            "human-level": "human-level objective",
            "human-level+excess": "human-level+excess objective"}.get(objective, "D + dependent D")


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

