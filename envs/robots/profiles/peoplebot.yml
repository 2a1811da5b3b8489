# ActivMedia/MobileRobots PeopleBot with a Canon VC-C4 pan-tilt camera (Muse & Wermter 2009, Fig. 1).
# Each value's trailing comment is its reason; scripts/platforms_doc.py turns them into docs/platforms.md.
name: peoplebot
body:
  length_m: 0.50  # paper: 47 cm wide, 50 cm long, 124 cm high (ARIA's 513 mm length differs; the paper wins)
  width_m: 0.47  # paper: 47 cm (ARIA's parameters: 425 mm)
  height_m: 1.24  # paper: 124 cm
  occluder_height_m: 0.30  # our estimate of the lower base deck (drive and bumpers) that the camera looks over
camera:
  image_size: [460, 350]  # paper: 460x350
  hfov_deg: 45.0  # ARIA ArVCC4.h: about 45 deg at the widest zoom
  vfov_deg: 35.0  # square pixels: 2 atan(tan(22.5 deg) * 350 / 460) = 35.0 deg
  pan_range_deg: [-100.0, 100.0]  # paper: 100 deg left and right (ArVCC4.h: +-98; the paper wins)
  tilt_range_deg: [-90.0, 30.0]  # paper: 30 deg up, 90 deg down (the VC-C4's range, mounted to look down)
  pan_step_deg: 0.7  # 10 px x 45 deg / 640 px: the paper's ten pixels per move at 640 wide
  tilt_step_deg: 0.7  # the same angle as a pan step, so a move shifts the image equally in both axes
  slew_deg_per_s: 69.0  # ArVCC4.h: 90 deg/s pan, 69 deg/s tilt; the slower axis bounds a tick budget
  height_m: 1.00  # paper: camera roughly 100 cm above the floor
  forward_offset_m: 0.20  # our estimate: the head sits on the front of the top deck, 5 cm behind the bumper
base:
  step_m: 0.02  # our choice: 2 cm per move at 0.1 s per tick is 0.2 m/s, slow enough for the camera to track
  rotate_step_deg: 5.0  # our choice: 50 deg/s turning; about one node of a 33-wide pan grid over 200 deg
  tick_s: 0.1  # our choice: a 10 Hz control loop (frame grab, recognition, one command per unit)
landmark:
  hsv_low: [4, 150, 70]  # the orange ball's hue (OpenCV 12) +- 8, for this camera's noise and shading
  hsv_high: [20, 255, 255]  # upper bound of the same interval
simulator:  # only the simulated hardware reads this section; a real robot's platform spec has none
  colour_gain_rgb: [1.0, 1.0, 1.0]  # the reference camera: neutral colour response
  noise:
    image_std: 2.0  # our choice: mild sensor noise in grey levels for a CCD camera
    translation_frac: 0.02  # our choice: wheel odometry on a smooth floor, 2 % per move
    rotation_frac: 0.02  # our choice: 2 % per turn
    head_deg: 0.03  # ArVCC4.h: 0.1125 deg per position unit; its rounding error's std is 0.1125 / sqrt(12)
    gait_sway_m: 0.0  # it rolls: no gait
    heading_drift_deg: 0.0  # it rolls: no gait
    camera_shake_deg: 0.0  # it rolls smoothly
