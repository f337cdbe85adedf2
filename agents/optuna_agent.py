"""``optuna:NAME``: Optuna's samplers through a study's ask/tell interface
(``optuna:TPE``, ``optuna:CmaEs``, ``optuna:GP``, ``optuna:QMC``,
``optuna:Random``).

The genome's coordinates are the study's parameters ``x0``, ``x1``, ... each a
``FloatDistribution(low, high)`` of ``problem.bounds``; an ask is ``batch``
trials (``study.ask(distributions)``), a tell is ``study.tell(trial, D)`` for
each. The sampler is made with ``seed=problem.seed`` and its own keyword
options (``sampler_options``, e.g. ``{"n_startup_trials": 20}``). A first
guess ``problem.x0`` is the study's first trial (``study.enqueue_trial``,
Optuna's way of giving one; CmaEsSampler's own ``x0`` and ``sigma0`` are
deprecated since Optuna 4.9, so its mean starts at the centre of the box
with Optuna's step size, a sixth of the range). The study lives in memory; Optuna's INFO log of every trial is lowered to
WARNING (``optuna.logging``).

The agents never stop by themselves (the loop's budget does), are
deterministic for a seed, and never touch numpy's global random state
(:mod:`agents.external`). Install with ``pip install cgda-gym[bench]``
(``optuna:CmaEs`` also needs the ``cmaes`` package, ``optuna:GP`` torch).
"""

from __future__ import annotations

import numpy as np

from cgda_gym.errors import UnknownName, UserError

from .base import Problem
from .external import ExternalAgent, MemberFactory, close_matches_message

__all__ = ["OptunaAgent", "factory_for", "SAMPLERS"]

PREFIX = "optuna:"
#: agent name -> Optuna sampler class name
SAMPLERS = {"TPE": "TPESampler", "CmaEs": "CmaEsSampler", "GP": "GPSampler", "QMC": "QMCSampler",
            "Random": "RandomSampler"}


def _optuna():
    try:
        import optuna
    except ImportError:
        raise ImportError("the optuna: agents need optuna: pip install 'cgda-gym[bench]' "
                          "(or pip install optuna cmaes)") from None
    return optuna


def _check_name(name: str) -> None:
    if name not in SAMPLERS:
        raise UnknownName(close_matches_message("Optuna sampler", name, SAMPLERS))


class OptunaAgent(ExternalAgent):
    """An Optuna sampler on the genome box.

    Args:
        problem: dimension, bounds, seed, x0 (the first trial) and batch.
        sampler: a key of ``SAMPLERS`` (default TPE).
        batch: trials asked at once (the option, else ``problem.batch``, else 1).
        sampler_options: further keyword arguments of the sampler.
    """

    def __init__(self, problem: Problem, *, sampler: str = "TPE", batch: int | None = None,
                 sampler_options: dict | None = None):
        _check_name(sampler)
        if sampler_options is not None and not isinstance(sampler_options, dict):
            raise UserError(f"optuna:{sampler}: sampler_options must be a mapping, got {sampler_options!r}")
        super().__init__(problem, batch=batch, sampler=sampler, sampler_options=dict(sampler_options or {}))

    def _build(self) -> None:
        optuna = _optuna()
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        name = self.options["sampler"]
        options = {"seed": self.problem.seed, **self.options["sampler_options"]}
        if name == "CmaEs":
            options.setdefault("warn_independent_sampling", False)
        try:
            sampler = getattr(optuna.samplers, SAMPLERS[name])(**options)
        except (TypeError, ImportError) as err:
            raise UserError(f"optuna:{name}: cannot make {SAMPLERS[name]}({options}): {err}") from None
        low, high = self.bounds
        self.distributions = {k: optuna.distributions.FloatDistribution(low, high) for k in self._names()}
        self.study = optuna.create_study(direction="minimize", sampler=sampler)
        if self.problem.x0 is not None:
            self.study.enqueue_trial(dict(zip(self._names(), self.problem.x0.tolist())))
        self._pending: list = []

    def _names(self) -> list[str]:
        return [f"x{i}" for i in range(self.dimension)]

    def _ask(self) -> np.ndarray:
        self._pending = [self.study.ask(self.distributions) for _ in range(self.batch)]
        return np.array([[t.params[k] for k in self._names()] for t in self._pending])

    def _tell(self, candidates: np.ndarray, values: np.ndarray) -> None:
        import optuna

        pending, self._pending = self._pending, []
        names = self._names()
        for i, (x, value) in enumerate(zip(candidates, values)):
            trial = pending[i] if i < len(pending) else None
            if trial is not None and np.array_equal([trial.params[k] for k in names], x):
                self.study.tell(trial, float(value))
                continue
            if trial is not None:  # asked but not told as asked: close it, then add what was told
                self.study.tell(trial, state=optuna.trial.TrialState.FAIL)
            self.study.add_trial(optuna.trial.create_trial(
                params=dict(zip(names, x.tolist())), distributions=self.distributions, value=float(value)))


def factory_for(name: str) -> MemberFactory:
    """The factory of ``optuna:NAME`` (KeyError listing close matches if unknown)."""
    _check_name(name)
    return MemberFactory(OptunaAgent, PREFIX, "sampler", name)
