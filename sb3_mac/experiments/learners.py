"""The learners that the comparison compares, tuning tunes and the runner trains: one table entry per learner.

A :class:`Learner` is an algorithm of the zoo's ``ALGOS`` with what makes it a learner of its own:
its training envs, the place-cell extractor under an SB3 policy, a FosterAC mode. Each has two
rows in the comparison (:data:`COMPARED_ROWS`), and a third row for the scaling (:data:`ROWS`):

- ``defaults``: the algorithm's constructor defaults (SB3's, or the paper's for FosterAC) on one
  env, SB3's own default, with only what defines the learner set (the policy, the extractor, the
  place-cell mode);
- ``tuned``: its tuned config, ``zoo_configs/<config_name>.yml`` (the entry for the env), written
  there by ``scripts/tune.py``, on the learner's ``n_envs`` (fixed in its tuning);
- ``shipped``: the config ``python -m sb3_mac.train --algo <algo>`` trains with when no ``-conf`` is
  given, ``zoo_configs/<algo>.yml``. For PPO, A2C and DQN that is the tuned file itself; FosterAC's
  ``zoo_configs/foster_ac.yml`` is set for every grid size (population mode), where its Optuna winners,
  tuned on one size, are the ``tuned`` rows.

``policy_kwargs`` travel as the zoo writes them, a Python expression in a string
(``"dict(net_arch=[64, 64], activation_fn=th.nn.Tanh)"``); :func:`policy_kwargs_text` writes one
from a dict and :func:`policy_kwargs_value` reads one back (in the namespace the zoo evaluates
it in). The place-cell extractor's ``grid`` always follows the env's grid, so that a config
tuned on 20x20 carries over to any other size.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sb3_mac.evaluation import SolveRule

#: The rows of every learner, and the two the comparison compares (see the module).
ROWS = ("defaults", "tuned", "shipped")
COMPARED_ROWS = ("defaults", "tuned")
#: The comparison's solve rule (:class:`~sb3_mac.evaluation.SolveRule`), of its verdict rows and of every tuning
#: trial: a check every 250 env steps up to 5,000, then at spacings growing by 1.1 per check; solved at the
#: first of 3 consecutive solved checks; a run goes on for 5 checks after the solve's last confirming check, so
#: that post-solve unlearning is seen (:attr:`~sb3_mac.experiments.spec.RunResult.unlearned`).
COMPARISON_RULE = SolveRule(eval_freq=250, late_from=5_000, late_growth=1.1, confirm_checks=2, post_solve_checks=5)
#: The solve rule the comparison's runs were recorded under before :data:`COMPARISON_RULE`: a check every 1,000
#: env steps below 20,000 and every 5,000 after; solved when confirmed at the next check. The rows no verdict
#: reads keep it (the report marks them legacy).
LEGACY_RULE = SolveRule(eval_freq=1_000, late_from=20_000, late_freq=5_000, confirm_checks=1)
#: The checks' spacing of the comparison's curves and plots below its rule's ``late_from`` (the first check).
EVAL_FREQ = COMPARISON_RULE.eval_freq
#: The env-step budget of every comparison run (and of the tuned configs' ``n_timesteps``).
BUDGET = 300_000


@dataclass(frozen=True)
class TuningProtocol:
    """How a learner's studies score a config: each trial one run of at most ``cap`` env steps under ``rule``.

    :param suffix: the end of its studies' names (:meth:`Learner.study_name`), so that studies tuned under two
        protocols never share trials.
    :param cap: the env-step cap of every trial (``scripts/tune.py --n-timesteps`` overrides it).
    :param rule: the solve rule of every trial and of the rescoring.
    """

    suffix: str
    cap: int
    rule: SolveRule


#: The tuning of the learners no verdict reads (A2C, the place-cell baselines), as their studies ran: trials capped
#: at 100,000 env steps under :data:`LEGACY_RULE`.
LEGACY_TUNING = TuningProtocol("", 100_000, LEGACY_RULE)
#: The tuning of every learner whose rows a verdict reads (:attr:`Learner.verdict`): trials at the comparison's
#: budget, so that a config that solves late is not scored as one that never solves, under its solve rule.
TUNING = TuningProtocol("-full-budget", BUDGET, COMPARISON_RULE)
#: The env-step cap of a tuning trial of a learner a verdict reads.
TUNING_CAP = TUNING.cap
#: The seed of every tuning trial (``scripts/tune.py --seed``); not one of the comparison's seeds.
TUNING_SEED = 1000
#: The Optuna storage of the tuning (``scripts/tune.py --storage``), relative to the repository.
TUNING_STORAGE = Path("zoo_configs") / "optuna" / "tuning.db"


@dataclass(frozen=True)
class Learner:
    """One learner of the comparison.

    :param label: its name in tables, studies and config files.
    :param algo: the zoo name of the algorithm.
    :param n_envs: its training envs when tuned (not tuned themselves); its ``defaults`` row has one.
    :param placecells: whether its SB3 policy sees the observation through a population-mode
        :class:`~sb3_mac.place_cells.PlaceCellExtractor` on the env's grid (the features FosterAC sees).
    :param fixed: keyword arguments that define the learner and that no row changes (FosterAC's
        ``policy_kwargs["mode"]``, Dyna-Q's ``planning_steps``): every run of it sets them (:meth:`overrides`).
        Its study fixes FosterAC's ``mode`` (an Optuna param); its sampler never samples the others.
    :param config_name: ``zoo_configs/<config_name>.yml`` holds its tuned config.
    :param choices: categorical choices of the zoo's sampler that its tuning widens, name -> choices, so
        that the space holds SB3's default: the zoo's A2C space has ``n_steps`` from 32 up (256 env steps
        per update on 8 envs), which leaves out A2C's default of 5. A learner with any tunes in a study
        of its own (``scripts/tune.py``'s study name says so).
    :param policy: the SB3 policy of its ``defaults`` row and of its tuned config (the runner's policy for a
        ``config="defaults"`` run of its algorithm).
    :param grid_vec_env: whether its algorithm trains on the batched ``GridVecEnv`` (the runner's
        ``vec_env="auto"``); every learner of one algorithm agrees.
    :param is_foster_ac: whether it is one of FosterAC's modes, the rows every baseline is measured against
        (read per algorithm by :func:`algo_is_foster_ac`: the robot tests' and the reproduction's own units).
    :param paper_unit_training: whether the MAC's units of its algorithm (the robot tests, ``sb3_mac.drive``) are
        trained as the paper's are: with the class defaults (FosterAC's are the paper's settings), the camera
        unit until solved, the navigation unit for its grid's budget at the paper's largest discount
        (:func:`sb3_mac.experiments.unit_training.mac_unit_training`); otherwise with our zoo config.
    :param cost: the relative cost of one of its env steps, to start the slowest runs first.
    :param tuning_order: its place in the tuning's round-robin (``scripts/tune.py``): the baselines first.
    :param verdict_rows: its rows a verdict of the comparison reads (:func:`is_verdict_row`); a learner with any
        is tuned under :data:`TUNING` (else :data:`LEGACY_TUNING`, as it was).
    :param verdict_nodes: the largest grid (in nodes) its verdict rows are read at (0: every size).
    :param n_envs_choices: its training envs as a tuned hyperparameter (an Optuna categorical ``n_envs``);
        empty: :attr:`n_envs`, fixed.
    """

    label: str
    algo: str
    n_envs: int = 1
    placecells: bool = False
    policy: str = "MlpPolicy"
    grid_vec_env: bool = True
    is_foster_ac: bool = False
    paper_unit_training: bool = False
    cost: float = 0.2
    tuning_order: int = 0
    fixed: Mapping[str, Any] = field(default_factory=dict)
    config_name: str = ""
    choices: Mapping[str, tuple] = field(default_factory=dict)
    verdict_rows: tuple[str, ...] = ()
    verdict_nodes: int = 0
    n_envs_choices: tuple[int, ...] = ()

    @property
    def verdict(self) -> bool:
        """Whether a verdict of the comparison reads any of its rows."""
        return bool(self.verdict_rows)

    @property
    def tuning_protocol(self) -> TuningProtocol:
        """How its studies score a config: :data:`TUNING` if a verdict reads its rows, else :data:`LEGACY_TUNING`."""
        return TUNING if self.verdict else LEGACY_TUNING

    def study_name(self, env_id: str, grid: tuple[int, int]) -> str:
        """Its Optuna study on one env: ``<label>-<env>-<NX>x<NY>-steps-to-solve``, then ``-widened`` when it
        widens the zoo's space (:attr:`choices`) and its protocol's :attr:`TuningProtocol.suffix`.

        :param env_id: the env.
        :param grid: its grid.
        """
        widened = "-widened" if self.choices else ""
        return f"{self.label}-{env_id}-{grid[0]}x{grid[1]}-steps-to-solve{widened}{self.tuning_protocol.suffix}"

    def config_path(self, root: Path) -> Path:
        """The file of its tuned config under the repository ``root``.

        :param root: the repository.
        """
        return root / "zoo_configs" / f"{self.config_name or self.label}.yml"

    def policy_kwargs(self, grid: tuple[int, int], base: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """``base`` (a config's ``policy_kwargs``) with what the learner fixes, for an env on ``grid``.

        :param grid: the env's grid.
        :param base: a config's ``policy_kwargs``.
        """
        kwargs = dict(base or {})
        kwargs.update(self.fixed.get("policy_kwargs", {}))
        if self.placecells:
            from sb3_mac.place_cells import PlaceCellExtractor

            kwargs["features_extractor_class"] = PlaceCellExtractor
            kwargs["features_extractor_kwargs"] = {"grid": tuple(grid), "mode": "population"}
        return kwargs

    def overrides(self, grid: tuple[int, int], base: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """The ``-params`` a run of this learner on ``grid`` sets over its config (``base``: that config's
        entry): what it fixes besides ``policy_kwargs`` (Dyna-Q's ``planning_steps``), and its ``policy_kwargs``,
        as a string, when it has any.

        :param grid: the env's grid.
        :param base: the config's entry.
        """
        base_kwargs = policy_kwargs_value((base or {}).get("policy_kwargs"))
        kwargs = self.policy_kwargs(grid, base_kwargs)
        fixed = {key: value for key, value in self.fixed.items() if key != "policy_kwargs"}  # Dyna-Q's planning_steps
        return {**fixed, **({"policy_kwargs": policy_kwargs_text(kwargs)} if kwargs else {})}


#: The learners, one entry each: the comparison's rows come in this order. Adding a learner is one entry here
#: (and, for a new algorithm of ours, one in the zoo's table ``sb3_mac.zoo.ZOO_ALGORITHMS``, whose module is the
#: learner's part of its runs' code key, and its sampler in ``sb3_mac.zoo.SAMPLERS``).
LEARNERS: dict[str, Learner] = {
    learner.label: learner
    for learner in (
        Learner(
            "foster_ac_winner", "foster_ac", policy="PlaceCellPolicy", is_foster_ac=True, paper_unit_training=True,
            tuning_order=11, fixed={"policy_kwargs": {"mode": "winner"}}, verdict_rows=ROWS,
        ),
        Learner(
            "foster_ac_population", "foster_ac", policy="PlaceCellPolicy", is_foster_ac=True,
            paper_unit_training=True, tuning_order=10, fixed={"policy_kwargs": {"mode": "population"}},
            verdict_rows=ROWS,
        ),
        Learner(
            "ppo", "ppo", n_envs=8, cost=2, tuning_order=0, verdict_rows=("tuned",), verdict_nodes=33 * 25,
            n_envs_choices=(1, 4, 8),
        ),
        Learner(
            "a2c", "a2c", n_envs=8, cost=1, tuning_order=1,
            choices={"n_steps": (5, 8, 16, 32, 64, 128, 256, 512, 1024, 2048)},
        ),
        Learner("dqn", "dqn", cost=5, tuning_order=2, verdict_rows=("tuned",)),
        Learner("ppo_placecells", "ppo", n_envs=8, placecells=True, cost=8, tuning_order=3),
        Learner("dqn_placecells", "dqn", placecells=True, cost=8, tuning_order=4),
        Learner("q_learning", "q_learning", policy="TabularPolicy", cost=0.2, tuning_order=5, verdict_rows=ROWS),
        Learner("q_lambda", "q_lambda", policy="TabularPolicy", cost=0.3, tuning_order=6, verdict_rows=ROWS),
        Learner(
            "dyna_q_10", "dyna_q", policy="TabularPolicy", cost=0.3, tuning_order=7, fixed={"planning_steps": 10},
            verdict_rows=ROWS,
        ),
        Learner(
            "dyna_q_100", "dyna_q", policy="TabularPolicy", cost=0.5, tuning_order=8, fixed={"planning_steps": 100},
            verdict_rows=ROWS,
        ),
        Learner("rmax", "rmax", policy="TabularPolicy", cost=0.3, tuning_order=9, verdict_rows=ROWS),
        *(
            Learner(
                f"foster_ac_planning_{n}", "foster_ac", policy="PlaceCellPolicy", is_foster_ac=True,
                paper_unit_training=True, cost=cost, tuning_order=order, verdict_rows=ROWS,
                fixed={"policy_kwargs": {"mode": "winner"}, "planning_steps": n},
            )
            for n, cost, order in ((10, 0.4, 12), (100, 1.5, 13))
        ),
    )
}  # fmt: skip
# The rows of the comparison's verdicts run under COMPARISON_RULE: FosterAC's and the tabular learners' rows, and
# tuned DQN and PPO (PPO up to 33x25; Learner.verdict_rows and verdict_nodes) with their defaults on the tuning
# grids (TUNING_GRIDS). Every other row keeps LEGACY_RULE.


#: The grids the learners are tuned on (CameraGrid-v0 20x20, NavigationGrid-v0 21x21). A tuned row is read against
#: its defaults there, under one rule: where a learner's tuned row is a verdict row, so are its defaults there.
TUNING_GRIDS = ((20, 20), (21, 21))


def is_verdict_row(label: str, row: str, grid: tuple[int, int], overrides: Mapping[str, Any] | None = None) -> bool:
    """Whether a verdict of the comparison reads the row ``row`` of learner ``label`` on ``grid``: one of its
    :attr:`Learner.verdict_rows` (and, on :data:`TUNING_GRIDS`, the defaults of a learner whose tuned row is one),
    within its :attr:`Learner.verdict_nodes`, with no overrides (a traces or widths study's variant is never a
    verdict row).

    :param label: the learner.
    :param row: one of :data:`ROWS`.
    :param grid: the env's grid.
    :param overrides: hyperparameters the run sets over the row.
    """
    learner = LEARNERS[label]
    within = not learner.verdict_nodes or grid[0] * grid[1] <= learner.verdict_nodes
    rows = learner.verdict_rows
    if "tuned" in rows and tuple(grid) in TUNING_GRIDS:
        rows = (*rows, "defaults")
    return row in rows and within and not overrides


def row_rule(label: str, row: str, grid: tuple[int, int], overrides: Mapping[str, Any] | None = None) -> SolveRule:
    """The solve rule of a run of a row: :data:`COMPARISON_RULE` for a verdict row (:func:`is_verdict_row`), else
    :data:`LEGACY_RULE`, the rule its runs were recorded under.

    :param label: the learner.
    :param row: one of :data:`ROWS`.
    :param grid: the env's grid.
    :param overrides: hyperparameters the run sets over the row.
    """
    return COMPARISON_RULE if is_verdict_row(label, row, grid, overrides) else LEGACY_RULE


#: The order the learners are tuned in (:attr:`Learner.tuning_order`): the baselines first, FosterAC last.
TUNING_ORDER = tuple(sorted(LEARNERS, key=lambda label: LEARNERS[label].tuning_order))


def algorithm_property(algo: str, name: str, default: Any) -> Any:
    """What every learner of the zoo algorithm ``algo`` has as its :class:`Learner` field ``name`` (``policy``,
    ``grid_vec_env``); ``default`` for an algorithm no learner uses.

    :param algo: a zoo algorithm name, e.g. ``"foster_ac"``.
    :param name: a field of :class:`Learner`.
    :param default: the value for an algorithm with no learner.
    :raises ValueError: if two learners of ``algo`` disagree on it (the runner reads it per algorithm).
    """
    values = {getattr(learner, name) for learner in LEARNERS.values() if learner.algo == algo}
    if len(values) > 1:
        raise ValueError(f"the learners of algorithm {algo!r} must agree on {name!r}, got {sorted(map(str, values))}")
    return values.pop() if values else default


def algo_is_foster_ac(algo: str) -> bool:
    """Whether the zoo algorithm ``algo`` is FosterAC's (its learners' :attr:`Learner.is_foster_ac`): the units
    every baseline's are measured against; False for an algorithm no learner uses.

    :param algo: a zoo algorithm name, e.g. ``"ppo"``.
    """
    return bool(algorithm_property(algo, "is_foster_ac", False))


def replay_samples_per_step(algo: str, hyperparams: Mapping[str, Any]) -> float | None:
    """How many stored transitions an off-policy learner samples from its replay buffer per env step:
    ``batch_size * gradient_steps / (train_freq * n_envs)``, with the algorithm's constructor defaults for
    what ``hyperparams`` (a run's zoo hyperparameters) leaves out, and ``gradient_steps=-1`` meaning one
    gradient step per env step collected. None for an on-policy learner (FosterAC, PPO, A2C) and for a
    ``train_freq`` counted in episodes.

    :param algo: a zoo algorithm name.
    :param hyperparams: a run's zoo hyperparameters.
    """
    import inspect

    from rl_zoo3 import ALGOS
    from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

    cls = ALGOS.get(algo)
    if cls is None or not issubclass(cls, OffPolicyAlgorithm):
        return None
    defaults = {
        name: p.default for name, p in inspect.signature(cls.__init__).parameters.items() if p.default is not p.empty
    }
    value = {**defaults, **hyperparams}
    freq = value["train_freq"]
    if isinstance(freq, (list, tuple)):
        freq, unit = freq
        if unit != "step":
            return None
    n_envs = int(value.get("n_envs", 1))
    gradient_steps = int(value["gradient_steps"])
    if gradient_steps < 0:
        gradient_steps = int(freq) * n_envs
    return int(value["batch_size"]) * gradient_steps / (int(freq) * n_envs)


def parse_grid(text: str) -> tuple[int, int]:
    """A grid from the command line: ``"64x48"`` -> ``(64, 48)``, or a ValueError saying what a grid looks like.

    :param text: ``NXxNY``.
    """
    try:
        nx, ny = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ValueError(f"a grid is written NXxNY, e.g. 64x48, got {text!r}") from None
    if nx < 2 or ny < 2:
        raise ValueError(f"a grid needs at least 2 nodes per axis, got {text!r}")
    return nx, ny


def parse_task(entry: str) -> tuple[str, tuple[int, int]]:
    """An env and grid from the command line: ``"CameraGrid-v0:20x20"`` -> ``("CameraGrid-v0", (20, 20))``.

    :param entry: ``<env id>:NXxNY``.
    """
    import gymnasium as gym

    import mac_envs  # noqa: F401 (registers the grid envs)

    env_id, _, size = entry.partition(":")
    try:
        grid = parse_grid(size)
    except ValueError as error:
        raise ValueError(f"env entries look like CameraGrid-v0:20x20, got {entry!r} ({error})") from None
    if env_id not in gym.registry:
        raise ValueError(
            f"env entries look like CameraGrid-v0:20x20, got {entry!r}: {env_id!r} is not a registered env "
            "(the grid envs are CameraGrid-v0 and NavigationGrid-v0)"
        )
    return env_id, grid


def parse_row(entry: str) -> tuple[str, str]:
    """A learner's row from the command line: ``"dqn:tuned"`` -> ``("dqn", "tuned")``, or a ValueError naming both.

    :param entry: ``<learner>:<row>``.
    """
    label, _, row = entry.partition(":")
    if label not in LEARNERS or row not in ROWS:
        raise ValueError(
            f"rows look like <learner>:<{'|'.join(ROWS)}> with a learner of {sorted(LEARNERS)}, got {entry!r}"
        )
    return label, row


def is_foster_ac(entry: str) -> bool:
    """Whether a ``<learner>:<row>`` entry (with or without ``+<overrides>``) is one of FosterAC's rows, the ones
    every baseline is measured against: its learner's algorithm is ``foster_ac``.

    :param entry: ``<learner>:<row>``, with or without ``+<overrides>``.
    """
    label, _ = parse_row(entry.partition("+")[0])
    return LEARNERS[label].is_foster_ac


def _class_text(cls: type) -> str:
    if cls.__module__.startswith("torch.nn"):
        return f"th.nn.{cls.__name__}"
    top = cls.__module__.split(".")[0]
    if getattr(importlib.import_module(top), cls.__name__, None) is cls:
        return f"__import__({top!r}).{cls.__name__}"
    return f"getattr(__import__({cls.__module__!r}, fromlist=['_']), {cls.__name__!r})"


def _value_text(value: Any) -> str:
    if isinstance(value, Mapping):
        return "dict(" + ", ".join(f"{k}={_value_text(v)}" for k, v in value.items()) + ")"
    if isinstance(value, list):
        return "[" + ", ".join(_value_text(v) for v in value) + "]"
    if isinstance(value, tuple):
        return "(" + ", ".join(_value_text(v) for v in value) + ("," if len(value) == 1 else "") + ")"
    if isinstance(value, type):
        return _class_text(value)
    if value is None or isinstance(value, (bool, int, float, str)):
        return repr(value)
    raise ValueError(f"cannot write {value!r} ({type(value).__name__}) into a zoo policy_kwargs string")


def policy_kwargs_text(kwargs: Mapping[str, Any]) -> str:
    """``kwargs`` as the zoo's ``policy_kwargs`` string; :func:`policy_kwargs_value` reads it back.

    :param kwargs: the policy's keyword arguments.
    """
    return _value_text(dict(kwargs))


def policy_kwargs_value(text: str | Mapping[str, Any] | None) -> dict[str, Any]:
    """A zoo ``policy_kwargs`` string (or dict, or None) as a dict, evaluated with ``th`` and ``nn`` in
    scope as the zoo does.

    :param text: the zoo's string (or a dict, or None).
    """
    if text is None:
        return {}
    if isinstance(text, Mapping):
        return dict(text)
    import torch as th

    try:
        value = eval(text, {"th": th, "nn": th.nn})
    except Exception as error:
        raise ValueError(f"policy_kwargs {text!r} is not a Python expression the zoo can evaluate: {error}") from error
    if not isinstance(value, dict):
        raise ValueError(f"policy_kwargs must evaluate to a dict, got {value!r} from {text!r}")
    return value
