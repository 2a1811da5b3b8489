# RL Baselines3 Zoo hyperparameters for foster_ac_population (--algo foster_ac) on the paper's grids.
# Written by `python scripts/tune.py --write-configs` from the Optuna studies in zoo_configs/optuna/tuning.db
# (docs/tuning_results.md); the objective is steps-to-solve, see scripts/tune.py.
# n_envs and n_timesteps are not tuned; n_timesteps is the comparison's budget.
# CameraGrid-v0: trial 6 of study foster_ac_population-CameraGrid-v0-20x20-steps-to-solve (20 finished trials, 18 complete), score 4,000: solved in 4,000 env steps.
# NavigationGrid-v0: trial 12 of study foster_ac_population-NavigationGrid-v0-21x21-steps-to-solve (20 finished trials, 14 complete), score 4,000: solved in 4,000 env steps.

CameraGrid-v0:
  env_kwargs:
    grid:
    - 20
    - 20
  n_envs: 1
  n_timesteps: 300000
  policy: PlaceCellPolicy
  learning_rate: 0.04846513088369574
  critic_learning_rate: 0.14459555826162857
  gamma: 0.9895426327190137
  beta: 0.6508653815501747
  trace_decay: 0.09627457029404937
  policy_kwargs: dict(mode='population', sigma=(2.256910345747328, 0.3122818890789964))
NavigationGrid-v0:
  env_kwargs:
    grid:
    - 21
    - 21
  n_envs: 1
  n_timesteps: 300000
  policy: PlaceCellPolicy
  learning_rate: 0.06922400539624009
  critic_learning_rate: 0.014085359295340997
  gamma: 0.8910935497390385
  beta: 0.9997205342544175
  trace_decay: 0.6032999098183133
  policy_kwargs: dict(mode='population', sigma=(0.2860327595510809, 1.327720565994707))
