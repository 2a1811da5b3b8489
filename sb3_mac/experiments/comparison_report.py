"""The markdown of the comparison (``docs/comparison.md``): its tables, its verdicts in words, its figures, and
the whole document (:func:`comparison_report`), from the runs of :mod:`~sb3_mac.experiments.comparison`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sb3_mac.experiments.comparison import (
    ALL_SCALING_GRIDS,
    ENVS,
    MAIN_GRIDS,
    SCALING_ROWS,
    SECTIONS,
    VERDICT_ONLY_GRIDS,
    ComparisonSettings,
    Plan,
    TuningSeed,
    code_versions,
    extended_curves,
    full_run_time,
    round_costs,
    row_name,
    row_seeds,
    summarise,
    tuning_seed_steps,
)
from sb3_mac.experiments.curves import learning_curve_bands, profile_bands
from sb3_mac.experiments.formatting import bounded_ratio
from sb3_mac.experiments.learners import (
    COMPARED_ROWS,
    COMPARISON_RULE,
    EVAL_FREQ,
    LEARNERS,
    LEGACY_RULE,
    TUNING_SEED,
    TUNING_STORAGE,
    is_foster_ac,
)
from sb3_mac.experiments.record import RunRecord
from sb3_mac.experiments.runner import Outcome, RunResult, RunSpec, display_path
from sb3_mac.experiments.scaling import (
    FIT_SOLVED_SHARE,
    exponent_table,
    exponent_verdicts,
    largest_size_ratios,
    local_slopes_table,
    size_table,
)
from sb3_mac.experiments.statistics import Estimate, bootstrap_cache, iqm_ratio_ci, median_ratio_ci, ratio_bound
from sb3_mac.experiments.traces import TRACES_AIM, TRACES_GAMMAS, TRACES_LAMBDAS, traces_table
from sb3_mac.experiments.widths import WIDER_CELLS, WIDTHS_ROW

#: A tuned row whose IQM is more than this many times its tuning score has its study's best trials shown.
SEED_GAP_SHOWN = 2.0
#: The bootstrap cache of the report (:func:`~sb3_mac.experiments.statistics.bootstrap_cache`), beside the record:
#: a report regenerated from unchanged runs reads its CIs back instead of resampling them.
BOOTSTRAP_CACHE = "comparison_bootstrap.json"
#: The comparison's aim: the best tuned baseline needs at least this many times FosterAC's env steps (the ratio of
#: their steps-to-solve IQMs, read on its 95% CI's lower bound).
AIM_FACTOR = 3.0


def times(factor: float) -> str:
    """A factor to two decimals, rounded down: 2.996 reads 2.99x, not 3.00x beside an aim of 3x not met.

    :param factor: a ratio, > 0.
    """
    return f"{math.floor(factor * 100 + 1e-9) / 100:.2f}x"  # + 1e-9: 0.29 * 100 is 28.999...


def iqm_phrase(s: dict) -> str:
    """``"IQM x"``, or ``"IQM > x (censored)"`` where unsolved runs make the row's steps-to-solve IQM a lower bound.

    :param s: a row of :func:`~sb3_mac.experiments.comparison.summarise`.
    """
    if s.get("steps_bound"):
        return f"IQM > {s['steps'].value:,.0f} (censored)"
    return f"IQM {s['steps'].value:,.0f}"


def fewer_steps(ours: str, s_ours: dict, other: str, s_other: dict, other_as: str | None = None) -> str:
    """Which of two rows needs fewer env steps, and how many times fewer, on their steps-to-solve IQMs, as far as
    their unsolved runs let the factor be read: "at least" where only the slower row's IQM is a lower bound, "at
    most" where only the faster one's is, and no factor where both are (it would depend only on the budget).

    :param ours: one row's name.
    :param s_ours: its row of :func:`~sb3_mac.experiments.comparison.summarise`.
    :param other: the other row's name.
    :param s_other: that row.
    :param other_as: what to call ``other`` where it is the faster (default: its name).
    """
    factor = s_other["steps"].value / s_ours["steps"].value
    bound = ratio_bound(s_other.get("steps_bound", False), s_ours.get("steps_bound", False))
    if bound == "none":
        return f"{ours} and {other} both have unsolved runs that their IQMs count at the budget, so no factor is read"
    if factor >= 1:
        qualifier = {"exact": "", "lower": "at least ", "upper": "at most "}[bound]
        return f"{ours} needs {qualifier}{times(factor)} fewer env steps than {other}"
    qualifier = {"exact": "", "lower": "at most ", "upper": "at least "}[bound]
    return f"{other_as or other} needs {qualifier}{times(1 / factor)} fewer env steps than {ours}"


def cis_apart(a: Estimate, b: Estimate) -> bool:
    """Whether two estimates' CIs do not overlap.

    :param a: one estimate.
    :param b: the other.
    """
    return a.high < b.low or b.high < a.low


def complete(row: dict) -> bool:
    """Whether all the runs planned for a row of :func:`summarise` have finished.

    :param row: a row of :func:`~sb3_mac.experiments.comparison.summarise`.
    """
    return row["n"] >= row.get("planned", row["n"])


def _interval(estimate: Estimate, n: int, spec: str) -> str:
    """An estimate with its CI; with one run there is no spread to bootstrap, so no CI."""
    if n < 2:
        return f"{estimate.value:{spec}} (one run, no CI)"
    return f"{estimate.value:{spec}} [{estimate.low:{spec}}, {estimate.high:{spec}}]"


def steps_text(s: dict) -> str:
    """A row's steps-to-solve IQM with its CI; where unsolved runs (censored at the budget) move the IQM, only
    that it exceeds its value (``"> x"``: the runs that did not solve would have needed more).

    :param s: a row of :func:`~sb3_mac.experiments.comparison.summarise`.
    """
    if s.get("steps_bound"):
        return f"> {s['steps'].value:,.0f} (censored)"
    return _interval(s["steps"], s["n"], ",.0f")


def ratio_text(s: dict) -> str:
    """A row's ratio to the reference, read as a test: the ratio with its CI where both IQMs are exact; where
    only the row is censored the true ratio exceeds its CI's lower bound (``"> x"``), where only the reference is
    it stays below the upper one (``"< x"``), and where both are it bounds nothing.

    :param s: a row of :func:`~sb3_mac.experiments.comparison.summarise`.
    """
    ratio, n = s.get("ratio"), s["n"]
    if ratio is None or n < 2:
        return "-"
    return bounded_ratio(ratio, s.get("ratio_bound"), _interval(ratio, n, ".2f"))


def censored_ratio(numerator: dict, denominator: dict) -> Estimate:
    """IQM(numerator) / IQM(denominator) of two rows of :func:`~sb3_mac.experiments.comparison.summarise`, with
    the 95% CI that their unsolved runs cannot make too narrow (:func:`~sb3_mac.experiments.statistics.
    iqm_ratio_ci` with each row's ``steps_censored``).

    :param numerator: the numerator's row.
    :param denominator: the denominator's row.
    """
    return iqm_ratio_ci(
        numerator["steps_values"],
        denominator["steps_values"],
        0,
        numerator.get("steps_censored"),
        denominator.get("steps_censored"),
    )


def aim_met(s: dict, target: float) -> bool:
    """Whether a row's ratio to the reference (its IQM over the reference's) is at least ``target``, read on the
    ratio's 95% CI: its lower bound, which a censored row only makes more conservative; a censored reference
    can meet no aim (its own IQM is only a lower bound).

    :param s: a row of :func:`~sb3_mac.experiments.comparison.summarise`.
    :param target: the factor the aim asks for.
    """
    ratio = s.get("ratio")
    return ratio is not None and s.get("ratio_bound", "exact") in ("exact", "lower") and ratio.low >= target


def _km(s: dict) -> str:
    median = s.get("km_median", math.nan)
    shown = "beyond the budget" if median is None else ("≥ " if s.get("km_bound") else "") + f"{median:,.0f}"
    return f"{shown} / {s.get('restricted_mean', math.nan):,.0f}"


def updates_text(s: dict) -> str:
    """A row's updates per env step: the learner's own count where it keeps one (the tabular learners, FosterAC),
    else the stored transitions an off-policy learner samples per env step ("replay x"), else "-".

    :param s: a row of :func:`~sb3_mac.experiments.comparison.summarise`.
    """
    if s.get("updates") is not None:
        return f"{s['updates']:,.1f}"
    return f"replay {s['replay']:,.0f}" if s.get("replay") else "-"


def rule_text(s: dict) -> str:
    """A row's solve rule and, under the comparison's rule, its post-solve unlearning (runs unsolved at one of the
    checks after their first solve, of those that solved at some check).

    :param s: a row of :func:`~sb3_mac.experiments.comparison.summarise`.
    """
    if s.get("legacy", True):
        return "legacy (1 confirming check)"
    unlearned = s.get("unlearned")
    return "3 consecutive" + ("" if not unlearned else f"; {unlearned[0]}/{unlearned[1]}")


def table(summary: dict[str, dict], reference: str) -> str:
    """The comparison table of one env: a row per learner and row of the summary.

    :param summary: :func:`~sb3_mac.experiments.comparison.summarise`.
    :param reference: the row the ratios are taken to.
    """
    rows = [
        "| learner | row | runs solved (Wilson 95%) | steps-to-solve IQM [95% CI] "
        "| steps-to-solve Kaplan-Meier median / restricted mean "
        f"| ratio to {reference} [95% CI] | time-to-solve IQM [95% CI] (CPU s) | final error IQM [95% CI] "
        "| wall clock per run (median) | CPU per run (median, training only) "
        "| env-steps per CPU s (median, training only) | updates per env step (median) "
        "| solve rule; unlearned after solving |",
        "|---|---|---|---|---|---|---|---|---:|---:|---:|---:|---|",
    ]
    for name, s in summary.items():
        label, row = name.split(":")
        n = s["n"]
        finished = "" if complete(s) else f", of {s['planned']} planned: unfinished"
        rows.append(
            f"| {label} | {row} | {s['solved']}/{n} [{s['wilson'].low:.2f}, {s['wilson'].high:.2f}]{finished} "
            f"| {steps_text(s)} | {_km(s)} | {'-' if name == reference else ratio_text(s)} "
            f"| {_interval(s['time_to_solve'], n, '.1f')} "
            f"| {_interval(s['final'], n, '.3f')} | {s['wall_median']:.1f} s | {s.get('cpu_median', math.nan):.1f} s "
            f"| {s['fps_median']:,.0f} | {updates_text(s)} | {rule_text(s)} |"
        )
    return "\n".join(rows)


@dataclass(frozen=True)
class Aim:
    """An aim for the learners we ship: ``ours`` needs ``factor`` times fewer env steps than ``baseline``, read on
    the 95% CI of IQM(baseline) / IQM(ours), its lower bound (above ``factor`` where ``strict``, else at least it);
    with ``cpu``, also at less training CPU per run (median) than ``baseline``.

    :param ours: our row, ``<learner>:<row>``.
    :param baseline: the row it is set against.
    :param factor: the factor.
    :param strict: whether the lower bound must exceed ``factor`` (else reach it).
    :param cpu: whether ours must also take less CPU per run.
    """

    ours: str
    baseline: str
    factor: float
    strict: bool = False
    cpu: bool = False


#: The aims read at 20x20 and 21x21: FosterAC with the paper's settings against one-step Q-learning and Q(lambda)
#: (fewer env steps: the lower bound above 1), and FosterAC with planning against tuned DQN and against Dyna-Q at
#: the same n (at least 2x fewer, and less CPU per run than tuned DQN).
AIMS = (
    Aim("foster_ac_winner:defaults", "q_learning:tuned", 1.0, strict=True),
    Aim("foster_ac_winner:defaults", "q_lambda:tuned", 1.0, strict=True),
    *(
        Aim(f"foster_ac_planning_{n}:tuned", baseline, 2.0, cpu=baseline == "dqn:tuned")
        for n in (10, 100)
        for baseline in ("dqn:tuned", f"dyna_q_{n}:tuned")
    ),
)


def against_defaults(name: str, s: dict, default: dict, seen: TuningSeed | None, tuned_here: bool) -> str:
    """A tuned row set against its defaults, read on the 95% CI of IQM(defaults) / IQM(tuned) that unsolved runs
    cannot make too narrow (:func:`censored_ratio`): ahead (its lower bound above 1), behind (its upper bound below
    1) or not told apart (the CI holds 1). Behind, or behind on the IQMs, the
    line says why, with the tuning's evidence (its rescoring, where the defaults were a candidate, or the tuning
    seed's outcomes).

    :param name: the tuned row, ``<learner>:tuned``.
    :param s: its row of the summary.
    :param default: the learner's defaults row.
    :param seen: the tuned row's outcome in its tuning (None: not known).
    :param tuned_here: whether its config was tuned on this grid.
    """
    label = name.split(":")[0]
    if min(s["n"], default["n"]) < 2:
        return f"- {label}: tuned against defaults: not read (a row has fewer than 2 runs, so no CI)."
    head = f"- {label}: tuned against defaults, IQM(defaults) / IQM(tuned) = "
    ratio = censored_ratio(default, s)
    bound = ratio_bound(default["steps_bound"], s["steps_bound"])
    shown = bounded_ratio(ratio, bound, _interval(ratio, min(s["n"], default["n"]), ".2f"))
    # the CI holds whatever the unsolved runs' true values are (censored_ratio), so it is read as it is
    if ratio.low > 1:
        verdict = "the tuned row is ahead of its defaults"
    elif ratio.high < 1:
        verdict = "the tuned row is behind its defaults"
    elif bound == "none":
        verdict = "both rows have unsolved runs that move their IQMs, so the ratio tells them apart in neither way"
    else:
        widened = " (the unsolved runs widen it)" if s["solved"] < s["n"] or default["solved"] < default["n"] else ""
        verdict = f"the CI holds 1{widened}: the tuned row is not told apart from its defaults"
    text = f"{head}{shown}: {verdict}."
    unfinished = [
        f"{r['n']} of {r['planned']} runs of {label}:{which}"
        for which, r in (("tuned", s), ("defaults", default))
        if not complete(r)
    ]
    if unfinished:
        text += f" Provisional: {' and '.join(unfinished)} have finished."
    if s["steps"].value <= default["steps"].value:
        return text
    cause = (
        "its tuning has not found a config that beats the defaults on this env (docs/tuning_results.md gives its "
        "trials)"
        if tuned_here
        else "its config was tuned on another size of this env and does not carry over to this one (the section of "
        "the tuning size compares the two rows there)"
    )
    text += f" It needs more env steps ({s['steps'].value:,.0f} against {default['steps'].value:,.0f}): {cause}."
    cap = LEARNERS[label].tuning_protocol.cap
    if default["steps"].value > cap:
        text += (
            f" The defaults need more env steps than a tuning trial has ({cap:,}), so no trial could show a config "
            "that solves as late as they do; where no trial solved, the tuned config is the trial that came closest "
            "within the cap."
        )
    if seen is not None and seen.rescored is not None:
        scored = ", ".join(f"{which}: {value:,.0f}" for which, value in seen.candidates)
        text += (
            f" In the rescoring (fresh seeds, the full budget) the candidates' IQMs were {scored}; the lowest was "
            "chosen."
        )
    elif seen is not None and seen.defaults_run:
        envs = LEARNERS[label].n_envs
        where = f" (on its {envs} envs; the defaults row has 1)" if envs > 1 else ""
        text += (
            f" On the tuning seed ({TUNING_SEED}) the tuned config {solved_in(seen.chosen, cap)} and the "
            f"defaults{where} {solved_in(seen.defaults, cap)}; a config is chosen on that one seed, and the "
            "defaults replace the best trial only where they score lower there."
        )
    return text


def aim_outcome(summary: dict[str, dict], aim: Aim) -> tuple[bool | None, str]:
    """Whether ``aim`` is met on this env's rows (None: not readable here), and the line that says so.

    :param summary: :func:`~sb3_mac.experiments.comparison.summarise`.
    :param aim: the aim.
    """
    than = "more than" if aim.strict else "at least"
    head = f"{aim.ours} needs {than} {aim.factor:g}x fewer env steps than {aim.baseline}"
    head += " at less CPU per run" if aim.cpu else ""
    ours, base = summary.get(aim.ours), summary.get(aim.baseline)
    missing = [name for name, row in ((aim.ours, ours), (aim.baseline, base)) if row is None or not complete(row)]
    if missing:
        return None, f"- Aim: {head}: not read here ({', '.join(missing)} not run, or unfinished)."
    if ours.get("legacy", True) or base.get("legacy", True):
        why = "a row ran under the legacy rule; the aims are read on rows rerun under the comparison's rule"
        return None, f"- Aim: {head}: not read here ({why})."
    if min(base["n"], ours["n"]) < 2:
        return None, f"- Aim: {head}: not read here (a row has fewer than 2 runs, so no CI)."
    ratio = censored_ratio(base, ours)
    bound = ratio_bound(base["steps_bound"], ours["steps_bound"])
    shown = bounded_ratio(ratio, bound, _interval(ratio, min(base["n"], ours["n"]), ".2f"))
    low_ok = ratio.low > aim.factor if aim.strict else ratio.low >= aim.factor
    met = bound in ("exact", "lower") and low_ok
    cpu = ""
    if aim.cpu:
        # less CPU per run: the CI of median(ours) / median(baseline), its upper bound below 1
        cpu_ratio = median_ratio_ci(ours["cpu_values"], base["cpu_values"])
        met = met and cpu_ratio.high < 1
        cpu = (
            f"; CPU per run (median) {ours['cpu_median']:,.1f} s against {base['cpu_median']:,.1f} s, a ratio of "
            f"{cpu_ratio.value:.2f} [{cpu_ratio.low:.2f}, {cpu_ratio.high:.2f}] (the aim: its CI's upper bound below 1)"
        )
    return (
        met,
        f"- Aim: {head}: IQM({aim.baseline}) / IQM({aim.ours}) = {shown}{cpu}: **{'met' if met else 'not met'}**.",
    )


def aims_text(summary: dict[str, dict]) -> str:
    """The aims (:data:`AIMS`) on this env's rows, a line each.

    :param summary: :func:`~sb3_mac.experiments.comparison.summarise`.
    """
    return "\n".join(aim_outcome(summary, aim)[1] for aim in AIMS)


def solved_in(steps: int | None, cap: int) -> str:
    """A tuning-seed outcome in words.

    :param steps: the steps-to-solve on the tuning seed (None: not solved within the cap).
    :param cap: the env-step cap of the study's trials.
    """
    return f"solved in {steps:,} env steps" if steps else f"did not solve within {cap:,}"


def verdicts(
    summary: dict[str, dict], reference: str, tuning: dict[str, TuningSeed] | None = None, tuned_here: bool = True
) -> str:
    """What the table shows: FosterAC against the best tuned baseline, and each tuned row against its defaults
    (with, from ``tuning``, how the two did on the tuning seed, where the choice between them was made).

    :param tuned_here: whether the tuned configs were tuned on this grid; elsewhere they are reused, and a tuned
        row behind its defaults says that the config does not carry over to this size.
    :param summary: :func:`~sb3_mac.experiments.comparison.summarise`.
    :param reference: the FosterAC row the aim is read on.
    :param tuning: each tuned row's outcome on the tuning seed
        (:func:`~sb3_mac.experiments.comparison.tuning_seed_steps`).
    """
    lines = []
    tuned = {n: s for n, s in summary.items() if n.endswith(":tuned") and not is_foster_ac(n)}
    baselines = {n: s for n, s in tuned.items() if complete(s)}  # a row half run would stand for its fastest runs
    if reference in summary and baselines:
        ours = summary[reference]
        best_name, best = min(baselines.items(), key=lambda item: item[1]["steps"].value)
        met = aim_met(best, AIM_FACTOR)
        lead = f"{fewer_steps(reference, ours, best_name, best, other_as='it')} ({reference}'s {iqm_phrase(ours)})"
        line = (
            f"- The best tuned baseline is {best_name} (steps-to-solve {iqm_phrase(best)}); {lead}; "
            f"the ratio of its IQM to {reference}'s is {ratio_text(best)}. The earlier documents' aim (that ratio at "
            f"least {AIM_FACTOR:g}x, read on its 95% CI's lower bound; the aims now read are listed below) is "
            f"{'met' if met else 'not met'} here."
        )
        for name, s in ((best_name, best), (reference, ours)):
            if s["solved"] < s["n"]:
                line += (
                    f" {name}'s IQM is a lower bound: {s['n'] - s['solved']} of its runs did not solve."
                    if s.get("steps_bound", True)
                    else f" {s['n'] - s['solved']} of {name}'s runs did not solve; they are among those the IQM "
                    "trims, so it is exact."
                )
        if not complete(ours):
            line += f" Provisional: {reference} has {ours['n']} of its {ours['planned']} runs finished."
        line += (
            f" In training CPU time, {reference} solves in {ours['time_to_solve'].value:.1f} s (IQM) against "
            f"{best_name}'s {best['time_to_solve'].value:.1f} s."
        )
        lines.append(line)
        if not met:
            lines.append(gap(reference, ours, best_name, best, (tuning or {}).get(reference)))
        lines += fewest_steps_line(summary, reference, best_name, best)
    for name, s in tuned.items():
        if not complete(s):
            lines.append(
                f"- {name} is left out of the best tuned baseline until all its runs have finished ({s['n']} of "
                f"{s['planned']}; IQM so far {s['steps'].value:,.0f}): the runs still to finish may be its slowest."
            )
    for name, s in summary.items():
        label, row = name.split(":")
        default = summary.get(row_name(label, "defaults"))
        if row == "tuned" and default is not None:
            lines.append(against_defaults(name, s, default, (tuning or {}).get(name), tuned_here))
    return "\n".join(lines)


def fewest_steps_line(summary: dict[str, dict], reference: str, best_name: str, best: dict) -> list[str]:
    """When another FosterAC row than the reference has the lowest steps-to-solve IQM, a line that says how it
    stands against the best tuned baseline; the aim stays read on the reference, the row fixed before the runs.

    :param summary: :func:`~sb3_mac.experiments.comparison.summarise`.
    :param reference: the FosterAC row the aim is read on.
    :param best_name: the best tuned baseline.
    :param best: its row of the summary.
    """
    ours = {n: s for n, s in summary.items() if is_foster_ac(n) and complete(s)}
    if not ours:
        return []
    fewest_name, fewest = min(ours.items(), key=lambda item: item[1]["steps"].value)
    if fewest_name == reference or fewest["steps"].value >= summary[reference]["steps"].value:
        return []
    apart = cis_apart(fewest["steps"], best["steps"])
    against = fewer_steps("it", fewest, best_name, best)
    return [
        f"- Of the FosterAC rows, {fewest_name} needs the fewest env steps here ({iqm_phrase(fewest)} "
        f"[{fewest['steps'].low:,.0f}, {fewest['steps'].high:,.0f}]): {against}, "
        f"{'with CIs that do not overlap' if apart else 'with overlapping CIs'}. The aim is read on {reference}, "
        "the row chosen before the runs; picking the best of the FosterAC rows after them would favour FosterAC."
    ]


def gap(reference: str, ours: dict, best_name: str, best: dict, tuned: TuningSeed | None) -> str:
    """What would close the gap to the aim: the IQM the reference would need, and what the table shows of
    why it is not there (the best baseline's sample reuse; the reference's tuning seed against its IQM).

    :param reference: the FosterAC row the aim is read on.
    :param ours: its row of the summary.
    :param best_name: the best tuned baseline.
    :param best: its row of the summary.
    :param tuned: the reference's outcome in its tuning (None: not known): read against its rescored IQM where its
        study was rescored, else against its steps-to-solve on the tuning seed.
    """
    need = best["steps"].value / AIM_FACTOR
    if ours.get("steps_bound"):
        text = (
            f"- What would close the gap: {reference} itself has runs that did not solve within the budget, so its "
            "IQM is only a lower bound and no ratio to it can meet the aim; it would have to solve in more of its runs."
        )
    elif ours["steps"].value > need:
        text = (
            f"- What would close the gap: {reference}'s steps-to-solve IQM would have to fall to {need:,.0f} "
            f"({ours['steps'].value / need:.1f}x fewer env steps than its {ours['steps'].value:,.0f}), with the "
            f"ratio's CI above {AIM_FACTOR:g}x."
        )
    else:
        low = best["ratio"].low if best.get("ratio") is not None else math.nan
        text = (
            f"- What would close the gap: the IQMs are {AIM_FACTOR:g}x apart already, but the ratio's 95% CI reaches "
            f"down to {low:.2f}; more seeds narrow it."
        )
    if best.get("replay"):
        text += (
            f" {best_name} samples {best['replay']:,.0f} stored transitions from its replay buffer per env step "
            "(batch_size x gradient_steps / train_freq), where FosterAC makes one online update per env step, as "
            "in the paper: reuse of experience, which FosterAC does not have, is what buys those env steps; "
            "FosterAC's own planning option (its foster_ac_planning rows) is measured apart, as it is not the paper's "
            "learner."
        )
    if tuned is not None and tuned.rescored is not None and ours["steps"].value >= 2 * tuned.rescored[0]:
        text += (
            f" The tuning leaves room too: {reference}'s tuned config had an IQM of {tuned.rescored[0]:,.0f} env steps "
            f"on the rescoring's fresh seeds, {ours['steps'].value / tuned.rescored[0]:.1f}x fewer than here: its "
            "choice carries over poorly to these seeds."
        )
    elif tuned is not None and tuned.rescored is None and tuned.chosen and ours["steps"].value >= 2 * tuned.chosen:
        text += (
            f" The tuning leaves room too: {reference}'s tuned config solved its tuning seed ({TUNING_SEED}) in "
            f"{tuned.chosen:,} env steps, {ours['steps'].value / tuned.chosen:.1f}x fewer than its IQM here; scoring "
            "every trial over several seeds, for every learner alike, would choose configs for the env rather than "
            "for one seed."
        )
    return text


def tuning_seed_table(summary: dict[str, dict], tuning_steps: dict[str, TuningSeed]) -> str:
    """The tuned rows' scores in their tuning beside their IQM on the comparison's seeds, and how many times the
    one the other is: a large factor means the config fits the seeds it was chosen on, not the env. A row's
    tuning score is what chose it: the IQM of its rescoring runs (fresh seeds, the full budget) where its study was
    rescored, else its steps-to-solve on the tuning seed. Above :data:`SEED_GAP_SHOWN`, the study's best trials
    (and its rescored candidates) are listed under the table.

    :param summary: :func:`~sb3_mac.experiments.comparison.summarise`.
    :param tuning_steps: :func:`~sb3_mac.experiments.comparison.tuning_seed_steps`.
    """
    far: list[str] = []
    rows = [
        f"| tuned row | steps-to-solve on the tuning seed ({TUNING_SEED}) | rescored IQM (fresh seeds, solved) "
        "| IQM on these seeds | IQM / tuning score |",
        "|---|---:|---:|---:|---:|",
    ]
    for name, outcome in tuning_steps.items():
        if name not in summary:
            continue
        steps, iqm, score = outcome.chosen, summary[name]["steps"].value, outcome.score
        cap = LEARNERS[name.split(":")[0]].tuning_protocol.cap
        tuned = f"{steps:,}" if steps else f"unsolved within {cap:,}"
        rescored = "not rescored"
        if outcome.rescored is not None:
            value, solved, runs = outcome.rescored
            rescored = f"{value:,.0f} ({solved}/{runs})"
        factor = f"{iqm / score:.1f}x" if score else "-"
        rows.append(f"| {name} | {tuned} | {rescored} | {iqm:,.0f} | {factor} |")
        if score and iqm / score > SEED_GAP_SHOWN and (outcome.trials or outcome.candidates):
            shown = ", ".join(f"trial {number}: {value:,.0f}" for number, value in outcome.trials)
            text = f"- {name}: its IQM is {iqm / score:.1f}x its tuning score; its study's best trials: {shown}"
            if outcome.candidates:
                text += "; rescored: " + ", ".join(f"{which}: {value:,.0f}" for which, value in outcome.candidates)
            far.append(text + ".")
    if len(rows) <= 2:
        return ""
    return "\n".join(rows) + ("\n\n" + "\n".join(far) if far else "")


def plot_section(groups: dict[str, list[RunResult]], budget: int, tag: str, title: str, folder: Path) -> list[Path]:
    """Learning curves and performance profiles of one env, with a log env-step axis.

    :param groups: ``<learner>:<row>`` -> its runs.
    :param budget: the env-step budget (the curves of runs stopped once solved are carried on to it).
    :param tag: the figures' file-name tag.
    :param title: the figures' title.
    :param folder: where the PNGs go.
    :return: the two PNGs written.
    """
    from sb3_mac.plotting import plot_learning_curves, plot_performance_profiles

    curves_path, profile_path = folder / f"comparison_{tag}.png", folder / f"comparison_{tag}_profile.png"
    runs = {name: extended_curves(group, budget) for name, group in groups.items()}
    bands = learning_curve_bands(runs)
    plot_learning_curves(runs, bands, curves_path, title, budget=budget, log_steps=True, first_step=EVAL_FREQ)
    steps = {name: [r.steps_to_solve for r in group] for name, group in groups.items()}
    profiles, solved = profile_bands(steps, np.geomspace(EVAL_FREQ, budget, 101))
    plot_performance_profiles(profiles, solved, profile_path, f"Performance profiles, {title}", log_x=True)
    return [curves_path, profile_path]


def scaling_section(
    specs: list[RunSpec],
    outcome: Outcome,
    budget: int,
    figure_folder: Path | None,
    largest: Sequence[RunSpec] = (),
) -> str:
    """The scaling table of exponents and its log-log plot (:mod:`sb3_mac.experiments.scaling`).

    :param specs: the scaling section's runs.
    :param outcome: the finished runs.
    :param budget: the env-step budget.
    :param figure_folder: where its plot goes (None: no plot).
    :param largest: the comparison section's runs at the largest grids (its verdict rows' 10 seeds there): the
        ratios at the largest grid read them with the scaling runs, every FosterAC row against tuned DQN.
    """
    table_text, panels = exponent_table(specs, outcome, budget)
    lines = [
        table_text,
        "The IQM per size (over the runs finished so far); a fit takes the sizes whose runs have all finished, "
        f"at least {FIT_SOLVED_SHARE:.0%} of them solved:\n\n" + size_table(specs, outcome, budget),
    ]
    lines.append(
        "Local slopes, from each size to the next (the slope of log IQM against log nodes between the two), so that "
        "where a row's growth bends reads off without choosing the sizes a fit takes:\n\n"
        + local_slopes_table(specs, outcome, budget)
    )
    ratios = largest_size_ratios(list(dict.fromkeys([*specs, *largest])), outcome, budget)
    if ratios:
        lines.append(
            "The aim at the largest grid: FosterAC's rows against tuned DQN (the best baseline at 20x20 and 21x21), "
            "the ratio of DQN's steps-to-solve IQM to the row's with its 95% CI (a ratio above 1: FosterAC needs "
            "fewer env steps there):\n\n" + "\n".join(ratios)
        )
    verdicts = exponent_verdicts(specs, outcome, budget)
    if verdicts:
        lines.append(
            "The exponents of each pair (the earlier aim, FosterAC's exponent at most every baseline's, cannot be met "
            "as posed: an MLP over the normalised (x, y) generalises across the grid, fixed-width place cells must "
            "visit every node, and a fit depends on the sizes it takes; the ratio at the largest grid above replaces "
            "it). Each pair below is fitted "
            "again over the sizes both rows resolve (in both fits, and both IQMs above the first check, from above the "
            "largest size in both fits where one of them is at the first check), so that both "
            "exponents describe the same grids and neither is flattened by sizes solved at the first check. Each pair "
            "also gives the CI of the difference of its two exponents (both rows' runs resampled, within each size): "
            "where it lies above or below 0 the two differ at the 95% level, which the overlap of their own CIs "
            "does not tell.\n\n" + verdicts
        )
    if figure_folder is not None and all(panels.values()):
        from sb3_mac.plotting import plot_scaling

        plot_scaling(panels, figure_folder / "comparison_scaling.png", "Scaling with the grid")
        lines.append("![scaling](comparison_scaling.png)")
    return "\n\n".join(lines)


def widths_section(widths: list[RunSpec], reference: list[RunSpec], outcome: Outcome, budget: int, seeds: int) -> str:
    """The place-cell widths study (:mod:`sb3_mac.experiments.widths`), read as the scaling section is.

    :param widths: the widths study's runs.
    :param reference: the shipped and baseline rows it is read with.
    :param outcome: the finished runs.
    :param budget: the env-step budget.
    :param seeds: seeds per size.
    """
    envs = sorted({spec.env_id for spec in widths})
    shipped = {s.env_id: dict(s.hyperparams).get("policy_kwargs") for s in reference if s.label == WIDTHS_ROW}
    shown = "; ".join(
        f"{env_id}: {', '.join(map(str, WIDER_CELLS[env_id]))}, where the shipped config has `{shipped.get(env_id)}`"
        for env_id in envs
    )
    lines = [
        "## Place-cell width and scaling (a sensitivity study)\n\n"
        f"The shipped config ({WIDTHS_ROW}) with its place cells' sigma set wider ({shown}; sigma in node "
        "spacings, (pan, tilt) where two), on the "
        f"scaling grids, {seeds} seeds per size, the comparison's budget and solve rule. **This study was chosen "
        "after the scaling runs were seen**, so it does not count for the exponent target above: it measures how "
        "much of FosterAC's exponent is the width of its cells, that is, what a width chosen for scale would buy.",
        exponent_table(widths, outcome, budget)[0],
        "The IQM per size:\n\n" + size_table(widths + reference, outcome, budget),
    ]
    wider = sorted({spec.label for spec in widths})  # the shipped row's verdict is the scaling section's
    verdicts = exponent_verdicts(widths + reference, outcome, budget, rows=wider, post_hoc=True)
    if verdicts:
        lines.append(
            "Each width's exponent against the baselines', fitted again over the sizes both rows resolve, as in the "
            "scaling section:\n\n" + verdicts
        )
    return "\n\n".join(lines) + "\n"


@dataclass(frozen=True)
class ReportContext:
    """How the runs of a report were made, and where its files go.

    :param command: the command line the report says it was generated by.
    :param workers: the worker processes of the invocation.
    :param log_folder: the runs' folders.
    :param record: the committed record of finished runs (None: none kept, as in ``--quick``).
    :param figures: the folder of the report's figures (None: no figures).
    :param root: the repository: paths in the report are relative to it, and its ``zoo_configs/optuna/`` holds
        the tuning's storage.
    """

    command: str
    workers: int
    log_folder: Path
    record: RunRecord | None = None
    figures: Path | None = None
    root: Path = Path(".")


def env_section(
    settings: ComparisonSettings, env_id: str, grid: tuple[int, int], outcome: Outcome, context: ReportContext
) -> str | None:
    """The comparison's section of one env and grid: its table, verdicts, tuning-seed table and figures.

    :param settings: the comparison.
    :param env_id: the env.
    :param grid: its grid.
    :param outcome: the runs.
    :param context: where the figures go, and the repository.
    :return: the markdown; None when no run of the env has finished.
    """
    reference, budget = settings.reference, settings.budget
    results = [r for r in outcome.results if r.spec.env_id == env_id and r.spec.grid == grid]
    seeds = {row_name(label, row): row_seeds(settings, label, row, grid) for label, row in settings.pairs}
    groups = {n: [r for r in results if r.spec.label == n and r.spec.seed < seeds[n]] for n in seeds}
    groups = {n: runs for n, runs in groups.items() if runs}
    if not groups:
        return None
    summary = summarise(groups, budget, reference, planned=seeds)
    text = f"## {env_id} {grid[0]}x{grid[1]}\n\n{table(summary, reference)}\n\n"
    tuning = tuning_seed_steps(list(groups), env_id, grid, context.root / TUNING_STORAGE)
    text += verdicts(summary, reference, tuning, tuned_here=grid in MAIN_GRIDS) + "\n"
    if grid in MAIN_GRIDS:  # the aims are read at 20x20 and 21x21 only
        text += "\n" + aims_text(summary) + "\n"
    seed_gap = tuning_seed_table(summary, tuning)
    if seed_gap:
        text += (
            f"\nEach tuned config was chosen in its tuning: by its steps-to-solve on one seed ({TUNING_SEED}, one "
            "training per trial) and, where its study was rescored, by the IQM of its runs on fresh seeds at the "
            "full budget (docs/tuning.md). Its IQM on the comparison's seeds, set against the score that chose it, "
            "shows how well the choice carries over to other seeds.\n\n" + seed_gap + "\n"
        )
    if context.figures is not None:
        tag = f"{env_id}_{grid[0]}x{grid[1]}"
        paths = plot_section(groups, budget, tag, f"{env_id} {grid[0]}x{grid[1]}", context.figures)
        text += "\n" + "\n\n".join(f"![{p.stem}]({p.name})" for p in paths) + "\n"
    return text


def report_sections(settings: ComparisonSettings, plan: Plan, outcome: Outcome, context: ReportContext) -> list[str]:
    """The report's sections, in :data:`~sb3_mac.experiments.comparison.SECTIONS` order.

    :param settings: the comparison.
    :param plan: its runs.
    :param outcome: the finished runs.
    :param context: where the figures go, and the repository.
    """
    sections = []
    budget, chosen = settings.budget, settings.sections
    if "comparison" in chosen:
        for env_id, grid in plan.tasks:
            text = env_section(settings, env_id, grid, outcome, context)
            if text is not None:
                sections.append(text)
    if "scaling" in chosen:
        sections.append(
            "## Scaling with the grid\n\n"
            f"Rows: {', '.join(settings.scaling_rows)}. A `shipped` row is the config `python -m sb3_mac.train` "
            "takes with no `-conf` (`zoo_configs/<algo>.yml`); FosterAC's is set by hand for every grid size, where "
            "its `tuned` rows were tuned on one size each. "
            f"{settings.seeds_elsewhere} seeds per size, the comparison's budget and solve rule; the exponent is the "
            "slope of log IQM against log nodes, its CI rliable's stratified bootstrap over the runs of each size, "
            "fitted over the sizes whose runs have all finished, "
            f"at least {FIT_SOLVED_SHARE:.0%} of them solved (an unsolved run there "
            "counts as the fewest env steps it could still have solved at). Steps-to-solve is resolved to the check "
            "schedule: a run solved at the first check "
            f"({LEGACY_RULE.eval_freq:,} env steps under the legacy rule) may have solved earlier, which flattens a "
            "fit that includes such sizes.\n\n"
            + scaling_section(
                plan.scaling,
                outcome,
                budget,
                context.figures,
                [spec for spec in plan.specs if spec.grid in VERDICT_ONLY_GRIDS and spec not in plan.scaling],
            )
            + "\n"
        )
    if "traces" in chosen and plan.traces:
        where = ", ".join(f"{env_id} {grid[0]}x{grid[1]}" for env_id, grid in plan.traced)
        sections.append(
            "## Eligibility traces\n\n"
            f"FosterAC in winner mode, the paper's settings with gamma set to {', '.join(map(str, TRACES_GAMMAS))} "
            f"and trace_decay (lambda) to 0 and {', '.join(map(str, TRACES_LAMBDAS))}, on {where}; "
            f"{settings.traces_seeds} seeds per pair, the comparison's budget and the legacy solve rule. The aim: "
            f"at one gamma, traces cut the median steps-to-solve by >= {TRACES_AIM}x. An unsolved run counts as the "
            "fewest env steps it could still have solved at. "
            "The ratio's CI is rliable's bootstrap over the seeds of both rows.\n\n"
            + traces_table(plan.traces, outcome, budget)
            + "\n"
        )
    if "widths" in chosen and plan.widths:
        sections.append(widths_section(plan.widths, plan.widths_reference, outcome, budget, settings.seeds_elsewhere))
    return sections


def left_out(settings: ComparisonSettings) -> list[str]:
    """What a partial run leaves out of the whole comparison, in words (empty for the whole comparison).

    :param settings: the comparison.
    """
    scaling_run = "scaling" in settings.sections  # what it leaves out of the scaling section, when it has one
    return [
        f"{what}: {', '.join(sorted(set(full) - set(chosen)))}"
        for what, full, chosen in (
            ("learners", LEARNERS, settings.learners),
            ("rows", COMPARED_ROWS, settings.rows),
            ("envs", ENVS, settings.envs),
            ("sections", SECTIONS, settings.sections),
            ("scaling rows", SCALING_ROWS, settings.scaling_rows if scaling_run else SCALING_ROWS),
            ("scaling grids", ALL_SCALING_GRIDS, settings.scaling_grids if scaling_run else ALL_SCALING_GRIDS),
        )
        if set(full) - set(chosen)
    ]


def comparison_report(settings: ComparisonSettings, plan: Plan, outcome: Outcome, context: ReportContext) -> str:
    """The whole document: how every run was made and read, then :func:`report_sections`, then failed runs.

    :param settings: the comparison.
    :param plan: its runs (its :attr:`~sb3_mac.experiments.comparison.Plan.missing` are named).
    :param outcome: the finished runs.
    :param context: the invocation, and where the figures go.
    """
    root, record = context.root, context.record
    with bootstrap_cache(None if record is None else record.path.parent / BOOTSTRAP_CACHE):  # CIs read back
        sections = report_sections(settings, plan, outcome, context)
    omitted = left_out(settings)
    partial = (
        f"**A partial run**, which leaves out {'; '.join(omitted)}. The whole comparison is "
        "`python scripts/compare.py`.\n"
        if omitted and not settings.quick
        else ""
    )
    failed = "\n".join(f"- {f.spec.name}: {f.message} (log: `{display_path(f.log, root)}`)" for f in outcome.failures)
    worker_minutes = sum(r.wall_clock for r in outcome.results) / 60
    kept = (
        f"each run's result (spec, evaluation curve, steps- and time-to-solve) is kept in "
        f"`{display_path(record.path, root)}`, from which this report can be regenerated anywhere."
        if record is not None
        else ""
    )
    made_with = code_versions(outcome.results)
    workers, missing = context.workers, plan.missing
    return f"""# FosterAC against SB3 baselines, default and tuned

Generated by `{context.command}` (do not edit by hand).
{partial}
Every run: {settings.budget:,} env steps at most, the exhaustive error (every non-goal start, greedy) checked on
its solve rule's schedule, stopping once solved; its steps-to-solve and time-to-solve are those of the solving
check. The rows a verdict reads (FosterAC's, the tabular learners', tuned DQN and tuned PPO, and DQN's and PPO's
defaults on the tuning grids, where their tuned rows are read against them) run under the comparison's rule:
{COMPARISON_RULE.describe()}. The other rows are legacy rows, as they were recorded (the
table's last column says which): {LEGACY_RULE.describe()}.
A check past the budget (PPO and A2C end their last rollout a little beyond it) neither solves nor confirms.
An unsolved run is censored: it counts as the fewest env steps at which it could still have solved by its rule
(its first check within the budget that too few checks follow to confirm a solve: 295,726 of a budget of 300,000
under the comparison's rule), and its whole training time. Where
censored runs fall inside the IQM's middle half, the IQM is only a lower bound and prints "> x", and a ratio
over it prints "> x" (the lower bound of its CI) or, over a censored reference, "< x"; the Kaplan-Meier median
(the fewest steps at which its curve is at most one half; "≥ x" where exactly half the runs solved and none after,
so that the median is bounded only from below) and the restricted mean (steps capped at the budget) stand
beside it. IQMs and their 95% CIs are rliable's
(stratified bootstrap over seeds); the ratio column divides a row's steps-to-solve IQM by {settings.reference}'s,
and an aim reads the ratio's CI, its lower bound. Every CI counts the censored runs of the row where they would
widen it at +inf in each bootstrap resample, so it holds whatever their true values are (a row of ours with an
unsolved run can meet an aim only where the resamples seldom put that run inside the IQM's middle half).
Seeds: {settings.seeds} on 20x20 and 21x21, {settings.seeds_elsewhere} elsewhere. Rows: `defaults` is the
algorithm's constructor defaults (SB3's; the paper's for FosterAC) on one env, with only what defines the
learner (the place-cell extractor; FosterAC's mode); `tuned` is its entry in `zoo_configs/`
(docs/tuning_results.md), tuned on CameraGrid-v0 20x20 and NavigationGrid-v0 21x21 with 8 envs for PPO
and A2C (1 otherwise) and reused at the other sizes. Time-to-solve and env-steps per second count training only, not
the evaluations nor the TensorBoard pictures FosterAC and the tabular learners draw (runs made before that was
left out count them), in CPU seconds of the run's process: every run trains on one thread, so on an idle
core that is its wall clock. It grows far less than the wall clock when runs share the machine, but it
does grow with the contention for caches and memory: the same runs, with the same steps-to-solve, can take
several times as long in CPU time on a busier machine. Steps-to-solve are exact and repeat bit for bit;
read CPU times as ratios between rows, which ran side by side under the same load.

{len(outcome.results)} runs; {outcome.executed} run by this invocation in {outcome.wall_clock / 60:.1f} min
on {workers} worker(s){f", {outcome.reused} reused from earlier invocations" if outcome.reused else ""}.
All runs together took {worker_minutes:.0f} worker-minutes (about {worker_minutes / max(workers, 1):.0f} min
of wall clock on {workers} worker(s); a run's wall clock grows with the load of the machine it ran on, its
CPU time far less). Logs and models: `{display_path(context.log_folder, root)}`, on the machine that trained them;
{kept}
The code they were made with (the commit, `+dirty` if it had uncommitted changes): {made_with}.
{full_run_time(outcome.results, len(plan.specs)) if not omitted and not settings.quick else ""}
{round_costs(outcome.results, plan.specs) if not settings.quick else ""}
{"Not in this document: " + "; ".join(missing) + "." if missing else ""}

{chr(10).join(sections)}
Failed runs: {failed or "none"}
"""
