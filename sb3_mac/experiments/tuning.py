"""What a tuning study chose, for ``scripts/tune.py`` (which writes it into ``zoo_configs/``) and
``scripts/compare.py`` (which sets it against the comparison's seeds).

A study (one learner on one env) scores each trial with :func:`score`. Beside its trials it scores one
more candidate under the same protocol (seed, cap, solve rule): the learner's constructor defaults on
the learner's training envs, kept in the study's user attribute :data:`DEFAULTS_ATTR`. The tuned config
is the better of the two (:func:`choice`), so a tuned config is never one the tuning saw do worse than
the defaults: in a continuous space the defaults are a single point no sampler lands on, and 20
trials need not come near them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

#: The study user attribute that holds the defaults' outcome: ``score``, ``steps_to_solve``, ``final_error``.
DEFAULTS_ATTR = "defaults"
#: The study user attribute that holds its rescoring (:mod:`~sb3_mac.experiments.tuning_rescore`): ``seeds``,
#: ``budget``, ``candidates`` (each ``source``, ``number``, ``params``, ``tuning_value``, ``steps_to_solve``, ``iqm``,
#: ``restricted_mean``, ``solved``) and ``chosen`` (the index of the chosen candidate).
RESCORED_ATTR = "rescored"


def score(steps_to_solve: int | None, final_error: float, cap: int) -> float:
    """The objective, minimised: steps-to-solve, or for an unsolved trial ``cap * (1 + e / (1 + e))``
    with ``e`` its final exhaustive error, above every solved trial and lower the closer it came."""
    if steps_to_solve is not None:
        return float(steps_to_solve)
    return cap * (1.0 + final_error / (1.0 + final_error))


@dataclass(frozen=True)
class Choice:
    """The candidate a study chose.

    :param source: ``"trial"`` (its best trial) or ``"defaults"`` (the constructor's defaults).
    :param value: its score.
    :param steps_to_solve: its steps-to-solve on the tuning seed; None where it did not solve within the cap.
    :param final_error: its exhaustive error when it stopped.
    :param number: the trial's number (None for the defaults).
    :param params: the trial's Optuna params (empty for the defaults).
    :param best_trial: the best trial's ``(number, value)`` (None when no trial completed), also when the
        defaults were chosen over it.
    :param defaults: the defaults' outcome (:data:`DEFAULTS_ATTR`; None when the study never ran them), also
        when the trial was chosen over them.
    """

    source: str
    value: float
    steps_to_solve: int | None
    final_error: float
    number: int | None = None
    params: dict[str, Any] = field(default_factory=dict)
    best_trial: tuple[int, float] | None = None
    defaults: dict[str, Any] | None = None
    rescored: dict[str, Any] | None = None

    @property
    def rescored_candidate(self) -> dict[str, Any] | None:
        """The chosen candidate's rescoring (its runs' steps-to-solve, IQM, runs solved), or None."""
        return None if self.rescored is None else self.rescored["candidates"][self.rescored["chosen"]]


def candidate_name(candidate: dict[str, Any]) -> str:
    """A rescored candidate's name: ``"defaults"`` or ``"trial <number>"``.

    :param candidate: one of a rescoring's candidates (:data:`RESCORED_ATTR`).
    """
    return "defaults" if candidate["source"] == "defaults" else f"trial {candidate['number']}"


def best_trials(complete: list, top: int) -> list:
    """The ``top`` best of a study's complete trials: by their objective, then their number.

    :param complete: the study's complete trials.
    :param top: how many.
    """
    return sorted(complete, key=lambda t: (t.value, t.number))[:top]


def _rescoring_is_current(rescored: dict[str, Any], complete: list) -> bool:
    """Whether a study's rescoring still covers its best complete trials: the trials it rescored are still the
    study's best (:func:`best_trials`), as many as it rescored."""
    numbers = [c["number"] for c in rescored["candidates"] if c["source"] == "trial"]
    return numbers == [t.number for t in best_trials(complete, len(numbers))]


def choice(study: Any) -> Choice | None:
    """The study's choice: where it has been rescored (:data:`RESCORED_ATTR`), the candidate the rescoring chose;
    otherwise its best complete trial, or its defaults where they scored strictly lower on the tuning seed. The
    choice's ``value``, ``steps_to_solve`` and ``final_error`` are always its outcome on the tuning seed.

    A rescoring is set aside once a trial finished after it beats one it rescored (it would have been a candidate):
    the study's choice is then the first stage's until it is rescored again.

    :param study: an ``optuna.Study``.
    :return: None when the study has neither a complete trial nor a defaults outcome.
    """
    import optuna

    complete = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    best = study.best_trial if complete else None
    defaults = study.user_attrs.get(DEFAULTS_ATTR)
    best_trial = (best.number, float(best.value)) if best else None
    rescored = study.user_attrs.get(RESCORED_ATTR)
    if rescored is not None and not _rescoring_is_current(rescored, complete):
        rescored = None  # trials finished since then may be better: the rescoring is stale until run again
    if rescored is not None:
        chosen = rescored["candidates"][rescored["chosen"]]
        if chosen["source"] == "defaults" and defaults is not None:
            steps, error = defaults["steps_to_solve"], defaults["final_error"]
            return Choice("defaults", float(defaults["score"]), steps, error, None, {}, best_trial, defaults, rescored)
        trial = study.trials[chosen["number"]]
        return Choice(
            "trial", float(trial.value), trial.user_attrs.get("steps_to_solve"),
            trial.user_attrs.get("final_error", float("nan")), trial.number, dict(trial.params), best_trial, defaults,
            rescored,
        )  # fmt: skip
    if defaults is not None and (best is None or defaults["score"] < best.value):
        steps, error = defaults["steps_to_solve"], defaults["final_error"]
        return Choice("defaults", float(defaults["score"]), steps, error, best_trial=best_trial, defaults=defaults)
    if best is None:
        return None
    attrs = best.user_attrs
    return Choice(
        "trial", float(best.value), attrs.get("steps_to_solve"), attrs.get("final_error", float("nan")),
        best.number, dict(best.params), best_trial, defaults,
    )  # fmt: skip
