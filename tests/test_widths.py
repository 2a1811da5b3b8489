"""The place-cell widths study: the shipped FosterAC config with wider cells and nothing else changed."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest
import yaml

from sb3_mac.experiments.scaling import scaling_specs
from sb3_mac.experiments.widths import WIDER_CELLS, WIDTHS_ROW, cell_kwargs, widths_specs

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("env_id", sorted(WIDER_CELLS))
def test_a_width_row_is_the_shipped_row_with_only_sigma_changed(env_id):
    shipped_kwargs = yaml.safe_load((ROOT / "zoo_configs" / "foster_ac.yml").read_text())[env_id]["policy_kwargs"]
    shipped_sigma = ast.literal_eval(re.fullmatch(r"dict\(mode='population', sigma=(.+)\)", shipped_kwargs)[1])
    assert cell_kwargs(shipped_sigma) == shipped_kwargs  # the same text: only sigma differs from the shipped row
    assert shipped_sigma not in WIDER_CELLS[env_id]

    grids = [(33, 25), (5, 5)]
    specs = widths_specs({env_id: grids}, range(2), 10_000, ROOT)
    shipped = {(s.grid, s.seed): s for s in scaling_specs([WIDTHS_ROW], {env_id: grids}, range(2), 10_000, ROOT)}
    assert len(specs) == len(WIDER_CELLS[env_id]) * len(shipped)
    for spec in specs:
        base = shipped[spec.grid, spec.seed]
        changed = {
            k
            for k in dict(spec.hyperparams).keys() | dict(base.hyperparams).keys()
            if dict(spec.hyperparams).get(k) != dict(base.hyperparams).get(k)
        }
        assert changed == {"policy_kwargs"}
        assert (spec.env_id, spec.n_timesteps, spec.n_envs, spec.config) == (
            base.env_id,
            base.n_timesteps,
            base.n_envs,
            base.config,
        )
        assert spec.label.startswith(f"{WIDTHS_ROW}+policy_kwargs=dict(mode='population', sigma=")
    sigmas = sorted({dict(s.hyperparams)["policy_kwargs"] for s in specs})
    assert sigmas == sorted(cell_kwargs(sigma) for sigma in WIDER_CELLS[env_id])
    assert [s.grid for s in specs[:2]] == [(33, 25), (33, 25)]  # largest first within a width


def test_an_env_without_widths_is_refused_by_name():
    with pytest.raises(ValueError, match="'CartPole-v1'"):
        widths_specs({"CartPole-v1": [(5, 5)]}, range(1), 1_000, ROOT)
