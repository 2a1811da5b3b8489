# RL Baselines3 Zoo hyperparameters for Watkins's Q(lambda) (zoo name q_lambda, sb3_mac.tabular.QLambda).
#
# Set by hand (not an Optuna result), from a 3-seed check (seeds 0-2, one exhaustive check per 1,000 env steps):
# - NavigationGrid 21x21, epsilon 0.1: alpha 1.0, lambda 0.9: 41k, 36k, 35k steps to solve; alpha 1.0, lambda 0.5:
#   78k, 89k, 68k; alpha 0.5, lambda 0.9: 76k, 78k, 78k; alpha 0.5, lambda 0.5: 129k, 120k, 144k.
# - CameraGrid 20x20, lambda 0.9: alpha 1.0, epsilon 0.1: unsolved at 150k, 106k, 86k; alpha 0.5,
#   epsilon 0.1: 83k, unsolved at 150k, 84k; with epsilon 0 (no exploratory action, so no cut) none solved by 150k.
# - exploration_final_eps 0.1 (the cuts need exploratory actions); replacing traces; initial_q 1 (optimistic).
# n_envs is 1; n_timesteps is the comparison's budget.

CameraGrid-v0:
  env_kwargs:
    grid: [20, 20]
  n_envs: 1
  n_timesteps: 300000
  policy: 'TabularPolicy'
  learning_rate: 1.0
  gamma: 0.95
  trace_decay: 0.9
  replacing_traces: true
  initial_q: 1.0
  exploration_final_eps: 0.1

NavigationGrid-v0:
  env_kwargs:
    grid: [21, 21]
  n_envs: 1
  n_timesteps: 300000
  policy: 'TabularPolicy'
  learning_rate: 1.0
  gamma: 0.95
  trace_decay: 0.9
  replacing_traces: true
  initial_q: 1.0
  exploration_final_eps: 0.1
