"""Is numba worth it for the tabular learners? Time each one's ``learn()`` with the compiled update functions of
``sb3_mac.tabular.updates`` and with the very same functions as plain Python (their ``.py_func``, what runs where
numba does not import), on one env, and print the ratio.

    python scripts/tabular_speed.py                      # CameraGrid-v0 20x20, 20,000 env steps per learner
    python scripts/tabular_speed.py --grid 64x48 --steps 50000

Each learner is timed after a warm-up ``learn()`` (numba's compilation, or its on-disk cache, is not counted).
"""

from __future__ import annotations

import argparse
import time
import warnings

import mac_envs  # noqa: F401 (registers the grid envs)
from mac_envs import make_grid_vec_env
from sb3_mac.tabular import ALGOS, updates

LEARNERS = (("q_learning", {}), ("q_lambda", {}), ("dyna_q", {"planning_steps": 10}),
            ("dyna_q", {"planning_steps": 100}), ("rmax", {}))  # fmt: skip


def seconds_per_step(algo: str, kwargs: dict, env_id: str, grid: tuple[int, int], steps: int) -> float:
    """Wall-clock seconds per env step of one seeded ``learn(steps)`` after a short warm-up."""
    env = make_grid_vec_env(env_id, n_envs=1, seed=0, env_kwargs={"grid": grid})
    model = ALGOS[algo]("TabularPolicy", env, seed=0, **kwargs)
    model.learn(200)
    model = ALGOS[algo]("TabularPolicy", env, seed=0, **kwargs)
    started = time.perf_counter()
    model.learn(steps)
    return (time.perf_counter() - started) / steps


def compiled_functions() -> dict[str, object]:
    """The compiled functions of ``sb3_mac.tabular.updates``, by name (empty without numba)."""
    return {name: value for name, value in vars(updates).items() if hasattr(value, "py_func")}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="CameraGrid-v0")
    parser.add_argument("--grid", default="20x20")
    parser.add_argument("--steps", type=int, default=20_000)
    args = parser.parse_args()
    grid = tuple(int(v) for v in args.grid.lower().split("x"))
    warnings.filterwarnings("ignore")
    compiled = compiled_functions()
    if not compiled:
        raise SystemExit("numba is not installed: there is nothing compiled to compare with")
    print(f"{args.env} {grid[0]}x{grid[1]}, {args.steps:,} env steps per learner, 1 env")
    print(f"{'learner':<16} {'compiled us/step':>17} {'plain us/step':>14} {'ratio':>7}")
    for algo, kwargs in LEARNERS:
        name = algo + "".join(f" n={v}" for v in kwargs.values())
        fast = seconds_per_step(algo, kwargs, args.env, grid, args.steps)
        for key, function in compiled.items():
            setattr(updates, key, function.py_func)
        try:
            slow = seconds_per_step(algo, kwargs, args.env, grid, args.steps)
        finally:
            for key, function in compiled.items():
                setattr(updates, key, function)
        print(f"{name:<16} {fast * 1e6:>17.1f} {slow * 1e6:>14.1f} {slow / fast:>6.1f}x", flush=True)


if __name__ == "__main__":
    main()
