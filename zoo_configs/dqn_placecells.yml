# RL Baselines3 Zoo hyperparameters for dqn_placecells (--algo dqn) on the paper's grids.
# Written by `python scripts/tune.py --write-configs` from the Optuna studies in zoo_configs/optuna/tuning.db
# (docs/tuning_results.md); the objective is steps-to-solve, see scripts/tune.py.
# n_envs and n_timesteps are not tuned; n_timesteps is the comparison's budget.
# CameraGrid-v0: trial 18 of study dqn_placecells-CameraGrid-v0-20x20-steps-to-solve (20 finished trials, 11 complete), score 5,000: solved in 5,000 env steps.
# NavigationGrid-v0: trial 2 of study dqn_placecells-NavigationGrid-v0-21x21-steps-to-solve (20 finished trials, 10 complete), score 12,000: solved in 12,000 env steps.
# The place-cell extractor's grid follows the env: scripts/compare.py sets it for every size.

CameraGrid-v0:
  env_kwargs:
    grid:
    - 20
    - 20
  n_envs: 1
  n_timesteps: 300000
  policy: MlpPolicy
  learning_rate: 1.9891955772816102e-05
  train_freq: 5
  exploration_final_eps: 0.11514140045851178
  exploration_fraction: 0.12335204588607705
  target_update_interval: 127
  gamma: 0.982287802315087
  batch_size: 2048
  gradient_steps: 2
  policy_kwargs: dict(net_arch=[64, 64], features_extractor_class=__import__('sb3_mac').PlaceCellExtractor, features_extractor_kwargs=dict(grid=(20,
    20), mode='population'))
NavigationGrid-v0:
  env_kwargs:
    grid:
    - 21
    - 21
  n_envs: 1
  n_timesteps: 300000
  policy: MlpPolicy
  learning_rate: 0.0004125602456494856
  train_freq: 6
  exploration_final_eps: 0.05033109088035148
  exploration_fraction: 0.010691834390855285
  target_update_interval: 1
  gamma: 0.977590166199171
  batch_size: 512
  gradient_steps: 6
  policy_kwargs: dict(net_arch=[400, 300], features_extractor_class=__import__('sb3_mac').PlaceCellExtractor, features_extractor_kwargs=dict(grid=(21,
    21), mode='population'))
