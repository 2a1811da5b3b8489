"""Finished runs made up for the tests of the reports that read them."""

from __future__ import annotations

from sb3_mac.experiments import RunResult


def fake_result(spec, steps: int | None, seconds: float = 1.0) -> RunResult:
    """A finished run that solved at ``steps`` (None: unsolved at the budget) after ``seconds`` of training."""
    end = steps or spec.n_timesteps
    return RunResult(
        spec=spec,
        steps_to_solve=steps,
        wall_clock_to_solve=seconds if steps else None,
        timesteps=(end,),
        error=(0.0 if steps else 0.4,),
        success_rate=(1.0 if steps else 0.5,),
        train_wall_clock=(seconds,),
        num_timesteps=end,
        wall_clock=seconds,
        train_cpu_time=(seconds,),
        cpu_time_to_solve=seconds if steps else None,
        code_key=spec.code_key,  # made by this code, as the runner records it
    )
