# RL Baselines3 Zoo hyperparameters for dqn (--algo dqn) on the paper's grids.
# Written by `python scripts/tune.py --write-configs` from the Optuna studies in zoo_configs/optuna/tuning.db
# (docs/tuning_results.md); the objective is steps-to-solve, see scripts/tune.py.
# n_envs and n_timesteps are not tuned; n_timesteps is the comparison's budget.
# CameraGrid-v0: trial 7 of study dqn-CameraGrid-v0-20x20-steps-to-solve (20 finished trials, 14 complete), score 5,000: solved in 5,000 env steps.
# NavigationGrid-v0: trial 15 of study dqn-NavigationGrid-v0-21x21-steps-to-solve (21 finished trials, 18 complete), score 7,000: solved in 7,000 env steps.

CameraGrid-v0:
  env_kwargs:
    grid:
    - 20
    - 20
  n_envs: 1
  n_timesteps: 300000
  policy: MlpPolicy
  learning_rate: 0.00023424494562163006
  train_freq: 2
  exploration_final_eps: 0.12143527346469168
  exploration_fraction: 0.08356904322460304
  target_update_interval: 66
  gamma: 0.9947699790181028
  batch_size: 2048
  gradient_steps: 1
  policy_kwargs: dict(net_arch=[64, 64])
NavigationGrid-v0:
  env_kwargs:
    grid:
    - 21
    - 21
  n_envs: 1
  n_timesteps: 300000
  policy: MlpPolicy
  learning_rate: 0.00036377128992886974
  train_freq: 6
  exploration_final_eps: 0.09840105461394592
  exploration_fraction: 0.016122986565198942
  target_update_interval: 60
  gamma: 0.9759292239993986
  batch_size: 1024
  gradient_steps: 3
  policy_kwargs: dict(net_arch=[400, 300])
