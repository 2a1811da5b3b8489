# RL Baselines3 Zoo hyperparameters for one-step Q-learning (zoo name q_learning, sb3_mac.tabular.QLearning).
#
# Set by hand (not an Optuna result), from a 3-seed check (seeds 0-2, one exhaustive check per 1,000 env steps):
# - learning_rate 1.0: our grid envs are deterministic, so Q(s, a) may take its target whole. Steps to solve,
#   CameraGrid 20x20: alpha 1.0 and epsilon 0: 42k, 76k, 41k; alpha 1.0, epsilon 0.1: 88k, 78k, 58k; alpha 0.5,
#   epsilon 0.1 (the class defaults): 108k, 89k, 108k. NavigationGrid 21x21: alpha 1.0, epsilon 0: 130k, 113k,
#   161k; alpha 1.0, epsilon 0.1: 193k, 123k, 123k; alpha 0.5, epsilon 0.1: 2 of 3 unsolved at 200k.
# - exploration_final_eps 0: the optimistic table (initial_q 1, the largest return of an episode) explores alone.
# - gamma 0.95 (with alpha 1 the greedy policy does not depend on gamma: the values are powers of gamma).
# n_envs is 1; n_timesteps is the comparison's budget.

CameraGrid-v0:
  env_kwargs:
    grid: [20, 20]
  n_envs: 1
  n_timesteps: 300000
  policy: 'TabularPolicy'
  learning_rate: 1.0
  gamma: 0.95
  initial_q: 1.0
  exploration_final_eps: 0.0

NavigationGrid-v0:
  env_kwargs:
    grid: [21, 21]
  n_envs: 1
  n_timesteps: 300000
  policy: 'TabularPolicy'
  learning_rate: 1.0
  gamma: 0.95
  initial_q: 1.0
  exploration_final_eps: 0.0
