"""What the held-out runs rest on, pinned before any of them ran: the held-out starts, the goal-entry distance's
definition (its values for every robot and navigation grid under the paper's tilt cut) and each profile's motion
values. An edit of any of them fails here, so no held-out result can be moved by redefining what it is measured
against."""

from __future__ import annotations

import pytest

from mac_envs.contract import NAVIGATION_GRIDS
from sb3_mac.experiments.start_sets import (
    DEVELOPMENT_SEEDS,
    HELD_OUT_COUNT,
    HELD_OUT_DIGEST,
    HELD_OUT_SEEDS,
    HELD_OUT_STARTS,
    development_starts,
    digest,
    draw_held_out,
    held_out_starts,
    paper_starts,
)

#: The goal-entry distance (cm) per robot and navigation grid, the paper's tilt cut.
GOAL_ENTRY_CM = {
    "peoplebot": {"5x5": 23.58, "9x7": 12.48, "11x11": 3.33, "17x13": 1.01, "21x21": 0.0, "33x25": 0.0},
    "aibo": {"5x5": 7.06, "9x7": 5.28, "11x11": 3.89, "17x13": 3.55, "21x21": 2.88, "33x25": 2.72},
    "minibot": {"5x5": 6.59, "9x7": 4.88, "11x11": 3.59, "17x13": 3.29, "21x21": 2.69, "33x25": 2.55},
}
#: Each profile's motion values: base step (m), rotation step (deg), tick (s), camera steps (deg), slew (deg/s),
#: and the simulator's noise.
MOTION = {
    "peoplebot": ((0.02, 5.0, 0.1, 0.7, 0.7, 69.0), (2.0, 0.02, 0.02, 0.03, 0.0, 0.0, 0.0)),
    "aibo": ((0.03, 5.0, 0.2, 0.9, 0.9, 100.0), (4.0, 0.1, 0.1, 0.3, 0.005, 1.0, 0.5)),
    "minibot": ((0.02, 5.0, 0.1, 1.0, 1.0, 120.0), (3.0, 0.05, 0.05, 0.5, 0.0, 0.0, 0.0)),
}


def test_the_held_out_starts_are_the_frozen_draw():
    assert HELD_OUT_STARTS == draw_held_out()  # the literals are the draw ...
    assert digest(HELD_OUT_STARTS) == HELD_OUT_DIGEST == "060c8093709e3a2d"  # ... and neither has moved
    assert len(HELD_OUT_STARTS) == HELD_OUT_COUNT >= 40
    starts = held_out_starts()
    assert len({(s.bearing_deg, s.distance_m) for s in starts}) == len(starts)  # every start its own
    paper = {(s.bearing_deg, s.distance_m) for s in paper_starts(5)}
    assert not paper & {(s.bearing_deg, s.distance_m) for s in starts}  # none is one of the paper's starts
    assert all(-110 <= s.bearing_deg <= 110 and 0.8 <= s.distance_m <= 2.5 for s in starts)
    with pytest.raises(ValueError, match="trials must be a positive integer, got 0"):
        paper_starts(0)


def test_the_development_starts_are_like_the_held_out_ones_and_share_none_of_their_starts_or_noise_seeds():
    starts = development_starts(200)
    assert starts[:24] == development_starts(24) == development_starts()  # a larger set extends a smaller one
    assert all(-110 <= s.bearing_deg <= 110 and 0.8 <= s.distance_m <= 2.5 for s in starts)  # the same ranges
    assert min(s.distance_m for s in starts) < 1.0 and max(s.distance_m for s in starts) > 2.3
    assert all(DEVELOPMENT_SEEDS[0] <= s.seed < DEVELOPMENT_SEEDS[1] for s in starts)
    assert DEVELOPMENT_SEEDS[1] <= HELD_OUT_SEEDS[0]  # no development noise seed can be a held-out one
    held_out = {(s.bearing_deg, s.distance_m) for s in held_out_starts()}
    assert not held_out & {(s.bearing_deg, s.distance_m) for s in starts}
    for bad in (0, 1001, True, 2.5):
        with pytest.raises(ValueError, match=f"count must be an integer in 1..1000, got {bad!r}"):
            development_starts(bad)


@pytest.mark.parametrize("robot", sorted(GOAL_ENTRY_CM))
def test_the_goal_entry_distance_and_the_motion_values_are_pinned(robot):
    from mac_envs.robots import SimulatedRobot, load_profile
    from sb3_mac.mac.mappings import NavigationMapping

    profile = load_profile(robot)
    simulated = SimulatedRobot(profile)
    measured = {}
    for grid in NAVIGATION_GRIDS:
        boundary = NavigationMapping.from_profile(profile, grid).goal_tilt_boundary_deg
        measured[f"{grid[0]}x{grid[1]}"] = round(simulated.goal_entry_distance_cm(boundary), 2)
    assert measured == GOAL_ENTRY_CM[robot]
    base, camera, noise = profile.base, profile.camera, profile.simulator.noise
    motion = (base.step_m, base.rotate_step_deg, base.tick_s, camera.pan_step_deg, camera.tilt_step_deg,
              camera.slew_deg_per_s)  # fmt: skip
    noise_values = (noise.image_std, noise.translation_frac, noise.rotation_frac, noise.head_deg, noise.gait_sway_m,
                    noise.heading_drift_deg, noise.camera_shake_deg)  # fmt: skip
    assert (motion, noise_values) == MOTION[robot]
