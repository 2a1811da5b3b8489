"""Direct tests of the lost-landmark veto (sb3_mac.mac.veto.LossPredictor).

The paper's rule: "if the action chosen lost the landmark from view, that action would not be taken". The
module's model: a pan step shifts the landmark by ``f tan(pan_step)`` px (pan left: to the right), a tilt step by
``f tan(tilt_step)`` (tilt up: down the image), a rotation like a pan by ``rotate_step``, a forward/backward step
changes the depression angle of a landmark on the floor seen from ``height_m``; vetoed when the predicted centre
falls outside the image. The fake robot (a point landmark on the floor, a pinhole camera) is the ground truth.
"""

import dataclasses
import math

import pytest
from fake_robot import FakeRobot, fake_profile

from sb3_mac.mac import Detection, LossPredictor
from sb3_mac.mac.robot import BACKWARD, FORWARD, PAN_LEFT, PAN_RIGHT, ROTATE_LEFT, ROTATE_RIGHT, TILT_DOWN, TILT_UP

PROFILE = fake_profile()  # 160 x 120, hfov 60, vfov 45, 2 deg pan/tilt steps, 3 deg rotation, 2 cm steps
W, H = PROFILE.camera.image_size
CX, CY = (W - 1) / 2, (H - 1) / 2
FX = (W / 2) / math.tan(math.radians(PROFILE.camera.hfov_deg) / 2)
FY = (H / 2) / math.tan(math.radians(PROFILE.camera.vfov_deg) / 2)
DX = FX * math.tan(math.radians(PROFILE.camera.pan_step_deg))
DY = FY * math.tan(math.radians(PROFILE.camera.tilt_step_deg))
DR = FX * math.tan(math.radians(PROFILE.base.rotate_step_deg))
CAM_H = PROFILE.camera.height_m


def _detection(x, y, size=(W, H)):
    return Detection(True, float(x), float(y), 49, size)


def _robot_seeing(x, y, distance_m=1.0):
    """A fake robot whose (floor) landmark projects at pixel ``(x, y)``, ``distance_m`` from the camera."""
    robot = FakeRobot()
    bearing = -math.atan((x - CX) / FX)
    offset = PROFILE.camera.forward_offset_m
    robot.landmark = (offset + distance_m * math.cos(bearing), distance_m * math.sin(bearing))
    robot.tilt = math.degrees(math.atan((y - CY) / FY) - math.atan(CAM_H / distance_m))
    assert robot.landmark_pixel() == pytest.approx((x, y), abs=1e-6)
    return robot


def _inside(pixel):
    return 0 <= pixel[0] <= W - 1 and 0 <= pixel[1] <= H - 1


def test_one_camera_step_shifts_by_the_pinhole_shift_with_the_fig9_signs():
    predictor = LossPredictor(PROFILE)
    assert predictor.camera_shift_px == pytest.approx((DX, DY))
    assert predictor.after_camera(CX, CY, PAN_LEFT) == pytest.approx((CX + DX, CY))  # pan left: to the right
    assert predictor.after_camera(CX, CY, PAN_RIGHT) == pytest.approx((CX - DX, CY))
    assert predictor.after_camera(CX, CY, TILT_UP) == pytest.approx((CX, CY + DY))  # tilt up: down the image
    assert predictor.after_camera(CX, CY, TILT_DOWN) == pytest.approx((CX, CY - DY))
    for action in (PAN_LEFT, PAN_RIGHT, TILT_UP, TILT_DOWN):  # at the image centre the model is exact
        robot = _robot_seeing(CX, CY)
        assert robot.command_pan_tilt(action)
        assert robot.landmark_pixel() == pytest.approx(predictor.after_camera(CX, CY, action), abs=1e-6)


EDGES = [  # (pixel near an edge, the camera action that pushes it out, the one that moves it towards the centre)
    ((W - 1 - DX / 2, CY), PAN_LEFT, PAN_RIGHT),
    ((DX / 2, CY), PAN_RIGHT, PAN_LEFT),
    ((CX, H - 1 - DY / 2), TILT_UP, TILT_DOWN),
    ((CX, DY / 2), TILT_DOWN, TILT_UP),
]


@pytest.mark.parametrize("pixel, outwards, inwards", EDGES)
def test_a_camera_step_that_pushes_an_edge_landmark_out_is_vetoed_one_towards_the_centre_is_not(
    pixel, outwards, inwards
):
    predictor = LossPredictor(PROFILE)
    detection = _detection(*pixel)
    assert predictor.loses(detection, outwards, None, -20.0) == (True, False)
    assert predictor.loses(detection, inwards, None, -20.0) == (False, False)
    # and the robot agrees: the vetoed step really takes the landmark's centre out of the image
    robot = _robot_seeing(*pixel)
    assert robot.command_pan_tilt(outwards) and not _inside(robot.landmark_pixel())
    robot = _robot_seeing(*pixel)
    assert robot.command_pan_tilt(inwards) and _inside(robot.landmark_pixel())


def test_a_landmark_one_and_a_half_steps_from_the_edge_is_not_vetoed():
    predictor = LossPredictor(PROFILE)
    for x, y in ((W - 1 - 1.5 * DX, CY), (1.5 * DX, CY), (CX, H - 1 - 1.5 * DY), (CX, 1.5 * DY)):
        for action in (PAN_LEFT, PAN_RIGHT, TILT_UP, TILT_DOWN):
            assert predictor.loses(_detection(x, y), action, None, -20.0) == (False, False)


def test_a_rotation_shifts_like_a_pan_by_the_rotate_step():
    predictor = LossPredictor(PROFILE)
    assert predictor.after_base(CX, CY, ROTATE_LEFT, -20.0) == pytest.approx((CX + DR, CY))  # the landmark: right
    assert predictor.after_base(CX, CY, ROTATE_RIGHT, -20.0) == pytest.approx((CX - DR, CY))
    for action, sign in ((ROTATE_LEFT, 1), (ROTATE_RIGHT, -1)):
        robot = _robot_seeing(CX, CY, distance_m=100.0)  # far: the camera's offset from the pivot does not matter
        assert robot.command_base(action)
        assert robot.landmark_pixel()[0] == pytest.approx(CX + sign * DR, abs=0.05)
    edge = _detection(W - 1 - DR / 2, CY)
    assert predictor.loses(edge, None, ROTATE_LEFT, -20.0) == (False, True)
    assert predictor.loses(edge, None, ROTATE_RIGHT, -20.0) == (False, False)


@pytest.mark.parametrize("y", [CY, CY + 30.0, H - 5.0])
@pytest.mark.parametrize("action", [FORWARD, BACKWARD])
def test_a_step_moves_a_floor_landmark_as_the_pinhole_geometry_does(y, action):
    """For a landmark on the floor straight ahead the prediction is the robot's own projection after the step."""
    predictor = LossPredictor(PROFILE)
    robot = _robot_seeing(CX, y, distance_m=0.6)
    predicted = predictor.after_base(CX, y, action, robot.tilt)
    assert robot.command_base(action)
    assert predicted == pytest.approx(robot.landmark_pixel(), abs=1e-6)
    assert (predicted[1] > y) == (action == FORWARD)  # forward: down the image; backward: up


def test_a_forward_step_that_takes_a_near_landmark_below_the_image_is_vetoed():
    y = H - 1 - 3.0
    robot = _robot_seeing(CX, y, distance_m=0.3)
    predictor = LossPredictor(PROFILE)
    assert predictor.loses(_detection(CX, y), None, FORWARD, robot.tilt) == (False, True)
    assert predictor.loses(_detection(CX, y), None, BACKWARD, robot.tilt) == (False, False)
    assert robot.command_base(FORWARD) and not _inside(robot.landmark_pixel())
    robot = _robot_seeing(CX, y, distance_m=0.3)
    assert robot.command_base(BACKWARD) and _inside(robot.landmark_pixel())


@pytest.mark.parametrize("tilt", [0.0, 10.0])
def test_at_or_above_the_horizon_a_step_does_not_move_the_prediction(tilt):
    predictor = LossPredictor(PROFILE)
    for action in (FORWARD, BACKWARD):
        assert predictor.after_base(CX, CY, action, tilt) == (CX, CY)


def test_the_base_prediction_starts_from_the_camera_prediction():
    """A rotation of 1 deg (2.4 px) and a pan of 2 deg (4.8 px): whether the base step loses the landmark depends
    on where the camera step (if not vetoed) has moved it."""
    profile = dataclasses.replace(PROFILE, base=dataclasses.replace(PROFILE.base, rotate_step_deg=1.0))
    predictor = LossPredictor(profile)
    dr = FX * math.tan(math.radians(1.0))
    assert dr < 3.0 < DX
    near_edge = _detection(W - 1 - 2.0, CY)  # a rotation left alone pushes it out (2.4 > 2)
    assert predictor.loses(near_edge, None, ROTATE_LEFT, -20.0) == (False, True)
    assert predictor.loses(near_edge, PAN_RIGHT, ROTATE_LEFT, -20.0) == (False, False)  # from x - 4.8
    edge = _detection(W - 1 - 3.0, CY)  # a pan left is vetoed (4.8 > 3); the rotation starts from x itself
    assert predictor.loses(edge, PAN_LEFT, ROTATE_LEFT, -20.0) == (True, False)
    assert predictor.loses(edge, None, None, -20.0) == (False, False)


def test_a_bad_base_action_raises_a_value_error_naming_the_range():
    predictor = LossPredictor(PROFILE)
    for action in (4, -1, 7):
        with pytest.raises(ValueError, match=r"base action must be 0\.\.3"):
            predictor.after_base(CX, CY, action, -20.0)
        with pytest.raises(ValueError, match=r"0\.\.3"):
            predictor.loses(_detection(CX, CY), None, action, -20.0)


def test_a_bad_camera_action_raises_a_value_error_naming_the_range():
    predictor = LossPredictor(PROFILE)
    with pytest.raises(ValueError, match=r"0\.\.3"):
        predictor.after_camera(CX, CY, 4)
