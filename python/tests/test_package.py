"""The package itself: version, stubs, the command line, errors."""
import pathlib
import subprocess

import numpy as np
import pytest

import sensorcl
from conftest import cli, first_frame


def test_version_matches_the_project():
    text = (pathlib.Path(__file__).resolve().parents[2] / "CMakeLists.txt").read_text()
    assert f"VERSION {sensorcl.version()} " in text
    assert sensorcl.__version__ == sensorcl.version()


def test_type_stubs_ship_with_the_module():
    stub = pathlib.Path(sensorcl._sensorcl.__file__).parent / "_sensorcl.pyi"
    assert stub.is_file()
    text = stub.read_text()
    assert "class SensorManager" in text and "def update(self) -> None" in text


def test_the_command_line_ships_with_the_package():
    result = subprocess.run(cli() + ["presets"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "VLP-16" in result.stdout
    assert subprocess.run(cli() + ["--no-such-option"], capture_output=True).returncode == 2


def test_error_is_a_runtime_error_with_its_parts():
    with pytest.raises(sensorcl.Error) as info:
        sensorcl.lidar("top", columns=0)
    assert isinstance(info.value, RuntimeError)
    assert "/params/columns" in info.value.where
    assert "columns" in str(info.value)
    assert info.value.reason in str(info.value)


@pytest.mark.parametrize("make", [
    lambda: sensorcl.lidar("top", colums=10),                      # misspelt key
    lambda: sensorcl.lidar("top", columns="many"),                  # wrong type
    lambda: sensorcl.camera("c", width_px=-3),                      # out of range
    lambda: sensorcl.sensor("sonar", "s"),                          # unknown type
    lambda: sensorcl.sensor(name="s", preset="no-such-preset"),     # unknown preset
    lambda: sensorcl.lidar("top", rate_hz=0),                       # impossible timing
    lambda: sensorcl.Pose.from_matrix(np.diag([2.0, 1, 1, 1])),     # not rigid
    lambda: sensorcl.Pose((0, 0, 0), quaternion_wxyz=(0, 0, 0, 0)),  # zero quaternion
    lambda: sensorcl.load_scenario("/no/such/scenario.json"),
    lambda: sensorcl.World().step(-1.0),
    lambda: sensorcl.World().state(3),
    lambda: sensorcl.Scene().add_instance(5),
    lambda: sensorcl.Mesh(np.zeros((3, 3), np.float32), np.array([[0, 1, 7]], np.uint32)),
    lambda: sensorcl.DeviceSet.open(kind="gpu", indices=[99]),
    lambda: sensorcl.import_asset("/no/such/model.glb"),
])
def test_bad_input_raises_sensorcl_error(make):
    with pytest.raises(sensorcl.Error):
        make()


@pytest.mark.parametrize("make", [
    lambda: sensorcl.Pose((1, 2)),
    lambda: sensorcl.lidar("top", body="car"),
    lambda: sensorcl.lidar("top", columns=object()),
    lambda: sensorcl.SensorManager(sensorcl.Scene(), 5),
    lambda: sensorcl.make_box("big"),
    lambda: sensorcl.World().set_vehicle_input("car", 1, 2),
])
def test_wrong_types_raise_type_error(make):
    with pytest.raises(TypeError):
        make()


def test_missing_channel_is_a_key_error(devices):
    world = sensorcl.World()
    imu = sensorcl.imu("imu", world.add_fixed(), rate_hz=100)
    manager = sensorcl.SensorManager(sensorcl.Scene(), world, devices)
    manager.add_sensor(imu)
    frame = first_frame(manager, imu)
    assert "accel" in frame and "points" not in frame
    with pytest.raises(KeyError):
        frame["points"]
