"""A cached unit is checked against its spec (role, grid, hash), and ``drive`` checks its arguments before training.

Each unit ``train_unit`` trains gets a record next to its model file (``unit.json``: role, grid, algorithm and
unit hash, written once, atomically); every load compares the file's weights, spaces and grid with the record
and with what was asked for, so a swapped or misfiled unit file is refused, naming the file.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from sb3_mac.experiments import unit_training
from sb3_mac.experiments.unit_training import UNIT_RECORD, load_unit, train_unit
from sb3_mac.mac.units import UnitMismatch, unit_hash

SETTINGS = dict(seed=0, n_timesteps=200, config="defaults")


def _units(folder):
    camera, camera_path = train_unit("foster_ac", "camera", (3, 3), folder, **SETTINGS)
    navigation, navigation_path = train_unit("foster_ac", "navigation", (3, 3), folder, **SETTINGS)
    wide, wide_path = train_unit("foster_ac", "navigation", (4, 3), folder, **SETTINGS)
    return (camera, camera_path), (navigation, navigation_path), (wide, wide_path)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """Three small units in one cache (camera 3x3, navigation 3x3 and 4x3), trained once for the module."""
    folder = tmp_path_factory.mktemp("units")
    return folder, _units(folder)


def _fresh(trained, tmp_path):
    """A copy of the module's cache to spoil."""
    folder = tmp_path / "units"
    shutil.copytree(trained[0], folder)
    return folder, _units(folder)


def test_each_unit_records_its_role_grid_algorithm_and_hash_next_to_its_model(trained):
    _, units = trained
    for (model, path), role, grid in zip(units, ("camera", "navigation", "navigation"), ((3, 3), (3, 3), (4, 3))):
        record = json.loads((path.parent / UNIT_RECORD).read_text())
        assert record == {
            "algo": "foster_ac",
            "role": role,
            "grid": list(grid),
            "unit_hash": unit_hash(model, role, grid),
            "model": path.name,
        }
        assert (model.mac_role, model.mac_grid, model.mac_hash) == (role, grid, record["unit_hash"])
        again = load_unit(path, "foster_ac", role, grid)
        assert again.mac_hash == model.mac_hash and again.mac_role == role


def test_a_cached_unit_file_swapped_for_another_units_is_refused_naming_the_file(trained, tmp_path):
    folder, ((_, camera_path), (_, navigation_path), (_, wide_path)) = _fresh(trained, tmp_path)
    shutil.copyfile(navigation_path, wide_path)  # the 3x3 navigation unit filed as the 4x3 one
    with pytest.raises(UnitMismatch, match=r"grid 3x3.*expected 4x3") as error:
        train_unit("foster_ac", "navigation", (4, 3), folder, **SETTINGS)
    assert str(wide_path) in str(error.value)
    shutil.copyfile(camera_path, navigation_path)  # a camera unit filed as the 3x3 navigation unit: same spaces
    with pytest.raises(UnitMismatch) as error:
        train_unit("foster_ac", "navigation", (3, 3), folder, **SETTINGS)
    message = str(error.value)
    assert str(navigation_path) in message and "unit hash" in message
    assert json.loads((navigation_path.parent / UNIT_RECORD).read_text())["unit_hash"] in message  # expected


def test_a_unit_asked_for_in_another_role_or_grid_is_refused_even_of_the_same_grid(trained):
    _, ((_, camera_path), _, (_, wide_path)) = trained
    with pytest.raises(UnitMismatch, match=r"camera unit.*asked for a navigation unit") as error:
        load_unit(camera_path, "foster_ac", "navigation", (3, 3))
    assert str(camera_path) in str(error.value)
    with pytest.raises(UnitMismatch, match=r"4x3.*asked for.*3x3|3x3.*4x3"):
        load_unit(wide_path, "foster_ac", "navigation", (3, 3))
    with pytest.raises(UnitMismatch, match=r"ppo"):
        load_unit(camera_path, "ppo", "camera", (3, 3))


def test_a_record_filed_under_another_spec_is_refused(trained, tmp_path):
    folder, (_, (_, navigation_path), _) = _fresh(trained, tmp_path)
    record = navigation_path.parent / UNIT_RECORD
    record.write_text(json.dumps({**json.loads(record.read_text()), "role": "camera"}))
    with pytest.raises(UnitMismatch, match=r"records a camera unit") as error:
        train_unit("foster_ac", "navigation", (3, 3), folder, **SETTINGS)
    assert str(record) in str(error.value)


def test_a_cache_from_before_the_records_is_checked_by_its_grid_error_then_recorded(trained, tmp_path):
    """A run folder without a record (trained before records were kept): the file's exhaustive error on its
    spec's grid must be the one its result.json holds; then it is recorded. A swapped one is refused."""
    folder, (_, (navigation, navigation_path), _) = _fresh(trained, tmp_path)
    (navigation_path.parent / UNIT_RECORD).unlink()
    again, _ = train_unit("foster_ac", "navigation", (3, 3), folder, **SETTINGS)
    assert again.mac_hash == navigation.mac_hash
    assert json.loads((navigation_path.parent / UNIT_RECORD).read_text())["unit_hash"] == navigation.mac_hash
    (navigation_path.parent / UNIT_RECORD).unlink()
    random = unit_training.algorithm("foster_ac").load(navigation_path, device="cpu")
    w, z = random.policy.numpy_weights()
    w[:] = 0.0
    z[:] = 0.0
    z[1] = 1.0  # always "backward": the grid error of result.json is not this file's
    random.save(navigation_path)
    with pytest.raises(UnitMismatch, match=r"exhaustive grid error") as error:
        train_unit("foster_ac", "navigation", (3, 3), folder, **SETTINGS)
    assert str(navigation_path) in str(error.value)
    assert not (navigation_path.parent / UNIT_RECORD).exists()  # nothing recorded for a file that does not fit


# ------------------------------------------------------------------------------------------ drive
@pytest.fixture
def quick_training(monkeypatch):
    """drive's units trained for 200 steps (class defaults), so that a test can run the whole command."""
    settings = dict(n_timesteps=200, config="defaults")
    monkeypatch.setattr(unit_training, "mac_unit_training", lambda algo, role, grid, **gamma: settings)


def test_drive_refuses_a_swapped_cached_unit_instead_of_printing_its_old_grid_error(tmp_path, quick_training, capsys):
    from sb3_mac.drive import main

    args = ["--robots", "aibo", "--bearings", "0", "--camera-grid", "3", "3", "--navigation-grid", "3", "3"]
    args += ["--max-steps", "5", "--output", str(tmp_path)]
    assert main(args) == 0
    zips = {p.name: p for p in (tmp_path / "units").rglob("*.zip")}
    shutil.copyfile(zips["CameraGrid-v0.zip"], zips["NavigationGrid-v0.zip"])
    capsys.readouterr()
    assert main(args) == 1
    captured = capsys.readouterr()
    assert "exhaustive grid error" not in captured.out  # no unit is reported, the swapped one least
    assert str(zips["NavigationGrid-v0.zip"]) in captured.err and "unit hash" in captured.err


def test_drive_prints_a_short_header_one_short_line_per_run_and_a_summary(
    tmp_path, quick_training, capsys, monkeypatch
):
    """The default robots and bearings (small units, few ticks): at most 25 lines, stdout and stderr together,
    none over 100 characters; the unit hashes once each, the same for a second training of the same seed. Run
    from its own folder with a short output path, as a user runs it (a temporary folder's long path would be the
    only long line)."""
    from sb3_mac.drive import WIDTH, main

    monkeypatch.chdir(tmp_path)
    small = ["--camera-grid", "3", "3", "--navigation-grid", "3", "3", "--max-steps", "5"]
    assert main([*small, "--output", "a"]) == 0
    captured = capsys.readouterr()
    lines = (captured.out + captured.err).splitlines()
    assert len(lines) <= 25 and max(map(len, lines)) <= WIDTH, "\n".join(lines)
    units = [line for line in lines if "unit hash" in line]
    assert [line.split()[0] for line in units] == ["camera", "navigation"]
    runs = [line for line in lines if line.startswith(("peoplebot", "aibo"))]
    assert len(runs) == 6 and all(" deg " in line and "step_limit" in line for line in runs)
    assert any("goal entry cm" in line for line in lines) and any("goal-entry distance" in line for line in lines)
    assert lines[-1] == f"trajectories: {Path('a') / 'trajectories.png'}"
    assert any(line.startswith("summary: 6 runs") for line in lines)
    assert (tmp_path / "a" / "trajectories.png").stat().st_size > 1000
    assert main([*small, "--output", "b"]) == 0  # trained again, elsewhere: the same hashes
    again = [line for line in capsys.readouterr().out.splitlines() if "unit hash" in line]
    assert again == units


def test_drive_shows_a_progress_bar_only_on_a_terminal(tmp_path):
    import io

    from sb3_mac.drive import progress_bar

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    settings = {**SETTINGS, "n_timesteps": 2000}
    for stream, shown in ((Terminal(), True), (io.StringIO(), False)):
        bar, hook = progress_bar("camera", (3, 3), 2000, stream)
        told = []
        model, _ = train_unit("foster_ac", "camera", (3, 3), tmp_path / str(shown), progress=told.append, **settings)
        for steps in told:
            hook(steps)
        assert told[-1] == 2000 == model.num_timesteps and told == sorted(told) and len(told) >= 2
        assert bar.n == (2000 if shown else 0)  # a bar not shown counts nothing
        bar.close()
        assert ("training the camera unit 3x3" in stream.getvalue()) is shown


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--max-steps", "0"], "--max-steps must be a number of ticks >= 1, got 0"),
        (["--bearings", "0", "400"], "--bearings must be angles in [-180, 180] deg, got 400"),
        (["--bearings", "nan"], "--bearings must be angles in [-180, 180] deg, got nan"),
        (["--seed", "-1"], "--seed must be an integer >= 0"),
        (["--camera-grid", "1", "5"], "--camera-grid: grid nx must be an integer >= 3, got 1"),
        (["--navigation-grid", "5", "0"], "--navigation-grid: grid ny must be an integer >= 3, got 0"),
        (["--robots", "nosuchbot"], "unknown robot profile 'nosuchbot'"),
        (
            ["--algo", "unknown"],
            "--algo 'unknown' is not one of the MAC's algorithms: "
            "a2c, dqn, dyna_q, foster_ac, ppo, q_lambda, q_learning, rmax",  # the learner table's, tabular ones too
        ),
        (["--controller", "greedy"], "--controller: controller 'greedy': expected 'paper', 'ours'"),
    ],
)
def test_drive_checks_every_argument_before_any_training(monkeypatch, tmp_path, capsys, arguments, message):
    from sb3_mac import drive

    def no_training(*args, **kwargs):
        raise AssertionError("trained before checking the arguments")

    monkeypatch.setattr(unit_training, "train_mac_unit", no_training)
    monkeypatch.setattr(unit_training, "train_unit", no_training)
    with pytest.raises(SystemExit) as exit_info:
        drive.main([*arguments, "--output", str(tmp_path)])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "units").exists()
