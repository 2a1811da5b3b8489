# A third robot, from this file alone: a small wheeled base with a low webcam on a hobby-servo pan-tilt kit
# and a narrow tilt range. Not in the paper; every value is our choice, to show a new robot is one more file.
# Each value's trailing comment is its reason; scripts/platforms_doc.py turns them into docs/platforms.md.
name: minibot
body:
  length_m: 0.30  # a small two-wheeled base, 30 cm long
  width_m: 0.25  # 25 cm wide
  height_m: 0.20  # 20 cm high with the camera mast
  occluder_height_m: 0.08  # the base deck in front of the camera mast
camera:
  image_size: [320, 240]  # a common webcam mode
  hfov_deg: 60.0  # a typical webcam's horizontal field of view
  vfov_deg: 46.8  # square pixels: 2 atan(tan(30 deg) * 240 / 320) = 46.8 deg
  pan_range_deg: [-95.0, 95.0]  # a 190 deg hobby-servo pan, enough for landmarks at +-90 deg
  tilt_range_deg: [-40.0, 15.0]  # the narrow tilt range of a small pan-tilt bracket
  pan_step_deg: 1.0  # 10 px x 60 deg / 640 px = 0.94 deg, rounded to the servo's 1 deg resolution
  tilt_step_deg: 1.0  # the same angle as a pan step
  slew_deg_per_s: 120.0  # a hobby servo slowed for a steady image
  height_m: 0.15  # a low webcam, 15 cm up
  forward_offset_m: 0.10  # the mast stands 5 cm behind the front edge
base:
  step_m: 0.02  # 2 cm per move at 0.1 s per tick is 0.2 m/s
  rotate_step_deg: 5.0  # 50 deg/s turning
  tick_s: 0.1  # a 10 Hz control loop
landmark:
  hsv_low: [5, 150, 70]  # the orange ball's hue as this camera sees it (OpenCV 13) +- 8
  hsv_high: [21, 255, 255]  # upper bound of the same interval
simulator:  # only the simulated hardware reads this section; a real robot's platform spec has none
  colour_gain_rgb: [0.95, 1.0, 0.85]  # a warm, slightly green webcam colour cast
  noise:
    image_std: 3.0  # a cheap webcam
    translation_frac: 0.05  # small wheels on a hard floor, 5 % per move
    rotation_frac: 0.05  # 5 % per turn
    head_deg: 0.5  # a hobby servo's dead band
    gait_sway_m: 0.0  # it rolls: no gait
    heading_drift_deg: 0.0  # it rolls: no gait
    camera_shake_deg: 0.0  # it rolls smoothly
