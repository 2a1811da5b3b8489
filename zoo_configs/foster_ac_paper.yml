# RL Baselines3 Zoo hyperparameters for FosterAC (--algo foster_ac) with the paper's settings: the learner
# `python -m sb3_mac.drive` and the robot tests train (sb3_mac.experiments.unit_training.mac_unit_training).
#
#   python -m sb3_mac.train --algo foster_ac --env CameraGrid-v0 -conf zoo_configs/foster_ac_paper.yml
#   python -m sb3_mac.train --algo foster_ac --env NavigationGrid-v0 -conf zoo_configs/foster_ac_paper.yml
#
# Only the policy is given, so every other hyperparameter is FosterAC's class default: the paper's winner-take-all
# place cells (policy_kwargs mode='winner'), its rates, beta and gamma 0.7. The zoo's default for --algo foster_ac,
# zoo_configs/foster_ac.yml, is population mode instead (set by hand to hold on every grid size).
# The grids, n_envs and budgets are drive's: the camera unit 20x20, trained until solved with a check every
# 50,000 env steps (seed 0 solves at the first check; the zoo has no stop-when-solved, so this is the budget), and
# the navigation unit 11x11 for navigation_budget((11, 11)) env steps; 8 envs stepped together. With --seed 0 the
# zoo trains the very units drive drives (the same unit hashes; tests/test_readme.py checks it at a short budget).
# drive --controller ours trains its navigation unit with gamma 0.9: add -params gamma:0.9.

CameraGrid-v0:
  env_kwargs:
    grid: [20, 20]
  n_envs: 8
  n_timesteps: 50000
  policy: 'PlaceCellPolicy'

NavigationGrid-v0:
  env_kwargs:
    grid: [11, 11]
  n_envs: 8
  n_timesteps: 130000
  policy: 'PlaceCellPolicy'
