# Sony Aibo ERS-7 robotic dog, camera in the nose (Muse & Wermter 2009, Fig. 2).
# Each value's trailing comment is its reason; scripts/platforms_doc.py turns them into docs/platforms.md.
name: aibo
body:
  length_m: 0.25  # paper: 250 mm long (with the head)
  width_m: 0.152  # paper: 152 mm wide
  height_m: 0.281  # paper: 281 mm high (with the ears)
  occluder_height_m: 0.15  # our estimate of the torso's back, which lies behind the nose camera
camera:
  image_size: [172, 143]  # paper: 172x143 (Tekkotsu's full resolution is 208x160; the paper wins)
  hfov_deg: 56.9  # Tekkotsu ERS7Info.h: 56.9 deg
  vfov_deg: 45.2  # Tekkotsu ERS7Info.h: 45.2 deg (the paper's image is not 208x160's aspect: pixels not square)
  pan_range_deg: [-90.0, 90.0]  # paper: 90 deg left and right, approximate (Tekkotsu: +-88)
  tilt_range_deg: [-65.0, 20.0]  # paper: 20 deg up, 65 deg down, approximate
  pan_step_deg: 0.9  # 10 px x 56.9 deg / 640 px: the paper's ten pixels per move at 640 wide
  tilt_step_deg: 0.9  # the same angle as a pan step
  slew_deg_per_s: 100.0  # our estimate for the neck servos (no source at hand); bounds a tick budget
  height_m: 0.20  # our estimate: the nose camera about 20 cm above the floor when standing
  forward_offset_m: 0.125  # the camera is in the nose, the robot's front: length / 2
base:
  step_m: 0.03  # our choice: 3 cm per step at 0.2 s per tick is 0.15 m/s, the slow end of 150-300 mm/s gaits
  rotate_step_deg: 5.0  # our choice: 25 deg/s turning on the spot
  tick_s: 0.2  # our choice: one gait step per tick
landmark:
  hsv_low: [3, 140, 60]  # the orange ball's hue as this camera sees it (OpenCV 11) +- 8, wider for the noise
  hsv_high: [19, 255, 255]  # upper bound of the same interval
simulator:  # only the simulated hardware reads this section; a real robot's platform spec has none
  colour_gain_rgb: [1.0, 0.95, 1.1]  # our choice: a cooler colour cast than the PeopleBot's, so thresholds differ
  noise:
    image_std: 4.0  # our choice: a small CMOS sensor, noisier than the PeopleBot's CCD
    translation_frac: 0.10  # our choice: legged odometry, 10 % per step
    rotation_frac: 0.10  # our choice: 10 % per turn
    head_deg: 0.3  # our choice: servo backlash in the neck
    gait_sway_m: 0.005  # our choice: 5 mm sideways per step from the gait
    heading_drift_deg: 1.0  # our choice: 1 deg of veer per step (a walking robot does not go straight)
    camera_shake_deg: 0.5  # our choice: fast gaits shake the camera (Saggar et al., RoboCup 2006); 0.5 deg per frame
