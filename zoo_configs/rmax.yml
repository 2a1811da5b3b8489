# RL Baselines3 Zoo hyperparameters for the R-max-style learner (zoo name rmax, sb3_mac.tabular.RMax).
#
# The class defaults, written out: known_threshold m = 1 (our envs are deterministic: one try gives a
# state-action's outcome exactly), r_max = 1 (the goal reward), so an unknown state-action is worth
# r_max / (1 - gamma) = 20 at gamma = 0.95; value iteration after every step at which a state-action becomes known,
# to a tolerance of 1e-6. A 3-seed check (seeds 0-2, one exhaustive check per 1,000 env steps): CameraGrid 20x20
# solved at 2k, 2k, 2k env steps, NavigationGrid 21x21 at 5k, 5k, 4k (gamma 0.99 the same).
# n_envs is 1; n_timesteps is the comparison's budget.

CameraGrid-v0:
  env_kwargs:
    grid: [20, 20]
  n_envs: 1
  n_timesteps: 300000
  policy: 'TabularPolicy'
  gamma: 0.95
  known_threshold: 1
  r_max: 1.0
  vi_tolerance: !!float 1e-6

NavigationGrid-v0:
  env_kwargs:
    grid: [21, 21]
  n_envs: 1
  n_timesteps: 300000
  policy: 'TabularPolicy'
  gamma: 0.95
  known_threshold: 1
  r_max: 1.0
  vi_tolerance: !!float 1e-6
