"""The paper's remedy for a unit that does not fit a robot, measured as a robot trial of kind ``"finetune"``: the
navigation unit fine-tuned on RobotNavigation-v0 (:func:`fine_tune`).

It trains, so it reaches the experiment runner; the other kinds of trial do not.
:func:`~sb3_mac.experiments.robot_trials.run_trial` runs it by name
(:data:`~sb3_mac.experiments.robot_trials.KIND_MODULES`), and only a fine-tuning trial's code key holds this
module's import closure (:func:`~sb3_mac.experiments.robot_trials.trial_code_key`).
"""

from __future__ import annotations

import time
from typing import Any

from sb3_mac.experiments.robot_trials import TrialSpec, approach_measurements, default_factory, load_unit
from sb3_mac.mac.robot import RobotFactory, Start


def fine_tune(spec: TrialSpec, make_robot: RobotFactory | None = None) -> dict[str, Any]:
    """The paper's remedy, measured: the navigation unit's wrong-move Error on RobotNavigation-v0 over its
    start states, for the grid unit, the grid unit fine-tuned for ``steps`` on the robot env, and a unit
    trained from scratch on the robot env for the same steps (seeded); then the grid and the tuned unit in the
    MAC controller from the spec's orientations (greedy, the spec's seed).

    :param spec: a ``"finetune"`` trial.
    :param make_robot: makes the robot of each MAC run; default the profile's robot in its simulator. Every robot
        and env made here is closed before it returns (a MuJoCo robot's renderer).
    """
    from sb3_mac.experiments.robot_envs import RobotNavigationEnv, robot_error
    from sb3_mac.experiments.runner import RunSpec
    from sb3_mac.experiments.simulators import close_robot
    from sb3_mac.experiments.unit_training import ENV_IDS, algorithm
    from sb3_mac.mac import MACController

    settings = spec.fine_tune
    if settings is None:
        raise ValueError(f"expected a 'finetune' trial, got kind {spec.kind!r}")
    make_robot = make_robot or default_factory(spec)
    navigation = spec.navigation
    cls = algorithm(navigation.algo)
    grid, steps, seed = navigation.grid, settings.steps, int(spec.start.seed)
    starts = None if settings.starts is None else [list(s) for s in settings.starts]
    made: list[RobotNavigationEnv] = []

    def env() -> RobotNavigationEnv:
        made.append(
            RobotNavigationEnv(
                spec.profile,
                grid=grid,
                camera_grid=spec.camera.grid,
                max_moves=settings.max_moves,
                max_episode_steps=settings.max_episode_steps,
            )
        )
        return made[-1]

    out, started = {}, time.perf_counter()
    try:
        grid_unit = cls.load(navigation.path, device="cpu")
        out["before"] = robot_error(grid_unit, env(), seed=seed, starts=starts).as_dict()
        tuned = cls.load(navigation.path, device="cpu")
        tuned.set_env(env())
        tuned.set_random_seed(seed)  # after set_env: seeds the robot env too
        tuned.learn(steps, reset_num_timesteps=False)
        out["after"] = robot_error(tuned, env(), seed=seed, starts=starts).as_dict()
        # The grid unit's own configuration (the class defaults), through the runner's one reading of configs.
        policy = RunSpec(navigation.algo, ENV_IDS["navigation"], seed, steps, config="defaults")
        scratch = cls(policy.base_hyperparams()["policy"], env(), seed=seed, device="cpu")
        scratch.learn(steps)
        out["scratch"] = robot_error(scratch, env(), seed=seed, starts=starts).as_dict()
    finally:
        for made_env in made:
            made_env.close()  # its robot
    camera = load_unit(spec.camera)
    out["mac"] = {}
    for name, unit in (("before", grid_unit), ("after", tuned)):
        controller = MACController(camera, unit, navigation_grid=grid, options=spec.options)
        records = []
        for angle in settings.orientations:
            robot = make_robot(Start(angle, None, seed))
            try:
                record = controller.run(robot, spec.max_steps)
                values = approach_measurements(record, robot)
            finally:
                close_robot(robot)
            records.append(
                {k: values[k] for k in ("status", "final_distance_cm", "goal_entry_cm", "ticks", "lost_events")}
            )
        out["mac"][name] = records
    out["fine_tune_seconds"] = time.perf_counter() - started
    return out
