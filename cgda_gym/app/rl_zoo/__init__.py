"""Hyperparameters of RL Baselines3 Zoo (``rl_zoo3``) for cgda-gym's
environments, shipped with the package: ``ppo.yml``, ``sac.yml``, ``td3.yml``,
each with entries for the four actions (``CGDA-Wax-v0``, ``CGDA-Move-v0``,
``CGDA-Rotate-v0``, ``CGDA-Paint-v0``)::

    python -m rl_zoo3.train --algo ppo --env CGDA-Wax-v0 --gym-packages cgda_gym \\
        --conf-file "$(python -c 'import cgda_gym.app.rl_zoo as z; print(z.conf_file("ppo"))')" \\
        --tensorboard-log runs/tb -f runs/zoo

TensorBoard then shows the training curves (``tensorboard --logdir runs/tb``).
"""

from pathlib import Path

from ...errors import UserError

__all__ = ["conf_file", "ALGORITHMS"]

ALGORITHMS = ("ppo", "sac", "td3")


def conf_file(algorithm: str) -> Path:
    """The shipped hyperparameter file of ``algorithm`` (ppo, sac or td3)."""
    if algorithm not in ALGORITHMS:
        raise UserError(f"no shipped rl_zoo3 hyperparameters for {algorithm!r}; available: "
                        f"{', '.join(ALGORITHMS)}")
    return Path(__file__).with_name(f"{algorithm}.yml")
