# RL Baselines3 Zoo hyperparameters for Tabular Dyna-Q (zoo name dyna_q, sb3_mac.tabular.DynaQ), n = 10.
#
# Set by hand (not an Optuna result), from a 3-seed check (seeds 0-2, one exhaustive check per 1,000 env steps):
# - CameraGrid 20x20, n = 10: alpha 1.0: 8k, 8k, 9k steps to solve (epsilon 0.1; 8k, 8k, 8k with epsilon 0);
#   alpha 0.5: 11k, 12k, 11k. NavigationGrid 21x21, alpha 1.0: n = 10: 14k, 13k, 13k; n = 100: 8k, 7k, 8k.
# - learning_rate 1.0 (deterministic envs), epsilon 0.1, initial_q 1 (optimistic), gamma 0.95.
# - planning_steps 10: the comparison's other Dyna-Q row sets planning_steps 100 over this file.
# n_envs is 1; n_timesteps is the comparison's budget.

CameraGrid-v0:
  env_kwargs:
    grid: [20, 20]
  n_envs: 1
  n_timesteps: 300000
  policy: 'TabularPolicy'
  learning_rate: 1.0
  gamma: 0.95
  planning_steps: 10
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
  planning_steps: 10
  initial_q: 1.0
  exploration_final_eps: 0.1
