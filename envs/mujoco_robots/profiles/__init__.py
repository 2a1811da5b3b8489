"""The shipped MuJoCo robot profiles (one YAML file per robot), read by :mod:`mac_envs.mujoco_robots.profile`."""
