"""The runs of a learner (:class:`~sb3_mac.experiments.learners.Learner`): one :class:`RunSpec` per run, under
the comparison's solve rule, for each of its rows (``defaults``, ``tuned``, ``shipped``).

The learner table (:mod:`~sb3_mac.experiments.learners`) is read by the runner, so it imports nothing of it;
the specs it makes are built here, one layer above both.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

from sb3_mac.evaluation import SolveRule
from sb3_mac.experiments.learners import COMPARISON_RULE, ROWS, Learner, row_rule
from sb3_mac.experiments.runner import RunSpec
from sb3_mac.experiments.spec import rule_fields


def learner_spec(
    learner: Learner,
    env_id: str,
    grid: tuple[int, int],
    seed: int,
    n_timesteps: int,
    config: str = "defaults",
    base: Mapping[str, Any] | None = None,
    label: str = "",
    n_envs: int | None = None,
    rule: SolveRule = COMPARISON_RULE,
) -> RunSpec:
    """A run of ``learner`` under a solve rule (default the comparison's,
    :data:`~sb3_mac.experiments.learners.COMPARISON_RULE`): the exhaustive error on the rule's schedule, stopping
    once solved (error <= 0.05, every start reaching the goal), confirmed and followed by the rule's post-solve
    checks.

    :param learner: the learner.
    :param env_id: the env.
    :param grid: the env's grid ``(nx, ny)``.
    :param seed: the run's seed.
    :param n_timesteps: its env-step budget.
    :param config: the runner's ``config`` (``"defaults"`` or a ``.yml`` path).
    :param base: hyperparameters the run sets over ``config`` (a tuning trial's sample, or the
        config's own entry, whose ``policy_kwargs`` the learner's own are merged into).
    :param label: the name its results are grouped under (default: the learner's).
    :param n_envs: the training envs (default: the learner's ``n_envs``).
    :param rule: the solve rule.
    """
    base = dict(base or {})
    hyperparams = {k: v for k, v in base.items() if config == "defaults" and k != "policy_kwargs"}
    hyperparams.update(learner.overrides(grid, base))
    return RunSpec(
        algo=learner.algo,
        env_id=env_id,
        seed=seed,
        n_timesteps=n_timesteps,
        env_kwargs={"grid": tuple(grid)},
        hyperparams=hyperparams,
        config=config,
        n_envs=n_envs or learner.n_envs,
        **rule_fields(rule),
        stop_when_solved=True,
        label=label or learner.label,
    )


def row_spec(
    learner: Learner,
    row: str,
    env_id: str,
    grid: tuple[int, int],
    seed: int,
    n_timesteps: int,
    root: Path,
    hyperparams: Mapping[str, Any] | None = None,
) -> RunSpec | None:
    """A run of one of the learner's rows (:data:`~sb3_mac.experiments.learners.ROWS`, labelled
    ``<learner>:<row>``), the one way the comparison, its scaling section and ``scripts/scaling_check.py``
    build their runs, so that they share them.

    :param learner: the learner.
    :param row: ``"defaults"`` (the constructor's defaults on one env), ``"tuned"`` (the entry for
        ``env_id`` of :meth:`~sb3_mac.experiments.learners.Learner.config_path`, on the learner's ``n_envs``)
        or ``"shipped"`` (the entry of ``zoo_configs/<algo>.yml``, the zoo's default config).
    :param env_id: the env.
    :param grid: the env's grid ``(nx, ny)``.
    :param seed: the run's seed.
    :param n_timesteps: its env-step budget.
    :param root: the repository, whose ``zoo_configs/`` holds the configs.
    :param hyperparams: overrides on top of the row (the zoo's ``-params`` form); a run with any is
        labelled ``<learner>:<row>+<overrides>``, so it is never grouped with the row's own runs.
    :return: the run, under the row's solve rule (:func:`~sb3_mac.experiments.learners.row_rule`); None for a
        tuned or shipped row whose config has no entry for ``env_id``.
    :raises ValueError: for a row not in ``ROWS``.
    """
    if row not in ROWS:
        raise ValueError(f"a learner's row is one of {ROWS}, got {row!r}")
    extra = dict(hyperparams or {})
    label = f"{learner.label}:{row}" + ("+" + ",".join(f"{k}={v}" for k, v in sorted(extra.items())) if extra else "")
    rule = row_rule(learner.label, row, tuple(grid), extra)
    if row == "defaults":
        return learner_spec(learner, env_id, grid, seed, n_timesteps, base=extra, label=label, n_envs=1, rule=rule)
    from sb3_mac.zoo.manager import find_config_entry

    path = learner.config_path(root) if row == "tuned" else root / "zoo_configs" / f"{learner.algo}.yml"
    found = find_config_entry(path, env_id, learner.algo) if path.is_file() else None  # the zoo's one rule
    entry = found[1] if found is not None else None
    if entry is None:
        return None
    n_envs = entry.get("n_envs") if learner.n_envs_choices else None  # tuned: the entry's; else the learner's
    spec = learner_spec(
        learner, env_id, grid, seed, n_timesteps, config=str(path), base=entry, label=label, n_envs=n_envs, rule=rule
    )
    if extra:
        spec = replace(spec, hyperparams={**dict(spec.hyperparams), **extra})
    return spec
