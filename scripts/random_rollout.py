"""Run one random-policy episode of each of the paper's simulators and print it.

python scripts/random_rollout.py [--seed 0]
"""

from __future__ import annotations

import argparse

import gymnasium as gym

import mac_envs  # noqa: F401  (registers the envs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    for env_id, grid in (("CameraGrid-v0", (9, 7)), ("NavigationGrid-v0", (9, 7))):
        env = gym.make(env_id, grid=grid, render_mode="ansi")
        env.action_space.seed(args.seed)
        _, info = env.reset(seed=args.seed)
        start, steps, lost, done, reward = info["node"], 0, 0, False, 0.0
        while not done:
            _, reward, terminated, truncated, info = env.step(env.action_space.sample())
            steps, lost, done = steps + 1, lost + info["landmark_lost"], terminated or truncated
        print(
            f"{env_id} {grid}: start {start} -> {info['node']} after {steps} steps, "
            f"{'reached the goal' if terminated else 'truncated'}, {lost} actions not executed, reward {reward}"
        )
        print(env.render())


if __name__ == "__main__":
    main()
