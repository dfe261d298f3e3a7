#!/usr/bin/env python3
"""Closed loop from Python: a car holds a set distance to a wall on its left,
steered by a controller that sees nothing but lidar frames.

The world steps at 100 Hz; after each step the manager delivers the frames
whose availability time (end of the scan + lag) has come, and only those:
the controller never reads the future. From each frame it fits a line to the
returns on the left (sensor frame: x forward, y left), takes the distance
and the angle to the wall, and sets the steering for the next steps. The
car starts 3.5 m from the wall, at an angle, and should settle at 2 m.

    python python/examples/follow_wall.py --out out/follow_wall [--seed N]

writes DIR/path.csv (t, x, y, yaw, true distance, measured distance,
steering) and DIR/summary.txt, and prints the distance error after settling.
"""
import argparse
import math
import pathlib
import sys

import numpy as np

import sensorcl

WALL_Y = 5.0          # the wall's near face, world y (m)
WALL_LENGTH = 200.0
TARGET = 2.0          # distance to hold, from the lidar to the wall (m)
SPEED = 4.0           # m/s
LIDAR_HEIGHT = 1.0
SETTLE_S = 8.0        # the error is measured after this


def build(seed):
    scene = sensorcl.Scene()
    scene.add(sensorcl.make_plane(WALL_LENGTH + 50, 60), user_id=1, class_id=1)
    scene.add(sensorcl.make_box((WALL_LENGTH / 2, 0.1, 1.5)), sensorcl.Pose((WALL_LENGTH / 2 - 10, WALL_Y + 0.1, 1.5)),
              user_id=2, class_id=2)
    world = sensorcl.World()
    car = world.add_vehicle(sensorcl.Pose((0, WALL_Y - 3.5, 0), rpy_deg=(0, 0, 10)), wheelbase=2.7)
    # A 2-D scan: 4 rings near the horizon, 360 columns, 10 Hz, 50 ms lag, 2 cm range noise.
    lidar = sensorcl.lidar("scan", car, xyz_m=(1.0, 0, LIDAR_HEIGHT), rate_hz=10, lag_s=0.05, window_s=0.1,
                           columns=360, channels=4, elevations_deg=[-2, 0, 2, 4], max_range_m=30, noise={"range_m": 0.02})
    manager = sensorcl.SensorManager(scene, world, seed=seed)
    manager.add_sensor(lidar)
    return scene, world, car, lidar, manager


def wall_from_scan(frame):
    """Distance and angle of the wall from one frame, or None when unseen."""
    points = frame["points"]
    keep = (points["valid"] > 0) & (points["y"] > 0.3) & (np.abs(points["x"]) < 6) & (np.abs(points["z"]) < 0.8)
    x, y = points["x"][keep].astype(np.float64), points["y"][keep].astype(np.float64)
    if len(x) < 10:
        return None
    slope, offset = np.polyfit(x, y, 1)  # y = offset + slope x in the sensor frame
    return offset / math.hypot(1.0, slope), math.atan(slope)


def steering(distance, angle):
    # Too far (distance > target) or heading away (angle > 0): turn left, towards the wall.
    return float(np.clip(0.25 * (distance - TARGET) + 1.2 * angle, -0.5, 0.5))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, type=pathlib.Path, help="output folder")
    parser.add_argument("--seed", type=int, default=1, help="noise seed")
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated seconds (> 0)")
    args = parser.parse_args(argv)
    if not args.seconds > 0:
        parser.error("--seconds must be > 0")

    scene, world, car, lidar, manager = build(args.seed)
    args.out.mkdir(parents=True, exist_ok=True)
    rows, errors = [], []
    steer, measured, dt = 0.0, float("nan"), 0.01
    world.set_vehicle_input(car, SPEED, steer)
    manager.update()
    for _ in range(int(round(args.seconds / dt))):
        world.step(dt)
        manager.update()
        while (frame := lidar.output.pop()) is not None:
            assert frame.available <= world.time + 1e-9, "a frame before its time"
            wall = wall_from_scan(frame)
            if wall is not None:
                measured = wall[0]
                steer = steering(*wall)
                world.set_vehicle_input(car, SPEED, steer)
        state = world.state(car)
        m = state.pose.matrix()
        lidar_y = (m @ np.array([1.0, 0, LIDAR_HEIGHT, 1]))[1]
        yaw = math.atan2(m[1, 0], m[0, 0])
        true_distance = WALL_Y - lidar_y
        rows.append((world.time, m[0, 3], m[1, 3], yaw, true_distance, measured, steer))
        if world.time >= SETTLE_S:
            errors.append(true_distance - TARGET)

    with open(args.out / "path.csv", "w") as f:
        f.write("t_s,x_m,y_m,yaw_rad,distance_m,measured_m,steering_rad\n")
        for r in rows:
            f.write(",".join(f"{v:.6f}" for v in r) + "\n")
    errors = np.array(errors)
    summary = (f"follow_wall: seed {args.seed}, {args.seconds:g} s, target {TARGET} m, "
               f"{lidar.output.delivered} lidar frames\n")
    if len(errors):
        rms = math.sqrt((errors ** 2).mean())
        summary += (f"distance error after {SETTLE_S:g} s: mean {1e3 * errors.mean():+.1f} mm, "
                    f"rms {1e3 * rms:.1f} mm, max |error| {1e3 * np.abs(errors).max():.1f} mm\n")
    (args.out / "summary.txt").write_text(summary)
    print(summary, end="")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except sensorcl.Error as e:
        print(f"follow_wall: {e}", file=sys.stderr)
        sys.exit(1)
