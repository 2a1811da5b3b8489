"""How much of FosterAC's scaling is the width of its place cells? The shipped config with wider cells.

The runs are the scaling section's ``foster_ac_population:shipped`` row (``zoo_configs/foster_ac.yml``,
only the grid changed) with the place cells' ``sigma`` (Eq. 1's width, in node spacings) set wider over it
(:data:`WIDER_CELLS`), on every scaling grid, under the comparison's budget and solve rule; each width is a
row of its own. Their readings are the scaling section's (:mod:`sb3_mac.experiments.scaling`): the IQM per
size, the fitted exponents, and each width's exponent against the baselines', pair by pair.

This study was chosen after the scaling runs were seen: the shipped widths were set by hand to solve
64x48, and FosterAC's steps-to-solve grew faster with the grid than tuned DQN's. So it is a sensitivity
study, not a row of the comparison: it measures how much of that exponent is the width of the cells, and
its verdicts do not count for the exponent target. Wider cells generalise over more of the grid, so what
is learned near the goal reaches further starts in one update; on a small grid, cells that wide blur the
policy's borders, so a width that flattens the curve may cost steps on the small grids.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

from sb3_mac.experiments.runner import RunSpec
from sb3_mac.experiments.scaling import scaling_specs

#: The row the widths are set over: the shipped config, FosterAC's large-grid settings.
WIDTHS_ROW = "foster_ac_population:shipped"
#: Per env, the place-cell widths set over the shipped row's (sigma in node spacings; (pan, tilt) where two):
#: twice and four times the shipped camera width (1.6); on navigation, whose best action depends on the pan
#: alone, the pan width stays the shipped 0.4 and the tilt width (shipped 4.0) doubles and doubles again.
WIDER_CELLS: dict[str, tuple[float | tuple[float, float], ...]] = {
    "CameraGrid-v0": (3.2, 6.4),
    "NavigationGrid-v0": ((0.4, 8.0), (0.4, 16.0)),
}


def cell_kwargs(sigma: float | tuple[float, float]) -> str:
    """The shipped config's ``policy_kwargs`` (population mode) with the place cells' width ``sigma``."""
    return f"dict(mode='population', sigma={sigma!r})"


def widths_specs(
    grids: Mapping[str, Iterable[Sequence[int]]], seeds: Iterable[int], n_timesteps: int, root: Path
) -> list[RunSpec]:
    """The runs of every width of :data:`WIDER_CELLS` for each env of ``grids``, per grid and seed
    (:func:`~sb3_mac.experiments.scaling.scaling_specs`), largest grids first within a width.

    :param grids: env id -> its grids ``(nx, ny)``; an env with no widths in :data:`WIDER_CELLS` is refused.
    :param seeds: the seeds.
    :param n_timesteps: the env-step budget of every run.
    :param root: the repository (its ``zoo_configs/foster_ac.yml`` is the shipped config).
    :raises ValueError: for an env that has no widths to set.
    """
    seeds = list(seeds)
    specs = []
    for env_id, env_grids in grids.items():
        if env_id not in WIDER_CELLS:
            raise ValueError(f"the widths study has widths for {sorted(WIDER_CELLS)}, got env {env_id!r}")
        env_grids = [tuple(g) for g in env_grids]
        for sigma in WIDER_CELLS[env_id]:
            specs += scaling_specs(
                [WIDTHS_ROW], {env_id: env_grids}, seeds, n_timesteps, root, {"policy_kwargs": cell_kwargs(sigma)}
            )
    return specs
