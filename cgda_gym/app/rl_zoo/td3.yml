# RL Baselines3 Zoo hyperparameters of TD3 for cgda-gym's actions (10-step
# episodes). See ppo.yml for the command; --algo td3. Gaussian exploration
# noise of 0.1 (actions are in [-1, 1]), the same warm-up as SAC.
CGDA-Wax-v0: &cgda
  n_envs: 4
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  noise_type: 'normal'
  noise_std: 0.1
  learning_starts: 200
  batch_size: 128
  learning_rate: !!float 1e-3
  gamma: 0.99
  buffer_size: 100000
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[256, 256])"

CGDA-Move-v0:
  <<: *cgda

CGDA-Rotate-v0:
  <<: *cgda

CGDA-Paint-v0:
  <<: *cgda
