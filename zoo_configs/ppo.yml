# RL Baselines3 Zoo hyperparameters for PPO (MlpPolicy) on the paper's grids: a baseline
# for FosterAC, not tuned yet (docs/tuning.md has the commands). Starting values: SB3's
# PPO defaults (gamma 0.99, gae_lambda 0.95, n_epochs 10, learning_rate 3e-4, clip 0.2)
# with 8 envs and 256-sample batches as in the zoo's CartPole-v1 entry, 128-step
# rollouts, and a small entropy bonus (0.01) for the sparse goal reward.

CameraGrid-v0:
  env_kwargs:
    grid: [20, 20]
  n_envs: 8
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  n_steps: 128
  batch_size: 256
  gae_lambda: 0.95
  gamma: 0.99
  n_epochs: 10
  ent_coef: 0.01
  learning_rate: !!float 3e-4

NavigationGrid-v0:
  env_kwargs:
    grid: [21, 21]
  n_envs: 8
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  n_steps: 128
  batch_size: 256
  gae_lambda: 0.95
  gamma: 0.99
  n_epochs: 10
  ent_coef: 0.01
  learning_rate: !!float 3e-4
