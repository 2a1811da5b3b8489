# RL Baselines3 Zoo hyperparameters for foster_ac_winner (--algo foster_ac) on the paper's grids.
# Written by `python scripts/tune.py --write-configs` from the Optuna studies in zoo_configs/optuna/tuning.db
# (docs/tuning_results.md); the objective is steps-to-solve, see scripts/tune.py.
# n_envs and n_timesteps are not tuned; n_timesteps is the comparison's budget.
# CameraGrid-v0: trial 7 of study foster_ac_winner-CameraGrid-v0-20x20-steps-to-solve (20 finished trials, 14 complete), score 10,000: solved in 10,000 env steps.
# NavigationGrid-v0: trial 5 of study foster_ac_winner-NavigationGrid-v0-21x21-steps-to-solve (20 finished trials, 10 complete), score 30,000: solved in 30,000 env steps.

CameraGrid-v0:
  env_kwargs:
    grid:
    - 20
    - 20
  n_envs: 1
  n_timesteps: 300000
  policy: PlaceCellPolicy
  learning_rate: 0.021808677237022532
  critic_learning_rate: 0.28216015664080635
  gamma: 0.513617757236276
  beta: 1.0506972220434638
  trace_decay: 0.4317914034471141
  policy_kwargs: dict(mode='winner')
NavigationGrid-v0:
  env_kwargs:
    grid:
    - 21
    - 21
  n_envs: 1
  n_timesteps: 300000
  policy: PlaceCellPolicy
  learning_rate: 0.7610675708222022
  critic_learning_rate: 0.020140626773618418
  gamma: 0.750291046072858
  beta: 3.937876396391613
  trace_decay: 0.8918377087667041
  policy_kwargs: dict(mode='winner')
