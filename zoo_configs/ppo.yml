# RL Baselines3 Zoo hyperparameters for ppo (--algo ppo) on the paper's grids.
# Written by `python scripts/tune.py --write-configs` from the Optuna studies in zoo_configs/optuna/tuning.db
# (docs/tuning_results.md); the objective is steps-to-solve, see scripts/tune.py.
# n_envs and n_timesteps are not tuned; n_timesteps is the comparison's budget.
# CameraGrid-v0: trial 0 of study ppo-CameraGrid-v0-20x20-steps-to-solve (10 finished trials, 8 complete), score 30,000.
# NavigationGrid-v0: study ppo-NavigationGrid-v0-21x21-steps-to-solve has 8 finished trials; the entry is the earlier one, not from this study.

CameraGrid-v0:
  env_kwargs:
    grid:
    - 20
    - 20
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=th.nn.Tanh)
  learning_rate: 0.0013937976009277349
  ent_coef: 1.2855394251910628e-05
  clip_range: 0.1
  n_epochs: 20
  max_grad_norm: 0.6623533721103454
  gamma: 0.9986409115118658
  gae_lambda: 0.9948864347494412
  batch_size: 256
  n_steps: 128
NavigationGrid-v0:
  env_kwargs:
    grid:
    - 21
    - 21
  n_envs: 8
  n_timesteps: 300000.0
  policy: MlpPolicy
  n_steps: 128
  batch_size: 256
  gae_lambda: 0.95
  gamma: 0.99
  n_epochs: 10
  ent_coef: 0.01
  learning_rate: 0.0003
