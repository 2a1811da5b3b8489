"""The Optuna search space of FosterAC for the zoo's ``-optimize``.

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
