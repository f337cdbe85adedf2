"""Checkpoints that hold data, not code: the log of a run, replayed on resume.

A deterministic ask/tell agent is fully described by how it was made (its
class, its Problem and options, hence its seed) and by what it was told. So a
checkpoint stores no agent at all, only that log, in ``.npz`` archives read
with ``allow_pickle=False`` (nothing in them can run when loaded). The
checkpoint file itself (e.g. ``checkpoint.npz``) holds:

=================  ==========================  ===========================================
array              dtype, shape                what
=================  ==========================  ===========================================
``header``         text (JSON)                 ``format_version``, ``agent`` (its class,
                                               ``module:qualname``), ``dimension``,
                                               ``settings`` (the caller's record of the
                                               run), ``wall_time_s``, ``tells``,
                                               ``evaluations``, ``parts``
``candidates``     float64 (n, dimension)      the batches asked and told, in order
``values``         float64 (n,)                the values told
``sizes``          int64 (tells here,)         the length of each batch
``evaluations``    int64 (tells here,)         ``agent.result.evaluations`` after each tell
=================  ==========================  ===========================================

So that writing it after every tell stays cheap however long the run, the
older part of the log is sealed, every :data:`PART_BYTES` or so, into *part*
files beside it (``checkpoint-part0001.npz``, ...: the same four log arrays
and a header), written once and listed in the header's ``parts`` with their
tells and SHA-256; the checkpoint file holds the tells after the last part.
A run folder with its parts is the checkpoint.

An agent whose state a replay cannot rebuild (one that trains a network on an
environment) offers ``get_state()`` and ``set_state(state)`` instead
(:mod:`agents.snapshot`). Its checkpoint also holds that state, written
after every tell into a *state* file beside it (``checkpoint-state000012.npz``,
named by its tell, written before the checkpoint that lists it in the
header's ``state`` with its SHA-256, the previous one removed after), and a
resume gives the fresh agent that state instead of replaying: its
``result`` is rebuilt from the log, then ``set_state`` takes the rest.

:func:`agents.optimize` writes it atomically after every tell (a temporary
file in the same folder, fsync, ``os.replace``; a part before the file that
lists it), so a process killed at any moment leaves the previous checkpoint
whole. To resume, :meth:`Checkpoint.replay` takes a *fresh* agent made
exactly as the first one was and replays the log: each ``ask()`` must give
the logged candidates bit for bit (else :class:`ReplayError`, "the agent did
not replay: is it deterministic?"), then the logged values are told. The
agent is then in the state it had when the checkpoint was written, Generator
included, and the run goes on as if never interrupted (:meth:`Checkpoint.restore`
replays, or sets the saved state). An agent that can do neither declares
``checkpointable = False``.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cgda_gym.errors import UserError
from cgda_gym.validation import check_format_version, check_regular_file, differences, read_npz, unique_keys
from cgda_gym.writes import write_atomically

from . import snapshot

__all__ = ["Checkpoint", "CheckpointError", "ReplayError", "read_checkpoint", "write_atomically",
           "differences", "CHECKPOINT_FORMAT_VERSION"]

#: The ``format_version`` written into, and understood in, a checkpoint's header.
CHECKPOINT_FORMAT_VERSION = 1
#: The log is sealed into a part file once the checkpoint's own log exceeds this.
PART_BYTES = 64 * 1024
_ARRAYS = ("header", "candidates", "values", "sizes", "evaluations")
_PART_NAME = re.compile(r"[A-Za-z0-9_.-]+-part[0-9]{4,}\.npz")
_STATE_NAME = re.compile(r"[A-Za-z0-9_.-]+-state[0-9]{6,}\.npz")


class CheckpointError(UserError):
    """A checkpoint cannot be read, or does not belong to the run resuming it."""


class ReplayError(CheckpointError):
    """A fresh agent did not retrace the logged run."""


def agent_class(agent) -> str:
    """``module:qualname`` of the agent's class: what a checkpoint is written by."""
    kind = type(agent)
    return f"{kind.__module__}:{kind.__qualname__}"


def canonical_settings(settings: Mapping | None, where: str) -> dict:
    """``settings`` as JSON will give them back (tuples become lists)."""
    try:
        return json.loads(json.dumps(dict(settings or {}), allow_nan=False))
    except (TypeError, ValueError) as err:
        raise CheckpointError(f"{where}: settings must be JSON values (finite numbers, strings, "
                              f"bools, lists, mappings): {err}") from None


@dataclass
class Checkpoint:
    """The log of a run: how its agent was made and everything it was told.

    Attributes:
        agent: the agent's class, ``module:qualname``.
        dimension: its genome length.
        settings: the caller's record of the run (JSON values), compared on resume.
        wall_time_s: wall time spent when it was written.
        candidates, values: the log, one array per tell.
        evaluations_after: ``agent.result.evaluations`` after each tell.
        parts: the part files the older tells are sealed in (name, tells, sha256).
        state: the agent's state file (name, tells, sha256), for an agent
            checkpointed by its state (None: the log is replayed).
        path: the file it was read from (None for one not yet written).
    """

    agent: str
    dimension: int
    settings: dict = field(default_factory=dict)
    wall_time_s: float = 0.0
    candidates: list = field(default_factory=list, repr=False)
    values: list = field(default_factory=list, repr=False)
    evaluations_after: list = field(default_factory=list, repr=False)
    parts: list = field(default_factory=list, repr=False)
    state: dict | None = field(default=None, repr=False)
    path: Path | None = None

    @property
    def tells(self) -> int:
        """Batches told."""
        return len(self.candidates)

    @property
    def evaluations(self) -> int:
        """``agent.result.evaluations`` after the last tell (0 before any)."""
        return self.evaluations_after[-1] if self.evaluations_after else 0

    @property
    def name(self) -> str:
        return self.path.name if self.path is not None else "the checkpoint"

    @property
    def _sealed(self) -> int:
        return sum(part["tells"] for part in self.parts)

    def record(self, candidates, values, evaluations: int) -> None:
        """Log one tell: the candidates asked, the values told, the agent's count after it."""
        candidates = np.array(candidates, dtype=np.float64)  # copies: the agent may reuse its arrays
        self.candidates.append(candidates.reshape(-1, self.dimension))
        self.values.append(np.array(values, dtype=np.float64).reshape(-1))
        self.evaluations_after.append(int(evaluations))

    def save(self, path: str | os.PathLike, wall_time_s: float, state=None) -> Path:
        """Write the log to ``path`` atomically (see :func:`write_atomically`),
        first sealing its older tells into a part file when they exceed
        :data:`PART_BYTES`, and first writing ``state`` (the agent's
        ``get_state()``, if it is checkpointed by its state) into a state file."""
        path = Path(path)
        self.wall_time_s = float(wall_time_s)
        first = self._sealed
        if path != self.path:
            self.path = path
        tail = range(first, self.tells)
        if sum(self.candidates[i].nbytes + self.values[i].nbytes for i in tail) > PART_BYTES:
            name = f"{path.stem}-part{len(self.parts) + 1:04d}.npz"
            data = self._archive(tail, {"format_version": CHECKPOINT_FORMAT_VERSION,
                                        "part": len(self.parts) + 1, "dimension": self.dimension})
            write_atomically(path.with_name(name), lambda f: f.write(data))
            self.parts.append({"file": name, "tells": len(tail),
                               "sha256": hashlib.sha256(data).hexdigest()})
            tail = range(self.tells, self.tells)
        previous = self.state
        if state is not None:
            name = f"{path.stem}-state{self.tells:06d}.npz"
            data = snapshot.pack(state, {"agent": self.agent, "tells": self.tells})
            write_atomically(path.with_name(name), lambda f: f.write(data))
            self.state = {"file": name, "tells": self.tells, "sha256": hashlib.sha256(data).hexdigest()}
        header = {"format_version": CHECKPOINT_FORMAT_VERSION, "agent": self.agent,
                  "dimension": self.dimension, "settings": self.settings,
                  "wall_time_s": self.wall_time_s, "tells": self.tells,
                  "evaluations": self.evaluations, "parts": self.parts}
        if self.state is not None:
            header["state"] = self.state
        data = self._archive(tail, header)
        written = write_atomically(path, lambda f: f.write(data))
        if previous is not None and previous["file"] != self.state["file"]:
            path.with_name(previous["file"]).unlink(missing_ok=True)  # no checkpoint lists it now
        return written

    def _archive(self, tells: range, header: dict) -> bytes:
        """The .npz bytes of the log's ``tells`` under ``header``."""
        buffer = io.BytesIO()
        np.savez(buffer, header=np.array(json.dumps(header)),
                 candidates=np.concatenate([self.candidates[i] for i in tells] or
                                           [np.zeros((0, self.dimension))]),
                 values=np.concatenate([self.values[i] for i in tells] or [np.zeros(0)]),
                 sizes=np.array([len(self.candidates[i]) for i in tells], dtype=np.int64),
                 evaluations=np.array([self.evaluations_after[i] for i in tells], dtype=np.int64))
        return buffer.getvalue()

    def check_settings(self, settings: Mapping | None, *, may_differ: tuple[str, ...] = ()) -> None:
        """CheckpointError naming every difference unless ``settings`` are the
        recorded ones, but in the keys ``may_differ``."""
        wrong = [w for w in differences(self.settings, canonical_settings(settings, self.name))
                 if w[0] not in may_differ]
        if wrong:
            raise CheckpointError(f"{self.name} was written for " + "; ".join(
                f"{key} {old!r}, not {new!r}" for key, old, new in wrong))

    def restore(self, agent):
        """Bring ``agent``, a fresh one made as the logged one was, to the
        logged state: from the saved state if the checkpoint holds one, else
        by :meth:`replay`; returns it."""
        if self.state is None:
            return self.replay(agent)
        self._check_agent(agent)
        if not callable(getattr(agent, "set_state", None)):
            raise CheckpointError(f"{self.name} holds an agent's state, but {agent_class(agent)} "
                                  "has no set_state() to take it")
        where = self.path.with_name(self.state["file"])
        if not where.exists():
            raise CheckpointError(f"{self.name}: its state file {where.name} is missing (a checkpoint "
                                  "is the run folder with every file it lists)")
        check_regular_file(where, "checkpoint state file", error=CheckpointError)
        data = where.read_bytes()
        if hashlib.sha256(data).hexdigest() != self.state["sha256"]:
            raise CheckpointError(f"{where}: not the state {self.name} was written with "
                                  "(its SHA-256 differs)")
        try:
            header, state = snapshot.unpack(data, str(where))
        except ValueError as err:
            raise CheckpointError(str(err)) from None
        if header.get("agent") != self.agent or header.get("tells") != self.tells:
            raise CheckpointError(f"{where}: the state of {header.get('agent')} after "
                                  f"{header.get('tells')} tells, not of {self.agent} after {self.tells}")
        result = agent.result
        for candidates, values, count in zip(self.candidates, self.values, self.evaluations_after):
            result.evaluations = count - len(values)  # what the agent had counted before this tell
            result.update(candidates, values)
        try:
            agent.set_state(state)
        except (ValueError, KeyError, TypeError, IndexError, RuntimeError) as err:
            raise CheckpointError(f"{where}: {agent_class(agent)} cannot take this state "
                                  f"({type(err).__name__}: {err})") from None
        return agent

    def _check_agent(self, agent) -> None:
        if agent_class(agent) != self.agent or agent.dimension != self.dimension:
            raise ReplayError(f"{self.name} was written by {self.agent} on {self.dimension} "
                              f"dimensions, not by {agent_class(agent)} on {agent.dimension}")

    def replay(self, agent):
        """Bring ``agent``, a fresh one made as the logged one was, to the logged
        state by replaying every ask and tell; returns it. ReplayError when it
        is of another class or dimension, or asks anything else."""
        self._check_agent(agent)
        for i, (logged, values, count) in enumerate(zip(self.candidates, self.values,
                                                        self.evaluations_after)):
            asked = np.ascontiguousarray(agent.ask(), dtype=np.float64)
            where = f"{self.name}, tell {i + 1} of {self.tells}"
            if asked.shape != logged.shape:
                raise _not_replayed(where, f"it asked {asked.shape} candidates, the log holds "
                                           f"{logged.shape}")
            same = asked.view(np.uint64) == logged.view(np.uint64)  # bit for bit: -0.0, NaN too
            if not same.all():
                row, col = (int(v) for v in np.argwhere(~same)[0])
                raise _not_replayed(where, f"candidate {row}, value {col} is "
                                           f"{float(asked[row, col])!r}, the log holds "
                                           f"{float(logged[row, col])!r}")
            agent.tell(asked, values)
            if agent.result.evaluations != count:
                raise _not_replayed(where, f"it counts {agent.result.evaluations} evaluations, "
                                           f"the log {count}")
        return agent


def _not_replayed(where: str, detail: str) -> ReplayError:
    return ReplayError(f"the agent did not replay: is it deterministic? ({where}: {detail}). "
                       "An agent that cannot retrace its run declares checkpointable = False. A run "
                       "begun by another version of cgda-gym may have met other defaults (CHANGELOG.md's "
                       "Migration notes; the GA held 10 individuals before 0.9): resume it with that "
                       "version.")


def read_checkpoint(path: str | os.PathLike) -> Checkpoint:
    """The log in the checkpoint file ``path`` (and its parts); CheckpointError
    naming the file when one is missing, damaged, of another format version
    or inconsistent. Nothing is unpickled: object arrays are refused."""
    path = check_regular_file(path, "checkpoint file", error=CheckpointError)
    header, log = _read_log(path, path.read_bytes() if _is_zip(path) else None)
    parts = header["parts"]
    candidates, values, counts = [], [], []
    for k, part in enumerate(parts, 1):
        if not (isinstance(part, dict) and isinstance(part.get("file"), str)
                and _PART_NAME.fullmatch(part["file"]) and type(part.get("tells")) is int
                and isinstance(part.get("sha256"), str)):
            raise CheckpointError(f"{path}: the header's part {k} is invalid ({part!r})")
        where = path.with_name(part["file"])
        if not where.exists():
            raise CheckpointError(f"{path}: its part {where.name} is missing (a checkpoint is "
                                  "the run folder with every part)")
        check_regular_file(where, "checkpoint part", error=CheckpointError)
        data = where.read_bytes()
        if hashlib.sha256(data).hexdigest() != part["sha256"]:
            raise CheckpointError(f"{where}: not the part {path.name} was written with "
                                  "(its SHA-256 differs)")
        part_header, part_log = _read_log(where, data, dimension=header["dimension"])
        if part_header.get("part") != k or len(part_log[0]) != part["tells"]:
            raise CheckpointError(f"{where}: not part {k} of {part['tells']} tells")
        for into, got in zip((candidates, values, counts), part_log):
            into.extend(got)
    for into, got in zip((candidates, values, counts), log):
        into.extend(got)
    state = header.get("state")
    if state is not None and not (isinstance(state, dict) and isinstance(state.get("file"), str)
                                  and _STATE_NAME.fullmatch(state["file"])
                                  and state.get("tells") == header["tells"]
                                  and isinstance(state.get("sha256"), str)):
        raise CheckpointError(f"{path}: the header's state is invalid ({state!r})")
    if len(candidates) != header["tells"] or (counts and counts[-1] != header["evaluations"]):
        raise CheckpointError(f"{path}: the header counts {header['tells']} tells and "
                              f"{header['evaluations']} evaluations, the log {len(candidates)} "
                              f"and {counts[-1] if counts else 0}")
    return Checkpoint(agent=header["agent"], dimension=header["dimension"],
                      settings=header["settings"], wall_time_s=header["wall_time_s"],
                      candidates=candidates, values=values, evaluations_after=counts,
                      parts=list(parts), state=state, path=path)


def _is_zip(path: Path) -> bool:
    with open(path, "rb") as f:
        return f.read(2) == b"PK"  # a zip archive, as np.savez writes; a pickle begins otherwise


def _read_log(path: Path, data: bytes | None, dimension: int | None = None):
    """(header, (candidates, values, evaluations after) per tell) of one file's bytes."""
    if data is None or data[:2] != b"PK":
        raise CheckpointError(f"{path}: not a checkpoint archive (.npz); a pickled checkpoint of "
                              "cgda-gym 0.1 is not read, since loading it could run code")
    arrays = read_npz(data, str(path), error=CheckpointError, what="checkpoint")
    missing = [k for k in _ARRAYS if k not in arrays]
    if missing:
        raise CheckpointError(f"{path}: not a checkpoint (missing {missing})")
    header = _header(arrays["header"], path, part=dimension is not None)
    dimension = header["dimension"] if dimension is None else dimension
    candidates, values = arrays["candidates"], arrays["values"]
    sizes, counts = arrays["sizes"], arrays["evaluations"]
    tells = sizes.shape[0] if sizes.ndim else 0   # a 0-d sizes is refused just below
    for key, a, kind, shape in (("candidates", candidates, "f", (None, dimension)),
                                ("values", values, "f", (None,)), ("sizes", sizes, "iu", (None,)),
                                ("evaluations", counts, "iu", (tells,))):
        if a.dtype.kind not in kind or a.ndim != len(shape) or \
                any(want is not None and got != want for got, want in zip(a.shape, shape)):
            raise CheckpointError(f"{path}: array {key!r} is {a.dtype} of shape {a.shape}, not "
                                  f"{'float' if kind == 'f' else 'integer'} of shape "
                                  f"{tuple('n' if s is None else s for s in shape)}")
    if (sizes < 0).any() or int(sizes.sum()) != len(candidates) or len(values) != len(candidates):
        raise CheckpointError(f"{path}: the batch sizes add up to {int(sizes.sum())}, but it holds "
                              f"{len(candidates)} candidates and {len(values)} values")
    if not np.isfinite(values).all():
        raise CheckpointError(f"{path}: a told value is not finite")
    bounds = np.cumsum(sizes)[:-1]
    log = (np.split(candidates, bounds) if tells else [], np.split(values, bounds) if tells else [],
           [int(c) for c in counts])
    return header, log


def _header(array: np.ndarray, path: Path, part: bool = False) -> dict:
    if array.dtype.kind != "U" or array.ndim != 0:
        raise CheckpointError(f"{path}: 'header' must be one JSON text, got {array.dtype} of "
                              f"shape {array.shape}")
    try:
        header = json.loads(str(array), object_pairs_hook=unique_keys)
    except ValueError as err:
        raise CheckpointError(f"{path}: the header is not valid JSON ({err})") from None
    if not isinstance(header, dict):
        raise CheckpointError(f"{path}: the header is not a JSON object")
    check_format_version(header.get("format_version"), str(path), (CHECKPOINT_FORMAT_VERSION,),
                         what="checkpoints", error=CheckpointError)
    if part:
        return header
    checks = {"agent": lambda v: isinstance(v, str) and v,
              "dimension": lambda v: type(v) is int and v >= 1,
              "settings": lambda v: isinstance(v, dict),
              "wall_time_s": lambda v: type(v) in (int, float) and math.isfinite(v) and v >= 0,
              "tells": lambda v: type(v) is int and v >= 0,
              "evaluations": lambda v: type(v) is int and v >= 0,
              "parts": lambda v: isinstance(v, list)}
    for key, ok in checks.items():
        if key not in header or not ok(header[key]):
            raise CheckpointError(f"{path}: the header's {key!r} is missing or invalid "
                                  f"({header.get(key)!r})")
    return header
