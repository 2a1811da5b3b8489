# RL Baselines3 Zoo hyperparameters for a2c (--algo a2c) on the paper's grids.
# Written by `python scripts/tune.py --write-configs` from the Optuna studies in zoo_configs/optuna/tuning.db
# (docs/tuning_results.md); the objective is steps-to-solve, see scripts/tune.py.
# n_envs and n_timesteps are not tuned; n_timesteps is the comparison's budget.
# CameraGrid-v0: trial 16 of study a2c-CameraGrid-v0-20x20-steps-to-solve-widened (20 finished trials, 11 complete), score 45,000: solved in 45,000 env steps.
# NavigationGrid-v0: trial 3 of study a2c-NavigationGrid-v0-21x21-steps-to-solve-widened (20 finished trials, 13 complete), score 198,987: no trial solved within 100,000 env steps; this one came closest (final error 97.732).

CameraGrid-v0:
  env_kwargs:
    grid:
    - 20
    - 20
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=th.nn.Tanh)
  n_steps: 16
  learning_rate: 0.0017970353003324163
  max_grad_norm: 1.3322919102208441
  ent_coef: 0.0002590855460006394
  gamma: 0.991683732838352
  gae_lambda: 0.9489686478989438
NavigationGrid-v0:
  env_kwargs:
    grid:
    - 21
    - 21
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=th.nn.ReLU)
  n_steps: 256
  learning_rate: 7.88664958497452e-05
  max_grad_norm: 0.4106617437765589
  ent_coef: 0.00011615470290071692
  gamma: 0.9909173614359881
  gae_lambda: 0.9935918585907358
