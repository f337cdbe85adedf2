"""Where a run's search starts (``--init``): the home pose, the demonstration
replayed through the arm's inverse kinematics, or the better of the two.

The paper proposes joining CGDA with programming by demonstration: the
robot's first guess is the demonstrated motion, and the search on the effect
corrects what the kinematics get wrong (a hand in the camera's way, a block
that sags in the grasp). :func:`choose_start` gives the agents that guess
through their :class:`~agents.base.Problem`: ``x0`` and ``refine``, with the
demonstration beside it.

* ``home``: ``x0`` is the genome that holds the start pose (cgda-gym 0.9's
  start); ``refine`` None.
* ``replay``: ``x0`` is the demonstration (evaluated once, to set the step),
  and ``refine`` the step to refine it with: :data:`NEAR_STEP` when its
  objective is within :data:`NEAR` times the human's, else :data:`FAR_STEP`.
  An action with no motion to imitate starts from home, and the start says
  why.
* ``best`` (the default): both are evaluated (two episodes, counted in the
  run's episodes), and the search starts from the lower objective (from
  home as a first guess, ``refine`` None).

The steps are measured (CMA-ES from the replay, seeds 0 to 2, until human
level): a step of 0.005 of the box's width reached human level on WAX in
28 to 42 episodes, MOVE 28 to 56 and a LIFT 196 to 322, where 0.01 took
MOVE 154 to 518 and 0.025 took 798 and 994 (seeds 3 and 2), the LIFT of
``benchmarks/own_actions.py`` (its replay 3.0 times the human's objective)
714 to 924; PAINT's replay,
23 times the human's objective, needed 0.025 (360 episodes at seed 0;
2,715 at 0.005, and none within 3,000 at 0.15, seeds 0 and 1).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Start", "choose_start", "plays_once", "problem_for", "too_small_a_budget", "NEAR",
           "NEAR_STEP", "FAR_STEP"]

#: A start within this many times the human's objective is refined with NEAR_STEP
#: (measured between: a LIFT's replay at 3 times went faster with it, PAINT's at 23 slower).
NEAR = 5.0
#: The refining steps, as fractions of the genome box's width (``Problem.refine``).
NEAR_STEP = 0.005
FAR_STEP = 0.025


@dataclass(frozen=True)
class Start:
    """A run's start.

    Attributes:
        init: as asked (``best``, ``replay``, ``home``).
        source: what ``x0`` is: ``"home"`` or ``"replay"``.
        x0: the genome the search starts from.
        demonstration: the replayed demonstration's genome (None: none).
        objectives: the objective of each start evaluated to choose (``best``).
        episodes: the episodes spent choosing (2 for ``best``, 1 for ``replay``, else 0).
        note: why the demonstration is missing, when it is.
        reach: where the reference leaves the arm's reach, found from the
            demonstration's kinematics (:func:`~cgda_gym.task.checks.reach_note`;
            None: it never does, or there is no demonstration).
    """

    init: str
    source: str
    x0: np.ndarray = field(repr=False)
    demonstration: np.ndarray | None = field(repr=False)
    objectives: dict = field(default_factory=dict)
    episodes: int = 0
    note: str | None = None
    reach: str | None = None

    #: the step to refine x0 with (``Problem.refine``; None: x0 is a first guess)
    refine: float | None = None

    def to_dict(self) -> dict:
        """What ``result.json`` records under ``start``."""
        return {"init": self.init, "source": self.source, "objectives": dict(self.objectives),
                "episodes": self.episodes, "note": self.note, "reach": self.reach, "refine": self.refine}


def choose_start(init: str, evaluate) -> Start:
    """The start of a run that asked for ``init``, on the
    :class:`~cgda_gym.task.evaluation.TrajectoryEvaluator` ``evaluate``."""
    home = np.asarray(evaluate.home_genome, dtype=np.float64)
    demonstration = None if init == "home" else evaluate.demonstration
    if demonstration is None:
        note = None if init == "home" else \
            f"no demonstration to start from ({evaluate.demonstration_error}); the search starts from home"
        return Start(init, "home", home, None, note=note)
    from ..task.checks import reach_note

    base = evaluate.env.unwrapped
    reach = reach_note(evaluate.imitation, float(base.sample_times[-1]))
    starts = {"replay": demonstration} if init == "replay" else {"home": home, "replay": demonstration}
    values = evaluate(np.vstack(list(starts.values())))
    objectives = dict(zip(starts, map(float, values)))
    source = min(objectives, key=lambda name: (objectives[name], name != "replay"))
    human = base.judge.human_objective()
    near = human is not None and objectives["replay"] <= NEAR * human
    refine = None if source == "home" else NEAR_STEP if near else FAR_STEP
    return Start(init, source, starts[source], demonstration, objectives, episodes=len(starts),
                 reach=reach, refine=refine)


def plays_once(agent: str) -> bool:
    """Whether the agent named ``agent`` plays one episode and searches
    nothing (``replay``): it has no start to choose."""
    import agents

    return agents.capabilities(agent)["max_episodes"] == 1


def problem_for(config, evaluate, start: Start):
    """The :class:`~agents.base.Problem` a run of ``config`` (a
    :class:`~cgda_gym.app.config.RunConfig`) gives its agent, from ``start``
    on the evaluator ``evaluate``."""
    import agents

    return agents.Problem(dimension=evaluate.genome_size, seed=config.seed, x0=start.x0,
                          make_env=evaluate.make_env, batch=config.batch,
                          waypoint_size=evaluate.waypoint_size,
                          demonstration=evaluate.demonstration, refine=start.refine,
                          budget=config.max_evals)


def too_small_a_budget(config, agent) -> str:
    """What to say when ``config``'s budget could not hold ``agent``'s first batch."""
    first = getattr(agent, "population", None)
    return (f"the budget of {config.max_evals} evaluations is smaller than {config.agent}'s first "
            "batch of candidates" + (f" ({first})" if isinstance(first, int) else ""))
