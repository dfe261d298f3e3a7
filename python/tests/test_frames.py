"""Frames against analytic answers, and how their arrays behave: no copies,
read-only, alive after their manager; callbacks and the GIL."""
import gc
import math
import threading
import time

import numpy as np
import pytest

import sensorcl
from conftest import first_frame, ground_scene, pinhole_ray

HEIGHT = 2.0
ELEVATIONS = [-5.0, -10.0, -20.0, -45.0]


def lidar_above_ground(devices, **params):
    scene = ground_scene()
    world = sensorcl.World()
    body = world.add_fixed(sensorcl.Pose((0, 0, HEIGHT)))
    lidar = sensorcl.lidar("top", body, rate_hz=10, columns=72, channels=len(ELEVATIONS), elevations_deg=ELEVATIONS,
                           h_divergence_mrad=0, v_divergence_mrad=0, sample_radius=1, **params)
    manager = sensorcl.SensorManager(scene, world, devices, seed=3)
    manager.add_sensor(lidar)
    return first_frame(manager, lidar)


def test_lidar_above_a_plane_returns_the_analytic_ranges(devices):
    frame = lidar_above_ground(devices)
    assert frame.sensor == "top"
    ranges = frame["range"]
    assert ranges.shape == (len(ELEVATIONS), 72, 1)  # channels x columns x returns
    for ring, elevation in enumerate(ELEVATIONS):
        expected = HEIGHT / math.sin(math.radians(-elevation))
        np.testing.assert_allclose(ranges[ring, :, 0], expected, rtol=2e-5)
    points = sensorcl.lidar_points(frame)
    assert len(points) == 72 * len(ELEVATIONS)
    np.testing.assert_allclose(points["z"], -HEIGHT, atol=2e-4)  # sensor frame: the ground 2 m below
    assert set(points["class"]) == {7} and set(points["instance"]) == {0}
    np.testing.assert_allclose(frame.pose_start[:3, 3], (0, 0, HEIGHT))


def test_depth_camera_of_a_wall_matches_the_analytic_depth(devices):
    distance, width, height, hfov = 4.0, 64, 48, math.radians(90)
    scene = sensorcl.Scene()
    scene.add(sensorcl.make_box((0.1, 50, 50)), sensorcl.Pose((distance + 0.1, 0, 0)))
    world = sensorcl.World()
    camera = sensorcl.depth_camera("depth", world.add_fixed(), rate_hz=10, width_px=width, height_px=height,
                                   hfov_deg=90)
    manager = sensorcl.SensorManager(scene, world, devices)
    manager.add_sensor(camera)
    image = first_frame(manager, camera)["range"]
    assert image.shape == (height, width, 1) and image.dtype == np.float32
    expected = np.array([[distance * np.linalg.norm(pinhole_ray(u, v, width, height, hfov)) for u in range(width)]
                         for v in range(height)])
    np.testing.assert_allclose(image[:, :, 0], expected, rtol=1e-5)


def camera_run(devices, width=320, height=240):
    scene = ground_scene()
    world = sensorcl.World()
    camera = sensorcl.camera("cam", world.add_fixed(sensorcl.Pose((0, 0, 1.5), rpy_deg=(0, 20, 0))), rate_hz=10,
                             width_px=width, height_px=height,
                             filters=[{"type": "srgb"}, {"type": "to_rgba8"}])
    manager = sensorcl.SensorManager(scene, world, devices)
    manager.add_sensor(camera)
    return manager, world, camera


def test_arrays_are_read_only_views_of_the_frame(devices):
    manager, _, camera = camera_run(devices)
    frame = first_frame(manager, camera)
    rgba = frame["rgba8"]
    assert rgba.shape == (240, 320, 4) and rgba.dtype == np.uint8
    assert not rgba.flags.writeable
    with pytest.raises(ValueError):
        rgba[0, 0, 0] = 1
    # Every access is a view of the same memory (the frame's), no copy: NumPy's base is
    # nanobind's ndarray, whose owner (a capsule) holds the frame.
    again = frame["rgba8"]
    assert again.__array_interface__["data"][0] == rgba.__array_interface__["data"][0]
    assert type(rgba.base.obj).__name__ == "nb_ndarray"
    mine = rgba.copy()
    mine[0, 0, 0] = 1
    assert mine.flags.writeable
    assert frame["instance"].dtype == np.uint32 and frame["depth"].dtype == np.float32


def test_arrays_outlive_their_manager(devices):
    manager, world, camera = camera_run(devices)
    frame = first_frame(manager, camera)
    depth = frame["depth"]
    before = depth.copy()
    del manager, world, camera, frame
    gc.collect()
    # Other allocations must not reuse the frame's memory while the array lives.
    junk = [np.full(before.shape, 123.0, np.float32) for _ in range(20)]
    np.testing.assert_array_equal(depth, before)
    del junk


def test_a_raising_callback_stops_the_update_with_its_exception(devices):
    world = sensorcl.World()
    imu = sensorcl.imu("imu", world.add_fixed(), rate_hz=100)
    manager = sensorcl.SensorManager(sensorcl.Scene(), world, devices)
    manager.add_sensor(imu)
    seen = []

    def callback(frame):
        seen.append(frame.sequence)
        if frame.sequence == 3:
            raise ValueError("controller gave up")

    imu.output.on_frame(callback)
    manager.update()
    with pytest.raises(ValueError, match="controller gave up"):
        for _ in range(10):
            world.step(0.01)
            manager.update()
    assert seen == [0, 1, 2, 3]
    assert world.time == pytest.approx(0.03)
    # Frames delivered before the exception are still there.
    assert [imu.output.pop().sequence for _ in range(4)] == [0, 1, 2, 3]


def test_the_gil_is_released_while_the_engine_renders(devices):
    manager, world, camera = camera_run(devices, 1280, 720)
    manager.update()  # builds the kernels
    manager.flush()
    ticks, stop = [], threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())

    thread = threading.Thread(target=count)
    thread.start()
    time.sleep(0.05)
    t0 = time.perf_counter()
    for _ in range(3):
        world.step(0.1)
        manager.update()
    manager.flush()
    t1 = time.perf_counter()
    stop.set()
    thread.join()
    assert camera.output.delivered >= 3
    during = sum(1 for t in ticks if t0 < t < t1)
    assert t1 - t0 > 0.05 and during > 1000, (t1 - t0, during)


def test_frames_arrive_when_available_never_earlier(devices):
    world = sensorcl.World()
    body = world.add_kinematic(sensorcl.Pose((0, 0, 2)), linear_velocity=(1, 0, 0))
    lidar = sensorcl.lidar("top", body, rate_hz=10, lag_s=0.05, window_s=0.02, columns=36, channels=4)
    manager = sensorcl.SensorManager(ground_scene(), world, devices)
    manager.add_sensor(lidar)
    seen = []
    lidar.output.on_frame(lambda f: seen.append((f.available, world.time)))
    manager.update()
    for _ in range(50):
        world.step(0.01)
        manager.update()
    assert len(seen) == 5  # frames 0..4 are available at 0.07, 0.17, ..., 0.47 s
    for available, now in seen:
        assert available <= now + 1e-9 and now - available < 0.01 + 1e-9


def test_an_external_world_fed_from_python_moves_the_sensor(devices):
    world = sensorcl.ExternalWorld()
    body = world.add_body(sensorcl.Pose((0, 0, 1.0)))
    lidar = sensorcl.lidar("down", body, rate_hz=10, columns=8, channels=1, elevations_deg=[-90], hfov_deg=360,
                           h_divergence_mrad=0, v_divergence_mrad=0, sample_radius=1)
    manager = sensorcl.SensorManager(ground_scene(), world, devices)
    manager.add_sensor(lidar)
    heights = {}
    lidar.output.on_frame(lambda f: heights.update({f.sequence: (f["range"].mean(), f.pose_start[2, 3])}))
    for step in range(31):  # t = 0 ... 0.3 s, rising 1 m/s from 1 m
        t = step * 0.01
        world.set_time(t)
        world.set_state(body, sensorcl.Pose((0, 0, 1.0 + t)), linear_velocity=(0, 0, 1))
        manager.update()
    assert sorted(heights) == [0, 1, 2, 3]
    for k, (measured, z) in heights.items():
        assert z == pytest.approx(1.0 + 0.1 * k)
        assert measured == pytest.approx(1.0 + 0.1 * k, rel=1e-5)
    with pytest.raises(sensorcl.Error):
        world.set_time(0.1)  # backwards


def test_callbacks_may_return_values_and_chains_fix_at_the_first_update(devices):
    world = sensorcl.World()
    imu = sensorcl.imu("imu", world.add_fixed(), rate_hz=100)
    manager = sensorcl.SensorManager(sensorcl.Scene(), world, devices)
    manager.add_sensor(imu)
    imu.output.on_frame(lambda f: (f.start, f["accel"]))  # the result is dropped with the GIL held
    manager.update()
    for _ in range(5):
        world.step(0.01)
        manager.update()
    assert imu.output.delivered == 6
    with pytest.raises(sensorcl.Error, match="filter chain is fixed"):
        imu.add_access_point("late")
    imu.output.on_frame(None)
    world.step(0.01)
    manager.update()
    assert imu.output.delivered == 7


def test_radar_driving_at_a_wall_sees_its_range_and_closing_speed(devices):
    # A wall 30 m ahead (its face at x = 30), the radar driving at it at 12 m/s.
    scene = sensorcl.Scene()
    scene.add(sensorcl.make_box((0.5, 40, 5)), sensorcl.Pose((30.5, 0, 0)), user_id=4, class_id=9)
    world = sensorcl.World()
    body = world.add_kinematic(sensorcl.Pose((0, 0, 0)), linear_velocity=(12, 0, 0))
    radar = sensorcl.radar("front", body, rate_hz=10, hfov_deg=4, azimuth_resolution_deg=4, vfov_deg=2,
                           rays_per_bin=8, elevation_rays=4, bandwidth_mhz=300, noise={"range_m": 0})
    manager = sensorcl.SensorManager(scene, world, devices, seed=3)
    manager.add_sensor(radar)
    for _ in range(2):  # the frame collects over its chirp sequence (6.4 ms) first
        world.step(0.005)
        manager.update()
    manager.flush()
    frame = radar.output.pop()
    assert frame is not None and frame.sequence == 0
    detections = sensorcl.radar_detections(frame)
    assert len(detections) == 1
    d = detections[0]
    window = frame.end - frame.start  # the chirp sequence; rays meet the wall at its middle
    assert abs(d["range"] - (30 - 12 * window / 2)) <= 0.25  # within half a range cell (0.5 m)
    resolution = 299792458 / 76.5e9 / (2 * 128 * 50e-6)
    assert abs(d["radial_velocity"] + 12) <= resolution
    assert d["instance"] == 0 and d["class"] == 9
    assert frame["detections"].shape == (8, 10)  # one bin x max_detections, 10 values each


def test_radar_clusters_filter_gives_one_object_per_car(devices):
    # Two 4.5 m cars side-on 25 m ahead, 8 m either side: DBSCAN over the
    # detections (eps 1.5 m) gives two objects, each on its car.
    scene = sensorcl.Scene()
    left = scene.add(sensorcl.make_box((0.9, 2.25, 0.75)), sensorcl.Pose((25.9, 8, 0)), class_id=3)
    right = scene.add(sensorcl.make_box((0.9, 2.25, 0.75)), sensorcl.Pose((25.9, -8, 0)), class_id=3)
    world = sensorcl.World()
    body = world.add_fixed(sensorcl.Pose((0, 0, 0)))
    radar = sensorcl.radar("front", body, rate_hz=10, hfov_deg=60, azimuth_resolution_deg=2, vfov_deg=10,
                           reference_range_m=200)
    sensorcl.add_filter(radar, "radar_clusters", eps_m=1.5, min_points=2)
    with pytest.raises(sensorcl.Error, match="eps"):
        sensorcl.add_filter(radar, "radar_clusters", eps_m=0)
    manager = sensorcl.SensorManager(scene, world, devices, seed=3)
    manager.add_sensor(radar)
    for _ in range(2):
        world.step(0.005)
        manager.update()
    manager.flush()
    frame = radar.output.pop()
    objects = sensorcl.radar_objects(frame)
    assert len(objects) == 2
    assert sorted(objects["instance"].tolist()) == sorted([left, right])
    for o in objects:
        assert abs(o["x"] - 25) < 0.75 and abs(abs(o["y"]) - 8) < 1.2
        assert o["instance"] == (left if o["y"] > 0 else right)
    labels = frame["cluster"].reshape(-1)
    assert int((labels != 0xFFFFFFFF).sum()) == int(objects["members"].sum())


def test_fog_turns_far_lidar_returns_into_fog_returns(devices):
    # In 15 m fog the ground 57 m out (2 deg down from 2 m) is lost behind the
    # fog's own return a few metres out, which has no surface ids.
    scene = ground_scene()
    scene.set_atmosphere(fog_mor_m=15)
    assert scene.fog_mor_m == 15
    world = sensorcl.World()
    body = world.add_fixed(sensorcl.Pose((0, 0, HEIGHT)))
    lidar = sensorcl.lidar("top", body, rate_hz=10, columns=36, channels=2, elevations_deg=[-30, -2],
                           h_divergence_mrad=0, v_divergence_mrad=0, sample_radius=1)
    manager = sensorcl.SensorManager(scene, world, devices, seed=3)
    manager.add_sensor(lidar)
    points = sensorcl.lidar_points(first_frame(manager, lidar))
    fog = points[points["instance"] == 0xFFFFFFFF]
    assert len(fog) >= 36 and np.all(np.hypot(fog["x"], fog["y"]) < 10)
