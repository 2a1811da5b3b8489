# RL Baselines3 Zoo hyperparameters for FosterAC (zoo name foster_ac).
#
# Hand-chosen, well-posed values (not an Optuna result; scripts/tune.py may re-tune them, keeping these
# keys), the same for both units so that only the grid differs between runs:
# - population place cells (Foster et al.'s graded cells) with sigma = 1.6 node spacings: sigma is in
#   spacings, so it means the same on every grid (the earlier tuned sigma, 0.0818 in observation units
#   on 20x20, is 1.55 spacings);
# - normalised LMS (population mode's update, see FosterAC): each update moves C(p) by
#   critic_learning_rate * delta and a_j(p) by learning_rate * delta, so rates of 0.5 are stable on any grid;
# - gamma = 0.95, so that gamma^d stays usable across the largest grids (0.95^100 = 0.006; the paper's
#   0.7^50 = 2e-8 leaves the actor almost nothing to learn far from the goal on 64x48);
# - beta and lost_penalty are the paper's (the class defaults), as is trace_decay = 0.
# Only `--env-kwargs "grid:(nx,ny)"` needs to change for another grid: scripts/scaling_check.py runs
# this file on grids from 3x3 to 64x48 for both envs.
# n_envs and n_timesteps are not tuned: 1 env; the budget of `python -m sb3_mac.train --algo foster_ac
# --env <env>` on the default grid.

CameraGrid-v0:
  env_kwargs:
    grid: [20, 20]
  n_envs: 1
  n_timesteps: !!float 1e5
  policy: 'PlaceCellPolicy'
  learning_rate: 0.5
  critic_learning_rate: 0.5
  gamma: 0.95
  policy_kwargs: "dict(mode='population', sigma=1.6)"

NavigationGrid-v0:
  env_kwargs:
    grid: [21, 21]
  n_envs: 1
  n_timesteps: !!float 1.5e5
  policy: 'PlaceCellPolicy'
  learning_rate: 0.5
  critic_learning_rate: 0.5
  gamma: 0.95
  policy_kwargs: "dict(mode='population', sigma=1.6)"
