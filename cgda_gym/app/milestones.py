"""When a run's best execution first reached human level on every measure
(``result.json``'s ``first_at_human_level``), and ``--until human-level``.

:class:`HumanLevelWatch` is the loop's callback: after every tell that
improved the best objective, it plays the new best once (on the run's own
environment: an episode outside the budget, never told to the agent) and
scores it; the first at human level is recorded, with the agent's
evaluations so far (the unit of ``result.json``'s ``evaluations`` and
``history``: the episodes that chose the start are ``start.episodes``) and
the run's wall time, in ``milestones.json`` at once, so that a run
interrupted later keeps it.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

from ..errors import UserError

__all__ = ["HumanLevelWatch", "MILESTONES", "recorded", "check_first"]

MILESTONES = "milestones.json"


def check_first(first, where: str, error: type[Exception] = ValueError) -> dict:
    """``first`` (``first_at_human_level`` as milestones.json and result.json
    hold it) as ``{"evaluations": int >= 1, "seconds": float >= 0}``, or
    ``error`` naming ``where``."""
    evaluations = first.get("evaluations") if isinstance(first, dict) else None
    seconds = first.get("seconds") if isinstance(first, dict) else None
    if not (isinstance(first, dict) and set(first) == {"evaluations", "seconds"}
            and type(evaluations) is int and evaluations >= 1 and type(seconds) in (int, float)
            and math.isfinite(seconds) and seconds >= 0):
        raise error(f"{where}: first_at_human_level must be an object of evaluations (an integer >= 1) "
                    f"and seconds (a finite number >= 0), got {first!r}"[:300])
    return {"evaluations": evaluations, "seconds": float(seconds)}


def recorded(folder) -> dict | None:
    """What ``folder/milestones.json`` records of the run's first time at
    human level (None: no file, or not reached); ValueError naming the file
    when it is not a regular file or not a record of one."""
    path = Path(folder) / MILESTONES
    if not (path.exists() or path.is_symlink()):
        return None
    if not path.is_file():
        raise UserError(f"{path}: not a regular file; a run writes its milestones.json there: "
                        "remove or rename it")
    from ..validation import parse_document, read_text

    raw = parse_document(read_text(path, what=MILESTONES), str(path))
    first = raw.get("first_at_human_level") if isinstance(raw, dict) else None
    if first is None:
        return None
    try:
        return check_first(first, str(path))
    except ValueError as err:
        raise UserError(f"{err}; remove the file to find it again from the run's next improvement") from None


class HumanLevelWatch:
    """The callback of :func:`agents.optimize` that finds the first best at human level.

    Args:
        env: the environment a genome is played on (its ``judge`` scores it).
        stop: return True (stop the run) once it is reached (``--until human-level``).
        folder: the run's folder, where ``milestones.json`` is written (None: nowhere).
        elapsed: wall time the run had spent before this watch began (a resumed run's).

    Attributes:
        first: ``{"evaluations": int, "seconds": float}`` once reached, else None.
    """

    def __init__(self, env, *, stop: bool = False, folder: Path | None = None, elapsed: float = 0.0):
        self.env = env
        self.stop = bool(stop)
        self.path = None if folder is None else Path(folder) / MILESTONES
        self._start = time.perf_counter() - elapsed
        self._best = math.inf
        self.first = None if folder is None else recorded(folder)

    def __call__(self, agent) -> bool:
        result = agent.result
        if self.first is None and result.genome is not None and result.value < self._best:
            self._best = result.value
            from ..task.rollout import rollout

            info = rollout(self.env, result.genome)[1]
            if self.env.unwrapped.judge.score(info["trajectory"]).at_human_level:
                self.first = {"evaluations": result.evaluations,
                              "seconds": round(time.perf_counter() - self._start, 3)}
                if self.path is not None:
                    from agents.checkpoint import write_atomically

                    text = json.dumps({"first_at_human_level": self.first}, indent=2) + "\n"
                    write_atomically(self.path, lambda f: f.write(text.encode("utf-8")))
        return self.stop and self.first is not None
