"""Optimizer plugins for cgda-gym: the agents that execute an action by
searching the robot's joint trajectory (the paper's tournament GA, CMA-ES,
random search, RL baselines). They arrive with the agents issue, on top of the
``CGDA-v0`` environment; this package is their home."""
