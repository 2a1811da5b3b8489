"""Checking a trained unit for its role in the MAC, and finding its grid size.

A unit is any object with SB3's ``predict`` (FosterAC, PPO, DQN, ...) trained on a grid env:
a ``Box(0, 1, (2,))`` observation and a ``Discrete(4)`` action space.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from mac_envs import check_grid
from mac_envs.contract import ENV_IDS as _ENV_IDS
from mac_envs.contract import N_ACTIONS, ROLES


class UnitMismatch(ValueError):
    """A unit (a model, or a unit file) that is not the unit asked for: another role, another grid, other weights."""


def _grid_text(grid: Sequence[int]) -> str:
    return "x".join(str(int(v)) for v in grid)


def check_unit(unit: Any, role: str) -> None:
    """Raise a ValueError naming the role and the space if ``unit`` cannot play ``role``.

    A unit that records its role (``unit.mac_role``, set by
    :func:`sb3_mac.experiments.unit_training.train_unit`) must record this one: a :class:`UnitMismatch` for a
    camera unit given as the navigation unit (their spaces are the same, so nothing else tells them apart).
    """
    if role not in ROLES:
        raise ValueError(f"role must be one of {ROLES}, got {role!r}")
    env_id = _ENV_IDS[role]
    if not callable(getattr(unit, "predict", None)):
        raise ValueError(f"the {role} unit must have SB3's predict(observation, deterministic=True), got {unit!r}")
    recorded_role = getattr(unit, "mac_role", None)
    if recorded_role is not None and recorded_role != role:
        place = "first" if role == ROLES[0] else "second"
        raise UnitMismatch(
            f"the {role} unit (the {place} argument) is a {recorded_role} unit (its mac_role is {recorded_role!r}); "
            f"pass the units in the order (camera, navigation)"
        )
    obs_space = getattr(unit, "observation_space", None)
    if obs_space is not None and not (
        isinstance(obs_space, spaces.Box)
        and obs_space.shape == (2,)
        and np.all(obs_space.low == 0.0)
        and np.all(obs_space.high == 1.0)
    ):
        raise ValueError(
            f"the {role} unit's observation space is {obs_space}; expected {env_id}'s Box(0.0, 1.0, (2,), float32)"
        )
    action_space = getattr(unit, "action_space", None)
    if action_space is not None and not (
        isinstance(action_space, spaces.Discrete) and int(action_space.n) == N_ACTIONS
    ):
        raise ValueError(f"the {role} unit's action space is {action_space}; expected {env_id}'s Discrete(4)")


def recorded_grids(unit: Any) -> list[tuple[str, tuple[int, int]]]:
    """Every record a unit keeps of the grid it was trained on, as ``(where, grid)``.

    ``mac_grid`` (set by :func:`sb3_mac.experiments.unit_training.train_unit`); FosterAC's ``env_grid`` (the grid
    of the env it was built for, saved with it), or, for a model without that attribute, its
    ``policy_kwargs["grid"]`` (FosterAC's place cells; a coarse place-cell grid differs from the env's, so
    ``env_grid`` is read first); and the grid of the env a model holds (``get_env()``).
    """
    found: list[tuple[str, tuple[int, int]]] = []

    def policy_grid():
        if hasattr(unit, "env_grid"):
            return unit.env_grid
        return (getattr(unit, "policy_kwargs", None) or {}).get("grid")

    for where, source in (
        ("mac_grid", lambda: getattr(unit, "mac_grid", None)),
        ("env_grid" if hasattr(unit, "env_grid") else 'policy_kwargs["grid"]', policy_grid),
        ("its env's grid", lambda: unit.get_env().get_attr("grid")[0] if unit.get_env() is not None else None),
    ):
        try:
            value = source()
        except (AttributeError, TypeError, IndexError):
            value = None
        if value is not None:
            found.append((where, check_grid(tuple(value))))
    return found


def unit_grid(unit: Any, role: str, grid: Any = None) -> tuple[int, int]:
    """The grid a unit was trained on: its own record of it (:func:`recorded_grids`), or ``grid`` for a unit
    that keeps none (a loaded PPO, say).

    :raises UnitMismatch: if the unit's records disagree with each other, or ``grid`` disagrees with them
        (naming both).
    :raises ValueError: if the unit keeps no record and no ``grid`` is given.
    """
    records = recorded_grids(unit)
    if len({g for _, g in records}) > 1:
        listed = " and ".join(f"{_grid_text(g)} ({where})" for where, g in records)
        raise UnitMismatch(f"the {role} unit records two grids: {listed}; it is not one unit for one grid")
    if grid is not None:
        grid = check_grid(grid)
        if records and records[0][1] != grid:
            where, own = records[0]
            raise UnitMismatch(
                f"{role}_grid={grid} disagrees with the {role} unit's own grid: it records {_grid_text(own)} "
                f"({where}); drop {role}_grid= or pass the unit trained on {_grid_text(grid)}"
            )
        return grid
    if records:
        return records[0][1]
    raise ValueError(
        f"cannot tell the {role} unit's grid size from {type(unit).__name__}; "
        f"pass {role}_grid=(nx, ny) to MACController"
    )


def act(unit: Any, observation: np.ndarray, deterministic: bool = True) -> int:
    """The unit's action for one observation, as a Python int: greedy, or drawn from the unit's own
    stochastic policy (``deterministic=False``; for FosterAC the roulette wheel of the paper's Eq. 6)."""
    action, _ = unit.predict(observation, deterministic=deterministic)
    return int(np.asarray(action).reshape(-1)[0])


def seed_draws(seed: int, units: Sequence[Any] = ()) -> None:
    """Seed the generators a unit's drawn actions use: torch's (FosterAC's roulette wheel, PPO's and A2C's
    distributions), numpy's legacy global one (SB3's DQN draws its epsilon from it) and each unit's action
    space (DQN's random actions are ``action_space.sample()``), so that a run's draws depend on its seed only,
    not on the runs before it in the process.

    :param seed: the seed, an integer >= 0.
    :param units: the units whose action spaces to seed.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    import torch as th

    th.manual_seed(int(seed))
    np.random.seed(int(seed))  # noqa: NPY002 (SB3's DQN reads the legacy global generator)
    for unit in units:
        space = getattr(unit, "action_space", None)
        if callable(getattr(space, "seed", None)):
            space.seed(int(seed))


def unit_hash(unit: Any, role: str, grid: Any) -> str:
    """The unit's identity: the first 12 hex digits of a SHA-256 of its role, its grid and its weights.

    The weights are the policy's ``state_dict`` (every tensor's name, dtype, shape and bytes, in name order), so
    the same training seed gives the same hash, whatever the saved file's timestamps; a unit trained for another
    role or grid, or with other weights, gets another.

    :param unit: an SB3 model (anything with ``policy.state_dict()``).
    :param role: ``"camera"`` or ``"navigation"``.
    :param grid: the grid it was trained on, ``(nx, ny)``.
    :raises ValueError: for an unknown role, a bad grid, or a unit without a policy's ``state_dict``.
    """
    if role not in ROLES:
        raise ValueError(f"role must be one of {ROLES}, got {role!r}")
    nx, ny = check_grid(grid)
    state_dict = getattr(getattr(unit, "policy", None), "state_dict", None)
    if not callable(state_dict):
        raise ValueError(f"cannot hash the {role} unit {type(unit).__name__}: it has no policy.state_dict()")
    digest = hashlib.sha256(f"{role}\n{nx}x{ny}\n".encode())
    for name, tensor in sorted(state_dict().items()):
        array = tensor.detach().cpu().contiguous().numpy()
        digest.update(f"{name} {array.dtype} {array.shape}\n".encode())
        digest.update(array.tobytes())
    return digest.hexdigest()[:12]


def file_hash(path: str | Path) -> str:
    """The first 12 hex digits of a file's SHA-256 (to show the same unit file drives every robot)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:12]
