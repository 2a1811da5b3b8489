# A small, low robot simulated in MuJoCo: a light differential-drive base with a webcam about 20 cm up on a fast
# hobby-servo pan-tilt kit, a narrow field of view and a small image. Not in the paper; every value is our choice.
# The MJCF is generated from this file (mac_envs.mujoco_robots.mjcf); the mujoco section's physical values are
# pinned by tests/test_mujoco_robot.py and are not changed after a held-out run. Each value's trailing comment is
# its reason.
name: mujoco-minibot
body:
  length_m: 0.30  # a small two-wheeled base, 30 cm long (the deck box's length)
  width_m: 0.25  # 25 cm wide (the deck box's width)
  height_m: 0.24  # 24 cm high with the camera head (for pictures)
  occluder_height_m: 0.08  # the deck box's top, in front of the camera mast
camera:
  image_size: [172, 143]  # the Aibo's image size: a small, cheap frame
  hfov_deg: 35.73  # square pixels at the fovy below: 2 atan(tan(15 deg) * 172 / 143) = 35.73 deg
  vfov_deg: 30.0  # MuJoCo's camera fovy: a narrow webcam lens
  pan_range_deg: [-95.0, 95.0]  # a 190 deg hobby-servo pan, enough for landmarks at +-90 deg
  tilt_range_deg: [-50.0, 20.0]  # low and near the ball: the centred ball 5 cm from the front is 45 deg down
  pan_step_deg: 1.0  # 5 px at 172 px over 35.7 deg: the servo's 1 deg resolution
  tilt_step_deg: 1.0  # the same angle as a pan step
  slew_deg_per_s: 50.0  # a camera action lasts 1 / 50 = 0.02 s (10 physics steps): the move and its settling
  height_m: 0.20  # a low webcam, 20 cm up (the pan/tilt pivot and optical centre)
  forward_offset_m: 0.10  # the mast stands 5 cm behind the front edge
base:
  step_m: 0.02  # 2 cm per move, 0.2 m/s while moves follow each other
  rotate_step_deg: 5.0  # 50 deg/s turning
  tick_s: 0.1  # the control period: a base action's simulated seconds (50 physics steps)
landmark:
  hsv_low: [4, 150, 40]  # the ball as MuJoCo shades it: OpenCV hue 12 (15 in its highlight), S >= 210, V >= 70
  hsv_high: [17, 255, 255]  # below the yellow-orange crate's hue 20 (16 deg from the ball's, within 20)
mujoco:  # only the MuJoCo platform reads this section: the MJCF's physical values
  timestep_s: 0.002  # MuJoCo's default step
  base:
    mass_kg: 2.5  # a small base with its battery (the deck box)
    mast_mass_kg: 0.15  # a light camera mast
    ground_clearance_m: 0.02  # the deck's underside 2 cm above the floor
    wheel_radius_m: 0.035  # 7 cm wheels
    wheel_width_m: 0.025  # 2.5 cm tyres
    wheel_mass_kg: 0.08  # each wheel
    track_m: 0.20  # the distance between the wheels' centres
    caster_radius_m: 0.015  # a 3 cm ball caster front and back
    wheel_friction: 0.9  # rubber tyres on a hard floor
    caster_friction: 0.03  # a small ball caster's drag
    wheel_damping: 0.005  # N m s/rad: gearbox losses
    wheel_armature: 0.0005  # kg m^2: the gear motor's rotor through its gears
    wheel_kp: 16.0  # N m/rad: about 80 rad/s servo bandwidth on the robot's reflected inertia (0.0025 kg m^2)
    wheel_kv: 0.4  # N m s/rad: critically damped at that bandwidth
    wheel_torque_nm: 0.3  # the gear motor's torque limit: at most about 7 m/s^2, below the tyres' grip
    wheel_noise_frac: 0.05  # 5 % per move and wheel, as our simulated minibot's: small wheels
  head:
    pan_speed_deg_s: 200.0  # a fast hobby servo: faster pan than the PeopleBot's
    tilt_speed_deg_s: 120.0  # the tilt servo carries the camera: slower
    pan_mass_kg: 0.05  # the pan bracket
    tilt_mass_kg: 0.05  # the webcam
    damping: 0.002  # N m s/rad: the servo's gears
    armature: 0.0005  # kg m^2: the servo motor's rotor through its gears
    kp: 80.0  # N m/rad: about 380 rad/s bandwidth (0.76 rad per physics step, stable): settled within 0.02 deg
    kv: 0.45  # N m s/rad: about critically damped at that bandwidth
    torque_nm: 0.5  # a hobby servo's stall torque
  visual:
    shadowsize: 0  # no shadow map: shadows cost most of a frame on a software rasteriser
    offsamples: 0  # no multisampling, for the same reason
