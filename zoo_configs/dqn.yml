# RL Baselines3 Zoo hyperparameters for DQN (MlpPolicy) on the paper's grids: a baseline
# for FosterAC, not tuned yet (docs/tuning.md has the commands). Starting values: the
# zoo's Acrobot-v1 entry, with CartPole-v1's learning_starts (1000).

CameraGrid-v0:
  env_kwargs:
    grid: [20, 20]
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 6.3e-4
  batch_size: 128
  buffer_size: 50000
  learning_starts: 1000
  gamma: 0.99
  target_update_interval: 250
  train_freq: 4
  gradient_steps: -1
  exploration_fraction: 0.12
  exploration_final_eps: 0.1
  policy_kwargs: "dict(net_arch=[256, 256])"

NavigationGrid-v0:
  env_kwargs:
    grid: [21, 21]
  n_timesteps: !!float 1.5e5
  policy: 'MlpPolicy'
  learning_rate: !!float 6.3e-4
  batch_size: 128
  buffer_size: 50000
  learning_starts: 1000
  gamma: 0.99
  target_update_interval: 250
  train_freq: 4
  gradient_steps: -1
  exploration_fraction: 0.12
  exploration_final_eps: 0.1
  policy_kwargs: "dict(net_arch=[256, 256])"
