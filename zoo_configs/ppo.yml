# RL Baselines3 Zoo hyperparameters for ppo (--algo ppo) on the paper's grids.
# Written by `python scripts/tune.py --write-configs` from the Optuna studies in zoo_configs/optuna/tuning.db
# (docs/tuning_results.md); the objective is steps-to-solve, see scripts/tune.py.
# n_envs and n_timesteps are not tuned; n_timesteps is the comparison's budget.
# CameraGrid-v0: trial 19 of study ppo-CameraGrid-v0-20x20-steps-to-solve (20 finished trials, 14 complete), score 12,000: solved in 12,000 env steps.
# NavigationGrid-v0: trial 20 of study ppo-NavigationGrid-v0-21x21-steps-to-solve (20 finished trials, 13 complete), score 198,400: no trial solved within 100,000 env steps; this one came closest (final error 61.500).

CameraGrid-v0:
  env_kwargs:
    grid:
    - 20
    - 20
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=th.nn.Tanh)
  learning_rate: 0.001455007688820199
  ent_coef: 2.1010035934850092e-07
  clip_range: 0.1
  n_epochs: 20
  max_grad_norm: 1.353025502912395
  gamma: 0.9919931638794691
  gae_lambda: 0.9989070160799653
  batch_size: 64
  n_steps: 64
NavigationGrid-v0:
  env_kwargs:
    grid:
    - 21
    - 21
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=dict(pi=[64], vf=[64]), activation_fn=th.nn.ReLU)
  learning_rate: 7.160702292784325e-05
  ent_coef: 1.7909677447464137e-05
  clip_range: 0.3
  n_epochs: 10
  max_grad_norm: 0.36637476507175626
  gamma: 0.9993855013954599
  gae_lambda: 0.9579207267704054
  batch_size: 8
  n_steps: 32
