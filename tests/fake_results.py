"""Finished runs made up for the tests of the reports that read them, and the tiny run spec the runner's tests train."""

from __future__ import annotations

from sb3_mac.experiments import RunResult, RunSpec


def tiny(**changes) -> RunSpec:
    """A FosterAC run on CameraGrid-v0 3x3, 1,500 env steps, a check every 100 (seconds to train), with ``changes``."""
    fields = dict(
        algo="foster_ac", env_id="CameraGrid-v0", seed=0, n_timesteps=1500, env_kwargs={"grid": [3, 3]},
        config="defaults", eval_freq=100,
    )  # fmt: skip
    return RunSpec(**{**fields, **changes})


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
