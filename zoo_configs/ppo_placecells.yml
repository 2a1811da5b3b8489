# RL Baselines3 Zoo hyperparameters for ppo_placecells (--algo ppo) on the paper's grids.
# Written by `python scripts/tune.py --write-configs` from the Optuna studies in zoo_configs/optuna/tuning.db
# (docs/tuning_results.md); the objective is steps-to-solve, see scripts/tune.py.
# n_envs and n_timesteps are not tuned; n_timesteps is the comparison's budget.
# CameraGrid-v0: trial 9 of study ppo_placecells-CameraGrid-v0-20x20-steps-to-solve (20 finished trials, 11 complete), score 16,000: solved in 16,000 env steps.
# NavigationGrid-v0: trial 12 of study ppo_placecells-NavigationGrid-v0-21x21-steps-to-solve (20 finished trials, 9 complete), score 40,000: solved in 40,000 env steps.
# The place-cell extractor's grid follows the env: scripts/compare.py sets it for every size.

CameraGrid-v0:
  env_kwargs:
    grid:
    - 20
    - 20
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=dict(pi=[64], vf=[64]), activation_fn=th.nn.ReLU, features_extractor_class=__import__('sb3_mac').PlaceCellExtractor,
    features_extractor_kwargs=dict(grid=(20, 20), mode='population'))
  learning_rate: 8.471394301787505e-05
  ent_coef: 3.843249149516368e-07
  clip_range: 0.1
  n_epochs: 10
  max_grad_norm: 1.6806148704967265
  gamma: 0.995450511190649
  gae_lambda: 0.9811768073534439
  batch_size: 32
  n_steps: 32
NavigationGrid-v0:
  env_kwargs:
    grid:
    - 21
    - 21
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=th.nn.ReLU, features_extractor_class=__import__('sb3_mac').PlaceCellExtractor,
    features_extractor_kwargs=dict(grid=(21, 21), mode='population'))
  learning_rate: 0.001039007175168014
  ent_coef: 0.06276728422988369
  clip_range: 0.4
  n_epochs: 5
  max_grad_norm: 1.143636973289365
  gamma: 0.9963285154160442
  gae_lambda: 0.9833898734980533
  batch_size: 64
  n_steps: 64
