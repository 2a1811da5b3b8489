"""Robot profiles: the shipped files load with the paper's figures, and bad files are refused by file and field."""

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from mac_envs.robots import Profile, known_profiles, load_profile, profile_path

SHIPPED = ("aibo", "minibot", "peoplebot")


def test_shipped_profiles_are_known_and_inside_the_package():
    assert set(SHIPPED) <= set(known_profiles())
    for name in SHIPPED:
        path = profile_path(name)
        assert path.is_file() and path.parent.name == "profiles" and path.parent.parent.name == "robots"


@pytest.mark.parametrize("name", SHIPPED)
def test_load_by_name_by_path_and_passthrough(name):
    profile = load_profile(name)
    assert isinstance(profile, Profile) and profile.name == name
    assert load_profile(profile_path(name)) == profile
    assert load_profile(str(profile_path(name))) == profile
    assert load_profile(profile) is profile
    with pytest.raises(dataclasses.FrozenInstanceError):
        profile.camera.hfov_deg = 1.0  # type: ignore[misc]


def test_paper_figures_win():
    peoplebot, aibo = load_profile("peoplebot"), load_profile("aibo")
    assert peoplebot.camera.image_size == (460, 350)
    assert peoplebot.camera.pan_range_deg == (-100.0, 100.0)
    assert peoplebot.camera.tilt_range_deg == (-90.0, 30.0)
    assert peoplebot.camera.height_m == pytest.approx(1.0)
    assert (peoplebot.body.width_m, peoplebot.body.length_m, peoplebot.body.height_m) == (0.47, 0.50, 1.24)
    assert aibo.camera.image_size == (172, 143)
    assert aibo.camera.pan_range_deg == (-90.0, 90.0)
    assert aibo.camera.tilt_range_deg == (-65.0, 20.0)
    assert aibo.camera.height_m == pytest.approx(0.2)
    assert (aibo.body.width_m, aibo.body.height_m, aibo.body.length_m) == (0.152, 0.281, 0.25)


@pytest.mark.parametrize("name", SHIPPED)
def test_step_shifts_the_image_by_ten_pixels_at_640_wide(name):
    """The paper: one camera move shifts the landmark roughly ten pixels in a 640-pixel-wide image."""
    camera = load_profile(name).camera
    paper_step = 10 * camera.hfov_deg / 640
    assert camera.pan_step_deg == pytest.approx(paper_step, rel=0.1)
    assert camera.tilt_step_deg == pytest.approx(paper_step, rel=0.1)
    # The same angle at this camera's width: 10 px scaled by width / 640.
    assert camera.pixels_per_pan_step == pytest.approx(10 * camera.image_size[0] / 640, rel=0.1)


def test_focal_lengths_and_the_angle_wrap():
    """The pinhole geometry every layer reads from the platform spec: a 90 degree field of view puts the focal
    length at half the image side; ``wrap_deg`` maps every angle into [-180, 180)."""
    from mac_envs.platform import focal_length_px, wrap_deg

    assert focal_length_px(460, 90.0) == pytest.approx(230.0)
    assert focal_length_px(350, 60.0) == pytest.approx(175.0 * 3**0.5)
    camera = load_profile("peoplebot").camera
    fx, fy = camera.focal_px
    assert (fx, fy) == (focal_length_px(460, camera.hfov_deg), focal_length_px(350, camera.vfov_deg))
    assert camera.pixels_per_tilt_step == pytest.approx(fy * np.tan(np.radians(camera.tilt_step_deg)))
    for angle, wrapped in ((0.0, 0.0), (180.0, -180.0), (-180.0, -180.0), (190.0, -170.0), (-190.0, 170.0),
                           (405.0, 45.0), (-725.0, -5.0), (179.5, 179.5)):  # fmt: skip
        assert wrap_deg(angle) == pytest.approx(wrapped)


def test_walking_robot_has_gait_noise_and_rolling_robots_do_not():
    aibo = load_profile("aibo").simulator.noise
    assert aibo.gait_sway_m > 0 and aibo.heading_drift_deg > 0 and aibo.camera_shake_deg > 0
    for name in ("peoplebot", "minibot"):
        noise = load_profile(name).simulator.noise
        assert noise.gait_sway_m == noise.heading_drift_deg == noise.camera_shake_deg == 0


def test_thresholds_differ_per_camera():
    thresholds = {(load_profile(n).landmark.hsv_low, load_profile(n).landmark.hsv_high) for n in SHIPPED}
    assert len(thresholds) == len(SHIPPED)


def test_unknown_name_lists_the_known_ones():
    with pytest.raises(ValueError, match="unknown robot profile 'nao'") as info:
        load_profile("nao")
    for name in SHIPPED:
        assert name in str(info.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ValueError, match=re.escape(str(tmp_path / "none.yml"))):
        load_profile(tmp_path / "none.yml")


def _write_variant(tmp_path: Path, edit) -> Path:
    data = yaml.safe_load(profile_path("peoplebot").read_text())
    data["copy_of"] = "peoplebot"  # variant.yml is a copy of the PeopleBot, so it says so
    edit(data)
    path = tmp_path / "variant.yml"
    path.write_text(yaml.safe_dump(data))
    return path


def _set(section, key, value):
    def edit(data):
        data[section][key] = value

    return edit


def _drop(section, key):
    def edit(data):
        del data[section][key]

    return edit


@pytest.mark.parametrize(
    ("edit", "field", "expected"),
    [
        (_set("camera", "pan_range_deg", [100, -100]), "camera.pan_range_deg", "min < max"),
        (_set("camera", "tilt_range_deg", [30, -90]), "camera.tilt_range_deg", "min < max"),
        (_set("camera", "hfov_deg", 0), "camera.hfov_deg", "0 < fov < 180"),
        (_set("camera", "vfov_deg", -35.0), "camera.vfov_deg", "0 < fov < 180"),
        (_set("camera", "hfov_deg", 180), "camera.hfov_deg", "0 < fov < 180"),
        (_drop("camera", "tilt_step_deg"), "camera.tilt_step_deg", "missing field"),
        (lambda d: d["simulator"]["noise"].pop("camera_shake_deg"), "simulator.noise.camera_shake_deg", "missing"),
        (lambda d: d["simulator"].pop("colour_gain_rgb"), "simulator.colour_gain_rgb", "missing field"),
        (lambda d: d["simulator"].update(colour_gain_rgb=[1, 0, 1]), "simulator.colour_gain_rgb", "numbers > 0"),
        (lambda d: d["simulator"]["noise"].update(image_std=11), "simulator.noise.image_std", "<= 10"),
        (_set("base", "step_m", "two centimetres"), "base.step_m", "a number > 0"),
        (_set("base", "tick_s", True), "base.tick_s", "a number > 0"),
        (_set("base", "rotate_step_deg", -5), "base.rotate_step_deg", "a number > 0"),
        (_set("camera", "image_size", [460.5, 350]), "camera.image_size", "integers"),
        (_set("camera", "image_size", [20000, 15000]), "camera.image_size", "each at most 4096"),
        (_set("camera", "image_size", [4097, 8]), "camera.image_size", "each at most 4096"),
        (_set("camera", "image_size", [4096, 4096]), "camera.image_size", "at most 8388608 pixels (8.4 Mpx)"),
        (_set("landmark", "hsv_high", [200, 255, 255]), "landmark.hsv_high", "H in 0..179"),
        (_set("landmark", "hsv_low", [30, 150, 70]), "landmark.hsv_high", "element-wise >="),
        (_set("camera", "pan_range_deg", [10, 100]), "camera.pan_range_deg", "must contain 0"),
        (_set("camera", "tilt_range_deg", [5, 30]), "camera.tilt_range_deg", "below 0"),
        (_set("camera", "forward_offset_m", 0.5), "camera.forward_offset_m", "length_m / 2"),
        (_set("camera", "zoom", 2), "camera.zoom", "unknown field"),
        (_drop("body", "width_m"), "body.width_m", "missing field"),
    ],
)
def test_bad_profile_names_the_file_and_the_field(tmp_path, edit, field, expected):
    path = _write_variant(tmp_path, edit)
    with pytest.raises(ValueError) as info:
        load_profile(path)
    message = str(info.value)
    assert str(path) in message
    assert field in message
    assert expected in message


def test_missing_section_and_name(tmp_path):
    path = _write_variant(tmp_path, lambda d: d.pop("simulator"))
    with pytest.raises(ValueError, match=r"variant\.yml: missing field 'simulator'"):
        load_profile(path)
    path = _write_variant(tmp_path, lambda d: d.pop("name"))
    with pytest.raises(ValueError, match=r"variant\.yml: missing field 'name'"):
        load_profile(path)


def test_not_a_mapping(tmp_path):
    path = tmp_path / "list.yml"
    path.write_text("- 1\n- 2\n")
    with pytest.raises(ValueError, match=r"list\.yml: a profile must be a mapping"):
        load_profile(path)


def test_a_platform_spec_needs_no_simulator_section(tmp_path):
    """A real robot's driver fills the platform spec alone: the simulator's section is not part of it."""
    from mac_envs.platform import PlatformSpec, load_platform, platform_from_dict

    path = _write_variant(tmp_path, lambda d: d.pop("simulator"))
    platform = load_platform(path)
    assert isinstance(platform, PlatformSpec)
    assert platform == load_profile("peoplebot").platform
    assert not hasattr(platform, "simulator") and not hasattr(platform.camera, "colour_gain_rgb")
    with pytest.raises(ValueError, match="unknown field"):  # simulator-only fields do not belong in it
        platform_from_dict({**yaml.safe_load(profile_path("peoplebot").read_text())}, source="spec")


def test_the_image_size_is_bounded_so_a_profile_cannot_ask_for_gigabytes_a_frame(tmp_path):
    """[20000, 15000] once passed and then allocated 6.7 GiB; the largest allowed image still loads."""
    from mac_envs.platform import MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE

    assert MAX_IMAGE_SIDE == 4096 and MAX_IMAGE_PIXELS == 4096 * 2048
    for size in ([4096, 2048], [2048, 4096], [8, 8]):
        assert load_profile(_write_variant(tmp_path, _set("camera", "image_size", size))).camera.image_size == tuple(
            size
        )
    with pytest.raises(ValueError, match=r"camera\.image_size.*at most 4096.*got \[4096, 2049\] \(8392704 pixels\)"):
        load_profile(_write_variant(tmp_path, _set("camera", "image_size", [4096, 2049])))


def test_a_key_given_twice_is_refused_naming_the_file_the_key_and_the_line(tmp_path):
    from mac_envs.platform import load_platform

    text = profile_path("peoplebot").read_text()
    lines = text.splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("  tick_s:")) + 1
    path = tmp_path / "peoplebot.yml"
    path.write_text(text.replace("  tick_s: 0.1", "  tick_s: 0.1\n  tick_s: 0.5"))
    for load in (load_profile, load_platform):
        with pytest.raises(ValueError) as info:
            load(path)
        message = str(info.value)
        assert str(path) in message and "duplicate key 'tick_s'" in message
        assert f"on line {first + 1} (first given on line {first})" in message
    path.write_text(text + "name: aibo\n")  # at the top level too
    with pytest.raises(ValueError, match=r"duplicate key 'name' on line \d+ \(first given on line 3\)"):
        load_profile(path)
    # the same key in two different mappings is no duplicate
    assert load_profile(profile_path("peoplebot")).body.height_m == 1.24


def test_a_profile_name_must_be_its_file_name_or_stated_as_a_copy(tmp_path):
    from mac_envs.platform import load_platform

    text = profile_path("peoplebot").read_text()
    renamed = tmp_path / "myrobot.yml"
    renamed.write_text(text)
    for load in (load_profile, load_platform):
        with pytest.raises(ValueError) as info:
            load(renamed)
        message = str(info.value)
        assert str(renamed) in message and "'peoplebot'" in message and "'myrobot.yml'" in message
        assert "copy_of: peoplebot" in message and "name: myrobot" in message
    # stated as a copy: it loads, as the PeopleBot
    renamed.write_text(text.replace("name: peoplebot", "name: peoplebot\ncopy_of: peoplebot"))
    assert load_profile(renamed) == load_profile("peoplebot") and load_profile(renamed).name == "peoplebot"
    assert load_platform(renamed) == load_profile("peoplebot").platform
    # a copy of another robot than its own name says is refused
    renamed.write_text(text.replace("name: peoplebot", "name: peoplebot\ncopy_of: aibo"))
    with pytest.raises(ValueError, match=r"myrobot\.yml: field 'copy_of' must be the profile's own name 'peoplebot'"):
        load_profile(renamed)
    # renamed in the file too: its own robot
    renamed.write_text(text.replace("name: peoplebot", "name: myrobot"))
    assert load_profile(renamed).name == "myrobot"
    # the shipped files keep their names
    for name in SHIPPED:
        assert yaml.safe_load(profile_path(name).read_text())["name"] == name
