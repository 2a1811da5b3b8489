# RL Baselines3 Zoo hyperparameters for FosterAC (sb3_mac.foster_ac.FosterAC), zoo name `foster_ac`.
#
#   python -m sb3_mac.train --algo foster_ac --env CameraGrid-v0
#
# sb3_mac.train uses this file by default for CameraGrid-v0 and NavigationGrid-v0 (when
# no -conf is given). Keys are the zoo's (n_envs, n_timesteps, policy, env_kwargs, ...)
# plus FosterAC's constructor arguments. The learning hyperparameters are deliberately
# not pinned here, so they follow FosterAC's constructor defaults (at the time of writing
# learning_rate 0.5, critic_learning_rate 0.5, gamma 0.9, beta 2.0, lost_penalty 0.1,
# place cells in "winner" mode with sigma = the node spacing), and the place-cell grid
# follows the env's grid. Override any of them with
# -params key:value, e.g. -params gamma:0.7 "policy_kwargs:dict(mode='population')".
#
# n_timesteps: with FosterAC's defaults, `python -m sb3_mac.train --algo foster_ac --env
# CameraGrid-v0` (20x20, random seed) took 19-21 s on 2 shared cores and its saved model
# had exhaustive error 0.0 (3 of 3 runs); NavigationGrid-v0 (21x21): 18-22 s, error 0.0
# (2 of 2). See docs/tuning.md. Re-measure if FosterAC's defaults change.

CameraGrid-v0:
  env_kwargs:
    grid: [20, 20]
  n_envs: 1
  n_timesteps: !!float 1e5
  policy: 'PlaceCellPolicy'

NavigationGrid-v0:
  env_kwargs:
    grid: [21, 21]
  n_envs: 1
  n_timesteps: !!float 1.5e5
  policy: 'PlaceCellPolicy'
