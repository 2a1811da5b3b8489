# RL Baselines3 Zoo hyperparameters for A2C (MlpPolicy) on the paper's grids: a baseline
# for FosterAC, not tuned yet (docs/tuning.md has the commands). Starting values: the
# zoo's CartPole-v1 entry (8 envs, SB3's A2C defaults otherwise) with a small entropy
# bonus (0.01) for the sparse goal reward.

CameraGrid-v0:
  env_kwargs:
    grid: [20, 20]
  n_envs: 8
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  ent_coef: 0.01

NavigationGrid-v0:
  env_kwargs:
    grid: [21, 21]
  n_envs: 8
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  ent_coef: 0.01
