# RL Baselines3 Zoo hyperparameters for FosterAC (zoo name foster_ac).
#
# Set by hand for every grid size (not an Optuna result): the config `python -m sb3_mac.train --algo foster_ac`
# trains with. The Optuna winners of scripts/tune.py, tuned on CameraGrid 20x20 and NavigationGrid 21x21 only,
# are zoo_configs/foster_ac_population.yml and zoo_configs/foster_ac_winner.yml (the comparison's tuned rows):
# they solve those grids in fewer steps, but nothing in their tuning made them hold on other sizes: the
# camera winner (cells a third of a spacing wide in tilt) left half of the 64x48 starts short of the goal,
# with no progress from 20,000 to 50,000 steps, where this file solves 64x48 (scripts/scaling_check.py).
# Only the grid differs between runs of one unit; the two units differ where their tasks do:
# - population place cells (Foster et al.'s graded cells), sigma in node spacings, so it means the same
#   on every grid (the earlier tuned camera sigma, 0.0818 in observation units on 20x20, is 1.55 spacings);
# - normalised LMS (population mode's update, see FosterAC): each update moves C(p) by
#   critic_learning_rate * delta and a_j(p) by learning_rate * delta, so rates of 0.5 are stable on any grid;
# - camera: sigma = 1.6 spacings on both axes and gamma = 0.95, so that gamma^d stays usable across the
#   largest grids (its longest path is about (nx + ny) / 2 moves: 0.95^56 = 0.06 on 64x48; the paper's
#   0.7^50 = 2e-8 leaves the actor almost nothing to learn far from the goal);
# - navigation: sigma = (0.4, 4.0) spacings (pan, tilt) and gamma = 0.98. Table 2 changes the tilt only
#   when the landmark is straight ahead, so every path runs down the one centre pan column, and the best
#   action depends on the pan alone (left of the centre: pan right; at it: forward; right of it: pan left),
#   not on the tilt. Cells 1.6 spacings wide in pan (a neighbour fires at 0.82) cannot tell the centre
#   column from its neighbours: on 64x48 the greedy policy went forward (away from the centre) in the
#   columns beside it and looped there from most starts, no better after 75k steps than after 5k.
#   Narrow in pan, the cells resolve the centre column; wide in tilt, what is learned near the goal
#   carries up the column.
#   The longest path is about nx / 2 + ny moves (79 on 64x48): 0.98^79 = 0.2, where 0.95^79 = 0.02 leaves
#   the far rows too little to learn from;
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
  gamma: 0.98
  policy_kwargs: "dict(mode='population', sigma=(0.4, 4.0))"
