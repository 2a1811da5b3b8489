"""The Optuna search spaces of our algorithms for the zoo's ``-optimize``: FosterAC's and the tabular baselines'.

:func:`sample_foster_ac_params` has the signature of the zoo's samplers
(``rl_zoo3.hyperparams_opt.sample_ppo_params`` etc.) and is registered as
``HYPERPARAMS_SAMPLER["foster_ac"]`` by :func:`sb3_mac.zoo.register`;
:func:`convert_foster_ac_params` turns a finished trial's ``params`` back into
FosterAC arguments (``HYPERPARAMS_CONVERTER["foster_ac"]``, used by the zoo's
``--storage ... --study-name ... --trial-id N``).

The space:

==========================  ==========================================  ================================
Optuna name                 FosterAC argument                           range
==========================  ==========================================  ================================
``learning_rate``           ``learning_rate`` (actor, eta_a, Eq. 7)     0.01 .. 1, log
``critic_learning_rate``    ``critic_learning_rate`` (eta_c, Eq. 4)     0.01 .. 1, log
``gamma``                   ``gamma`` (Eq. 3)                           0.5 .. 0.99
``beta``                    ``beta`` (softmax inverse temperature)      0.5 .. 10, log
``mode``                    ``policy_kwargs["mode"]``                   "winner", "population"
``sigma_x``, ``sigma_y``     ``policy_kwargs["sigma"]``, one per         0.25 .. 4 node spacings each,
                            observation axis                            log; only for "population" (a
                                                                        winner-take-all layer does not
                                                                        depend on it)
``trace_decay``             ``trace_decay`` (lambda, eligibility)       0 .. 0.95
==========================  ==========================================  ================================

``sigma`` is in node spacings (see :class:`sb3_mac.place_cells.PlaceCells`), so a
width tuned on one grid means the same on every other. It is sampled per axis: on
``NavigationGrid-v0`` the best action depends on the pan alone (Table 2 changes the tilt only
in the centre pan column), so cells narrow in pan and wide in tilt suit it, and one width for
both axes cannot express that. A stored trial with the older single ``sigma`` still converts.

The sampled ``policy_kwargs`` replace the config's ``policy_kwargs`` (the zoo does a
plain ``dict.update``); our configs set none, so the place-cell grid still follows the env.

The tabular baselines (:mod:`sb3_mac.tabular`; ``sample_<algo>_params``, one converter
:func:`convert_tabular_params`) have small categorical spaces, each holding the class defaults
(alpha 0.5, epsilon 0.1, gamma 0.95, lambda 0.9, m 1) and the hand-set configs' values:

=====================  ===================================  ===========================  ========================
Optuna name            argument                             choices                      learners
=====================  ===================================  ===========================  ========================
``learning_rate``      ``learning_rate`` (alpha)            0.1, 0.25, 0.5, 0.75, 1.0    Q, Q(lambda), Dyna-Q
``epsilon``            ``exploration_final_eps``            0, 0.01, 0.05, 0.1, 0.2      Q, Q(lambda), Dyna-Q
                       (constant: ``exploration_fraction``
                       stays 0, the class default)
``gamma``              ``gamma``                            0.9, 0.95, 0.98, 0.99        all four
``trace_decay``        ``trace_decay`` (lambda)             0, 0.5, 0.7, 0.8, 0.9, 0.95  Q(lambda)
``known_threshold``    ``known_threshold`` (R-max's m)      1, 2, 3                      R-max
=====================  ===================================  ===========================  ========================

Not searched: the optimistic initial value ``initial_q`` (1, the largest return of an episode), R-max's
``r_max`` (1, the goal reward) and its value-iteration tolerance, Q(lambda)'s replacing traces, and Dyna-Q's
``planning_steps``: it defines the learner, so each row fixes it (``Learner.fixed`` in
``sb3_mac/experiments/learners.py``: 10 and 100), and the zoo's own ``-optimize --algo dyna_q`` keeps the config's.
"""

from __future__ import annotations

from typing import Any

import optuna

from sb3_mac.place_cells import MODES


def convert_foster_ac_params(sampled_params: dict[str, Any]) -> dict[str, Any]:
    """Turn the sampled (or a stored trial's) Optuna params into FosterAC keyword arguments."""
    hyperparams = dict(sampled_params)
    policy_kwargs: dict[str, Any] = {}
    if "mode" in hyperparams:
        policy_kwargs["mode"] = hyperparams.pop("mode")
    if "sigma" in hyperparams:
        policy_kwargs["sigma"] = hyperparams.pop("sigma")
    if "sigma_x" in hyperparams or "sigma_y" in hyperparams:
        policy_kwargs["sigma"] = (hyperparams.pop("sigma_x"), hyperparams.pop("sigma_y"))
    if policy_kwargs:
        hyperparams["policy_kwargs"] = policy_kwargs
    return hyperparams


def sample_foster_ac_params(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> dict[str, Any]:
    """Sampler for FosterAC hyperparams (the zoo's sampler signature).

    :param trial: the Optuna trial.
    :param n_actions: unused (the zoo passes it for action noise).
    :param n_envs: unused.
    :param additional_args: unused (HER settings in the zoo).
    :return: keyword arguments for ``FosterAC``.
    """
    sampled: dict[str, Any] = {
        "learning_rate": trial.suggest_float("learning_rate", 0.01, 1.0, log=True),
        "critic_learning_rate": trial.suggest_float("critic_learning_rate", 0.01, 1.0, log=True),
        "gamma": trial.suggest_float("gamma", 0.5, 0.99),
        "beta": trial.suggest_float("beta", 0.5, 10.0, log=True),
        "trace_decay": trial.suggest_float("trace_decay", 0.0, 0.95),
        "mode": trial.suggest_categorical("mode", list(MODES)),
    }
    if sampled["mode"] == "population":
        sampled["sigma_x"] = trial.suggest_float("sigma_x", 0.25, 4.0, log=True)
        sampled["sigma_y"] = trial.suggest_float("sigma_y", 0.25, 4.0, log=True)
    return convert_foster_ac_params(sampled)


#: The tabular baselines' search spaces, Optuna name -> choices (see the module docstring).
TABULAR_LEARNING_RATES = (0.1, 0.25, 0.5, 0.75, 1.0)
TABULAR_EPSILONS = (0.0, 0.01, 0.05, 0.1, 0.2)
TABULAR_GAMMAS = (0.9, 0.95, 0.98, 0.99)
TRACE_DECAYS = (0.0, 0.5, 0.7, 0.8, 0.9, 0.95)
KNOWN_THRESHOLDS = (1, 2, 3)


def convert_tabular_params(sampled_params: dict[str, Any]) -> dict[str, Any]:
    """Turn a tabular learner's sampled (or a stored trial's) Optuna params into its keyword arguments:
    ``epsilon`` is ``exploration_final_eps`` (constant, as ``exploration_fraction`` is 0); the rest keep their names.
    """
    hyperparams = dict(sampled_params)
    if "epsilon" in hyperparams:
        hyperparams["exploration_final_eps"] = hyperparams.pop("epsilon")
    return hyperparams


def _sample_q_learning(trial: optuna.Trial) -> dict[str, Any]:
    return {
        "learning_rate": trial.suggest_categorical("learning_rate", list(TABULAR_LEARNING_RATES)),
        "epsilon": trial.suggest_categorical("epsilon", list(TABULAR_EPSILONS)),
        "gamma": trial.suggest_categorical("gamma", list(TABULAR_GAMMAS)),
    }


def sample_q_learning_params(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> dict[str, Any]:
    """Sampler for one-step Q-learning (:class:`sb3_mac.tabular.QLearning`; the zoo's sampler signature):
    alpha, epsilon and gamma. ``n_actions``, ``n_envs`` and ``additional_args`` are unused."""
    return convert_tabular_params(_sample_q_learning(trial))


def sample_q_lambda_params(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> dict[str, Any]:
    """Sampler for Watkins's Q(lambda) (:class:`sb3_mac.tabular.QLambda`): Q-learning's space and lambda."""
    sampled = _sample_q_learning(trial)
    sampled["trace_decay"] = trial.suggest_categorical("trace_decay", list(TRACE_DECAYS))
    return convert_tabular_params(sampled)


def sample_dyna_q_params(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> dict[str, Any]:
    """Sampler for Dyna-Q (:class:`sb3_mac.tabular.DynaQ`): Q-learning's space; ``planning_steps`` is not
    sampled (each row fixes it)."""
    return convert_tabular_params(_sample_q_learning(trial))


def sample_rmax_params(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> dict[str, Any]:
    """Sampler for the R-max-style learner (:class:`sb3_mac.tabular.RMax`): its known count m and gamma."""
    return {
        "known_threshold": trial.suggest_categorical("known_threshold", list(KNOWN_THRESHOLDS)),
        "gamma": trial.suggest_categorical("gamma", list(TABULAR_GAMMAS)),
    }
