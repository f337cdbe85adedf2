"""Running a bench: each job in its own process, ``jobs`` at once, the
bench's folder held for its lifetime; then the report."""

from __future__ import annotations

import json
import os
import signal
import sys
import time
import traceback
from pathlib import Path

from ... import limits
from ...task.judge import verdict_of
from ...validation import printable
from ..config import RunConfig
from ..naming import command_line
from ..results import RESULT_FILE, ResultError, RunResult
from .config import BenchConfig, BenchError
from .plan import Job, check_jobs, check_out, check_unchanged, job_state, plan

__all__ = ["run_bench", "POLL_S", "GRACE_S"]

#: seconds between two looks at the running jobs
POLL_S = 0.2
#: seconds a job may take to exit after an interruption before it is terminated
GRACE_S = 10.0


def _die_with_parent() -> None:
    """Linux: this process gets SIGTERM when the bench that started it dies."""
    if sys.platform.startswith("linux"):
        import ctypes
        try:
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
        except OSError:
            pass


def _job_main(config_json: str, mode: str) -> None:
    """A job's process: run it (``mode``: fresh, resume or overwrite); a
    failure leaves its traceback in error.txt."""
    _die_with_parent()
    from ..process import keep_mujoco_log_on_console, wind_down_on_sigterm
    from ..run import run

    keep_mujoco_log_on_console()
    wind_down_on_sigterm()   # the bench stops a job that outlives its Ctrl-C with SIGTERM
    signal.signal(signal.SIGINT, signal.default_int_handler)   # a bench started in the background ignores it

    config = RunConfig.from_json(config_json)
    error = Path(config.out) / "error.txt"
    try:
        run(config, progress=False, resume=mode == "resume", overwrite=mode == "overwrite")
    except KeyboardInterrupt:
        sys.exit(130)
    except BaseException as err:  # recorded, then the bench goes on
        Path(config.out).mkdir(parents=True, exist_ok=True)
        # what `cgda bench` shows of it: options named as its command line names them
        error.write_text(f"{type(err).__name__}: {command_line(err)}\n\n{traceback.format_exc()}")
        sys.exit(1)
    error.unlink(missing_ok=True)


def _start(job: Job, context):
    import agents

    mode = "fresh"
    if job_state(job)[0] == "unfinished":  # interrupted or failed before: go on, or start again
        mode = "resume" if agents.factory(job.config.agent).checkpointable else "overwrite"
    process = context.Process(target=_job_main, args=(job.config.to_json(), mode), daemon=False,
                              name=f"cgda-bench {job.name}")
    process.start()
    return process


def _outcome(job: Job, exitcode: int | None) -> dict:
    error = job.folder / "error.txt"
    if exitcode == 0 and (job.folder / RESULT_FILE).is_file():
        return {"status": "done"}
    if exitcode == 130 or exitcode == -signal.SIGINT:
        return {"status": "interrupted"}
    if error.is_file():
        return {"status": "failed", "error": error.read_text().split("\n", 1)[0]}
    return {"status": "failed", "error": f"the job's process ended with exit code {exitcode}"}


def _line(job: Job, outcome: dict, seconds: float) -> str:
    head = f"{job.action} / {job.agent} / seed {job.seed}"
    if outcome["status"] == "done":
        try:
            result = RunResult.read(job.folder / RESULT_FILE)
        except ResultError as err:   # the report marks it failed too
            return f"{head}: its result cannot be read: {command_line(err)}"
        ratio, total = result.ratio_to_reference, result.wall_time_s
        return (f"{head}: D = {result.best_discrepancy:.4g}"
                + (f" (ratio to human {ratio:.3g})" if ratio is not None else "")
                + f", {result.evaluations} episodes, {total:.0f} s; "
                + verdict_of(None if result.score.get("human") is None else result.score["ratios"])
                # a resumed run's wall time counts its earlier sittings; its process, this one
                + (f" (resumed: {seconds:.0f} s of it in this sitting)" if seconds < total else ""))
    return f"{head}: {outcome['status'].upper()}" + (f": {outcome['error']}" if "error" in outcome else "")


def run_bench(bench: BenchConfig, out: str | os.PathLike | None = None, *, jobs: int | None = None,
              report: bool = True, log=print) -> dict:
    """Run every job of ``bench`` not finished yet, ``jobs`` at once (default
    ``bench.jobs``), then write the report; returns the summary (also in
    ``OUT/summary.json``). KeyboardInterrupt stops the jobs (they keep their
    checkpoints), writes the report of what is finished and is raised again.

    The folder is the bench's alone while it runs (a second bench on it is
    refused at once, naming this one), and the whole config is checked
    (:func:`check_jobs`) before its first job starts."""
    from ..folders import FolderLock

    root = Path(out if out is not None else bench.out)
    all_jobs = plan(bench, root)
    check_jobs(all_jobs)  # the whole bench, before anything is written
    check_out(root)
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise BenchError(f"--out {root}: cannot create the folder ({err.strerror or err})") from None
    with FolderLock(root, "cgda bench"):  # one bench at a time in a folder
        return _run_held(bench, root, all_jobs, jobs, report, log)


def _run_held(bench: BenchConfig, root: Path, all_jobs: list[Job], jobs: int | None, report: bool,
              log) -> dict:
    """:func:`run_bench` once its folder is held."""
    import multiprocessing

    _claim(root)
    check_unchanged(all_jobs)
    at_once = _at_once(jobs or bench.jobs, bench.workers, log)
    (root / BENCH_RECORD).write_text(json.dumps(_bench_record(bench), indent=2) + "\n")
    outcomes = {}
    todo = []
    for job in all_jobs:
        if job_state(job)[0] == "done":
            outcomes[job.name] = {"status": "done", "skipped": True}
        else:
            todo.append(job)
    log(f"cgda bench: {len(all_jobs)} jobs, {len(all_jobs) - len(todo)} finished before, "
        f"{len(todo)} to run, {at_once} at once -> {root}")
    context = multiprocessing.get_context("spawn")
    running: dict = {}
    started: dict = {}
    finished = len(all_jobs) - len(todo)
    interrupted = False
    try:
        while todo or running:
            while todo and len(running) < at_once:
                job = todo.pop(0)
                running[job.name] = (job, _start(job, context))
                started[job.name] = time.perf_counter()
            for name, (job, process) in list(running.items()):
                if process.exitcode is None:
                    continue
                process.join()
                del running[name]
                outcomes[name] = _outcome(job, process.exitcode)
                finished += 1
                log(printable(f"[{finished}/{len(all_jobs)}] "
                              + _line(job, outcomes[name], time.perf_counter() - started[name])))
            time.sleep(POLL_S)
    except KeyboardInterrupt:
        interrupted = True
        _stop(running)
        for name, (job, _process) in running.items():
            outcomes[name] = {"status": "interrupted"}
    except BaseException:
        _stop(running)   # else multiprocessing joins the running jobs at exit: a hang
        raise
    summary = None
    if report:
        from ..report import write_report
        summary = write_report(root, all_jobs, outcomes, description=bench.description)
        log(f"report -> {root / 'summary.md'}")
    if interrupted:
        log(f"interrupted; run the same command again to resume ({finished} of {len(all_jobs)} "
            "jobs finished)")
        raise KeyboardInterrupt
    return summary


#: The record of a bench's settings, written first into its folder: what marks a
#: folder as a bench's (one holding other files and none of these is refused).
BENCH_RECORD = "bench.json"


def _claim(root: Path) -> None:
    """Check that ``root`` (held) is new, empty or a bench's folder (it holds a
    bench.json of ours): a bench never writes beside files it did not write."""
    from ..folders import LOCK

    theirs = sorted(p.name for p in root.iterdir() if p.name != LOCK)
    if not theirs:
        return
    record = root / BENCH_RECORD
    if record.is_file():
        if _a_bench_record(record):
            return
        raise BenchError(f"--out {root} holds a {BENCH_RECORD} that is not a cgda bench's: not a "
                         "bench's folder, so nothing is written there; give an empty or new --out")
    shown = ", ".join(theirs[:5]) + (f" and {len(theirs) - 5} more" if len(theirs) > 5 else "")
    raise BenchError(f"--out {root} is not empty ({shown}) and holds no bench (no {BENCH_RECORD}): "
                     "a bench writes jobs/, bench.json, summary.* and plots there, so it takes only "
                     "an empty or new folder, or one of an earlier bench; give another --out")


def _a_bench_record(path: Path) -> bool:
    """Whether ``path`` is a bench.json as :func:`_bench_record` writes it."""
    from ...validation import parse_document, read_text

    try:
        raw = parse_document(read_text(path, what=BENCH_RECORD, error=BenchError), str(path))
    except ValueError:
        return False
    return isinstance(raw, dict) and {"format_version", "actions", "agents"} <= set(raw)


def _at_once(wanted: int, workers: int, log) -> int:
    """How many jobs run at once: ``wanted``, at most the usable cores //
    ``workers`` (one job at least)."""

    fits = max(1, limits.usable_cores() // workers)
    if wanted > fits:
        log(f"cgda bench: {wanted} jobs at once asked for, but {limits.usable_cores()} usable cores run "
            f"{fits} of {workers} worker(s) each: {fits} at once")
        return fits
    return wanted


def _stop(running: dict) -> None:
    """After Ctrl-C: the jobs got SIGINT too (one process group); give them a
    moment to exit, then terminate the rest."""
    deadline = time.monotonic() + GRACE_S
    for _job, process in running.values():
        if process.exitcode is None and process.pid is not None:
            try:
                os.kill(process.pid, signal.SIGINT)
            except ProcessLookupError:
                pass
    for _job, process in running.values():
        process.join(max(0.0, deadline - time.monotonic()))
        if process.exitcode is None:
            process.terminate()
            process.join()


def _bench_record(bench: BenchConfig) -> dict:
    return {"format_version": 1, "description": bench.description, "seeds": list(bench.seeds),
            "budget": bench.budget, "workers": bench.workers, "jobs": bench.jobs, "env": bench.env,
            "actions": bench.actions, "agents": bench.agents}
