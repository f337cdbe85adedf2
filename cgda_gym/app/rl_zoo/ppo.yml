# RL Baselines3 Zoo hyperparameters of PPO for cgda-gym's actions (10-step
# episodes: one step per waypoint, the dense reward). Train with
#   python -m rl_zoo3.train --algo ppo --env CGDA-Wax-v0 --gym-packages cgda_gym \
#       --conf-file "$(python -c 'import cgda_gym.app.rl_zoo as z; print(z.conf_file("ppo"))')" \
#       --tensorboard-log runs/tb -f runs/zoo
# The settings mirror the `ppo` agent (agents/rl.py): rollouts of whole
# episodes, observations and rewards normalized (VecNormalize). The default
# DummyVecEnv and `--vec-env subproc` learned within noise of each other here
# (0.8 to 1.2, benchmarks/bench_rl_throughput.py).
CGDA-Wax-v0: &cgda
  n_envs: 4
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  normalize: true
  n_steps: 50
  batch_size: 50
  n_epochs: 10
  learning_rate: !!float 3e-4
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))"

CGDA-Move-v0:
  <<: *cgda

CGDA-Rotate-v0:
  <<: *cgda

CGDA-Paint-v0:
  <<: *cgda
