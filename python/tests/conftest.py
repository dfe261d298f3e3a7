"""Shared pieces of the Python tests: the repository root, the command
line, and small scenes with analytic answers."""
import math
import os
import pathlib
import shutil

import numpy as np
import pytest

import sensorcl

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cli() -> list:
    """The `sensorcl` command line of this package (SENSORCL_CLI overrides)."""
    if "SENSORCL_CLI" in os.environ:
        return [os.environ["SENSORCL_CLI"]]
    packaged = pathlib.Path(sensorcl.__file__).parent / "bin" / "sensorcl"
    if packaged.is_file():
        return [str(packaged)]
    found = shutil.which("sensorcl")
    if found:
        return [found]
    pytest.fail("no sensorcl command line: install the package (pip install .) or set SENSORCL_CLI")


@pytest.fixture(scope="session")
def devices():
    return sensorcl.DeviceSet.open()


def ground_scene(size=200.0):
    """A square ground plane at z = 0 (normal +z)."""
    scene = sensorcl.Scene()
    scene.add(sensorcl.make_plane(size, size), user_id=1, class_id=7)
    return scene


def pinhole_ray(u, v, width, height, hfov_rad):
    """The depth camera's pinhole ray of pixel (u, v) (sensors/depth_camera.hpp)."""
    f = (width / 2) / math.tan(hfov_rad / 2)
    return np.array([1.0, -(u + 0.5 - width / 2) / f, -(v + 0.5 - height / 2) / f])


def first_frame(manager, sensor):
    """The first update of a manager, rendered and delivered: sensor's frame 0."""
    manager.update()
    manager.flush()
    frame = sensor.output.pop()
    assert frame is not None and frame.sequence == 0
    return frame
