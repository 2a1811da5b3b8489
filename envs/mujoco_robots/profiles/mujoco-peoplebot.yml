# A PeopleBot-like robot simulated in MuJoCo: a large differential-drive base with a tall mast and a pan-tilt
# camera 1 m up, its platform sections those of our simulated PeopleBot where MuJoCo allows. The MJCF is generated
# from this file (mac_envs.mujoco_robots.mjcf); the mujoco section's physical values are pinned by
# tests/test_mujoco_robot.py and are not changed after a held-out run. Each value's trailing comment is its reason.
name: mujoco-peoplebot
body:
  length_m: 0.50  # paper: 50 cm long (the deck box's length)
  width_m: 0.47  # paper: 47 cm wide (the deck box's width)
  height_m: 1.24  # paper: 124 cm high (for pictures)
  occluder_height_m: 0.30  # the deck box's top, as our simulated PeopleBot's base deck
camera:
  image_size: [460, 350]  # paper: 460x350
  hfov_deg: 45.0  # square pixels at the fovy below: 2 atan(tan(17.5 deg) * 460 / 350) = 45.01 deg
  vfov_deg: 35.0  # MuJoCo's camera fovy (ARIA ArVCC4.h: about 45 deg wide at the widest zoom)
  pan_range_deg: [-100.0, 100.0]  # paper: 100 deg left and right (the pan servo's ctrlrange)
  tilt_range_deg: [-90.0, 30.0]  # paper: 30 deg up, 90 deg down (the tilt servo's ctrlrange)
  pan_step_deg: 0.7  # our simulated PeopleBot's: 10 px x 45 deg / 640 px
  tilt_step_deg: 0.7  # the same angle as a pan step
  slew_deg_per_s: 25.0  # a camera action lasts 0.7 / 25 = 0.028 s (14 physics steps): the move and its settling
  height_m: 1.00  # paper: camera roughly 100 cm above the floor (the pan/tilt pivot and optical centre)
  forward_offset_m: 0.20  # our simulated PeopleBot's: the head on the front of the top deck
base:
  step_m: 0.02  # our simulated PeopleBot's: 2 cm per move, 0.2 m/s while moves follow each other
  rotate_step_deg: 5.0  # our simulated PeopleBot's: 50 deg/s turning
  tick_s: 0.1  # the control period: a base action's simulated seconds (50 physics steps)
landmark:
  hsv_low: [4, 150, 40]  # the ball as MuJoCo shades it: OpenCV hue 12 (15 in its highlight), S >= 210, V >= 70
  hsv_high: [17, 255, 255]  # below the yellow-orange crate's hue 20 (16 deg from the ball's, within 20)
mujoco:  # only the MuJoCo platform reads this section: the MJCF's physical values
  timestep_s: 0.002  # MuJoCo's default step
  base:
    mass_kg: 18.0  # our estimate of a PeopleBot's drive base and batteries (the deck box)
    mast_mass_kg: 4.0  # our estimate of the upper body and mast
    ground_clearance_m: 0.04  # the deck's underside 4 cm above the floor
    wheel_radius_m: 0.095  # a Pioneer-class 19 cm wheel
    wheel_width_m: 0.05  # 5 cm tyres
    wheel_mass_kg: 0.8  # each wheel with its hub
    track_m: 0.33  # our estimate of the distance between the wheels' centres
    caster_radius_m: 0.04  # an 8 cm ball caster front and back
    wheel_friction: 1.0  # rubber on a hard floor
    caster_friction: 0.02  # a ball caster's small drag
    wheel_damping: 0.2  # N m s/rad: gearbox losses
    wheel_armature: 0.02  # kg m^2: the motor's rotor through the gearbox
    wheel_kp: 450.0  # N m/rad: about 60 rad/s servo bandwidth on the robot's reflected inertia (0.13 kg m^2)
    wheel_kv: 15.0  # N m s/rad: critically damped at that bandwidth
    wheel_torque_nm: 4.0  # the motor's torque limit: at most about 3 m/s^2, below the tyres' grip
    wheel_noise_frac: 0.02  # 2 % per move and wheel, as our simulated PeopleBot's odometry
  head:
    pan_speed_deg_s: 90.0  # ArVCC4.h: 90 deg/s pan
    tilt_speed_deg_s: 69.0  # ArVCC4.h: 69 deg/s tilt
    pan_mass_kg: 0.3  # our estimate of the pan stage
    tilt_mass_kg: 0.35  # our estimate of the camera
    damping: 0.01  # N m s/rad: the gears' losses
    armature: 0.002  # kg m^2: the servo motor's rotor through its gears
    kp: 120.0  # N m/rad: about 230 rad/s bandwidth (0.47 rad per physics step, stable): settled within 0.01 deg
    kv: 1.0  # N m s/rad: about critically damped at that bandwidth
    torque_nm: 2.0  # the servo's torque limit
  visual:
    shadowsize: 0  # no shadow map: shadows cost most of a frame on a software rasteriser
    offsamples: 0  # no multisampling, for the same reason
