"""Scenario files from Python: the same scenario and seed give the command
line's bytes, and the frames' arrays are the bytes in its files."""
import filecmp
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import sensorcl
from conftest import cli

SCENARIO = {
    "sensorcl": 1,
    "description": "a car driving past a wall and a box, with noisy sensors",
    "scene": {"objects": [
        {"name": "ground", "plane": {"size_m": [80, 80]}, "class_id": 1},
        {"name": "wall", "box": {"size_m": [20, 0.3, 3]}, "pose": {"xyz_m": [5, 4, 1.5]},
         "class_id": 2},
        {"name": "crate", "box": {"size_m": [1, 1, 1]}, "pose": {"xyz_m": [8, -3, 0.5]},
         "class_id": 3},
    ]},
    "bodies": [{"name": "car", "type": "vehicle", "pose": {"xyz_m": [0, 0, 0]},
                "inputs": {"speed_mps": 5.0, "steering_deg": 2.0}}],
    "rig": {"sensors": [
        {"name": "lidar", "type": "lidar", "mount": {"body": "car", "xyz_m": [0, 0, 1.8]},
         "timing": {"rate_hz": 10, "lag_s": 0.03, "window_s": 0.05},
         "params": {"columns": 180, "channels": 8, "vfov_min_deg": -20, "vfov_max_deg": 5},
         "noise": {"range_m": 0.02}},
        {"name": "cam", "type": "camera", "mount": {"body": "car", "xyz_m": [1, 0, 1.4]},
         "timing": {"rate_hz": 10}, "params": {"width_px": 64, "height_px": 48},
         "filters": [{"type": "pixel_noise", "sigma1": 0.03, "sigma2": 0.006}, {"type": "srgb"},
                     {"type": "to_rgba8"}]},
        {"name": "imu", "type": "imu", "mount": {"body": "car", "xyz_m": [0, 0, 1]}, "timing": {"rate_hz": 100},
         "noise": {"accel_mps2": {"white_stddev": [0.01, 0.01, 0.01]}}},
        {"name": "gps", "type": "gps", "mount": {"body": "car"}, "timing": {"rate_hz": 5, "lag_s": 0.1},
         "noise": {"white_stddev": [0.5, 0.5, 1.0]}},
    ]},
    "run": {"duration_s": 0.6, "step_s": 0.01, "seed": 4, "formats": ["files", "mcap"]},
}


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenario") / "drive.json"
    path.write_text(json.dumps(SCENARIO))
    return path


@pytest.fixture(scope="module")
def cli_run(scenario_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli")
    result = subprocess.run(cli() + ["run", str(scenario_file), "--out", str(out), "--seed", "11"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return out


def read_pcd(path):
    """A binary PCD (sensors/pointcloud_io.hpp) as a structured array."""
    data = path.read_bytes()
    end = data.index(b"DATA binary\n") + len(b"DATA binary\n")
    header = dict(line.split(" ", 1) for line in data[:end].decode().splitlines() if " " in line)
    names, sizes, types = header["FIELDS"].split(), header["SIZE"].split(), header["TYPE"].split()
    kinds = {"F": "f", "U": "u", "I": "i"}
    dtype = [(n, f"<{kinds[t]}{s}") for n, s, t in zip(names, sizes, types)]
    return np.frombuffer(data[end:], dtype=dtype, count=int(header["POINTS"]))


def test_a_run_gives_the_command_lines_bytes(scenario_file, cli_run, tmp_path):
    sim = sensorcl.load_scenario(scenario_file)
    frames = list(sim.run(seed=11, out=tmp_path))
    files = sorted(p.relative_to(cli_run) for p in cli_run.rglob("*") if p.is_file())
    assert len(files) > 10
    for name in files:
        if name.name == "plan.txt":  # names the scenario's path and the devices
            continue
        assert filecmp.cmp(cli_run / name, tmp_path / name, shallow=False), name
    manifest = (cli_run / "manifest.csv").read_text().splitlines()[1:]
    assert [f"{f.sensor},{f.sequence}" for f in frames] == [",".join(row.split(",")[:2]) for row in manifest]
    assert sim.summary["seed"] == 11 and sim.summary["frames"]["imu"] == 61
    assert not sim.summary["stopped"]


def test_frame_arrays_are_the_bytes_in_the_command_lines_files(scenario_file, cli_run, tmp_path):
    sim = sensorcl.load_scenario(scenario_file)
    lidar_frames = 0
    for frame in sim.run(seed=11, out=tmp_path, files=False, mcap=False):
        if frame.sensor == "lidar":
            points = sensorcl.lidar_points(frame)
            pcd = read_pcd(cli_run / "lidar" / f"{frame.sequence:06d}.pcd")
            for field in ("x", "y", "z", "intensity"):
                assert points[field].tobytes() == pcd[field].astype("<f4").tobytes(), field
            lidar_frames += 1
        if frame.sensor == "imu":
            row = (cli_run / "imu.csv").read_text().splitlines()[1 + frame.sequence].split(",")
            np.testing.assert_array_equal(frame["accel"].astype(np.float64),
                                          np.array(row[1:4], dtype=np.float32).astype(np.float64))
    assert lidar_frames == 6


def test_another_seed_changes_the_noise(scenario_file, tmp_path):
    def imu_samples(seed):
        sim = sensorcl.load_scenario(scenario_file)
        return [f["accel"].copy() for f in sim.run(seed=seed, out=tmp_path, files=False, mcap=False)
                if f.sensor == "imu"]
    a, b, again = imu_samples(1), imu_samples(2), imu_samples(1)
    assert all((x == y).all() for x, y in zip(a, again))
    assert any((x != y).any() for x, y in zip(a, b))


def test_stopping_early_closes_the_outputs(scenario_file, tmp_path):
    sim = sensorcl.load_scenario(scenario_file)
    for frame in sim.run(out=tmp_path, files=True, mcap=True):
        if frame.start >= 0.2:
            break
    assert sim.summary is not None and sim.summary["simulated_s"] < 0.3
    assert sim.summary["stopped"] and sim.summary["duration_s"] > sim.summary["simulated_s"]
    assert "stopped early" in sim.summary["text"]
    manifest = (tmp_path / "manifest.csv").read_text().splitlines()
    assert len(manifest) > 5
    assert (tmp_path / "run.mcap").read_bytes()[-8:] == b"\x89MCAP0\r\n"  # the footer magic: a complete file
    with pytest.raises(sensorcl.Error):
        sim.run()  # a scenario runs once


def test_bad_scenario_files_raise_with_where(tmp_path):
    bad = json.loads(json.dumps(SCENARIO))
    bad["rig"]["sensors"][0]["params"]["columns"] = -1
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad))
    with pytest.raises(sensorcl.Error) as info:
        sensorcl.load_scenario(path)
    assert info.value.where.endswith("/rig/sensors/0/params/columns")
    path.write_text("{\"sensorcl\": 1, ")
    with pytest.raises(sensorcl.Error):
        sensorcl.load_scenario(path)


DEVICE_SWEEP = r"""
import json, sys
import sensorcl
scenario = sys.argv[1]
def frames(devices):
    sim = sensorcl.load_scenario(scenario)
    return [(f.sensor, f.sequence, {k: f[k].tobytes() for k in f.keys()})
            for f in sim.run(seed=5, devices=devices, files=False, mcap=False, out=sys.argv[2])]
one, three = frames(1), frames(3)
assert len(one) == len(three) > 0
assert one == three, "frames differ between 1 and 3 devices"
print(len(one), "frames byte-identical on 1 and 3 devices")
"""


def test_frames_are_byte_identical_on_one_and_three_devices(scenario_file, tmp_path):
    env = dict(os.environ, POCL_DEVICES="pthread pthread pthread", POCL_MAX_PTHREAD_COUNT="1")
    result = subprocess.run([sys.executable, "-c", DEVICE_SWEEP, str(scenario_file), str(tmp_path)],
                            capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr
    assert "byte-identical" in result.stdout
