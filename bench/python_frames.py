#!/usr/bin/env python3
"""Frames in Python: what reading a channel costs, against copying it, and a
scenario run from Python against the same run by the command line.

    python bench/python_frames.py --out DIR [--width W --height H] [--seconds S] [--seed N]

needs the package (pip install .). Measured side by side in one process and
one run, best of several rounds; prints one line per figure and writes
DIR/python-frames.csv. The CPU is named next to the figures.
"""
import argparse
import csv
import pathlib
import platform
import shutil
import subprocess
import sys
import time

import sensorcl

ROOT = pathlib.Path(__file__).resolve().parents[1]


def cpu_name():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def best(fn, rounds, repeats):
    """Seconds per call, the best round of `rounds` (each `repeats` calls)."""
    times = []
    for _ in range(rounds):
        t = time.perf_counter()
        for _ in range(repeats):
            fn()
        times.append((time.perf_counter() - t) / repeats)
    return min(times)


def camera_frame(width, height, seed):
    scene = sensorcl.Scene()
    scene.add(sensorcl.make_plane(100, 100))
    world = sensorcl.World()
    camera = sensorcl.camera("cam", world.add_fixed(sensorcl.Pose((0, 0, 1.5), rpy_deg=(0, 20, 0))), rate_hz=10,
                             width_px=width, height_px=height, filters=[{"type": "srgb"}, {"type": "to_rgba8"}])
    manager = sensorcl.SensorManager(scene, world, seed=seed)
    manager.add_sensor(camera)
    manager.update()
    manager.flush()
    return camera.output.pop()


def scenario_seconds(scenario, seconds, seed, out, rounds=3):
    """Wall seconds of a run from Python and of the same run by the command
    line (same outputs), interleaved, best of `rounds` each. The command
    line's figure includes its process start and opening the devices."""
    cli = pathlib.Path(sensorcl.__file__).parent / "bin" / "sensorcl"
    command = [str(cli) if cli.is_file() else shutil.which("sensorcl") or "sensorcl"]
    python_s, cli_s = [], []
    for _ in range(rounds):
        t = time.perf_counter()
        frames = sum(1 for _ in sensorcl.load_scenario(scenario).run(seconds=seconds, seed=seed, out=out / "python"))
        python_s.append(time.perf_counter() - t)
        t = time.perf_counter()
        subprocess.run(command + ["run", str(scenario), "--seconds", str(seconds), "--seed", str(seed),
                                  "--out", str(out / "cli"), "--no-progress"], check=True, stdout=subprocess.DEVNULL)
        cli_s.append(time.perf_counter() - t)
    return min(python_s), min(cli_s), frames


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, type=pathlib.Path, help="output folder")
    parser.add_argument("--width", type=int, default=1920, help="camera width, px (> 0)")
    parser.add_argument("--height", type=int, default=1080, help="camera height, px (> 0)")
    parser.add_argument("--seconds", type=float, default=1.0, help="simulated seconds of the scenario run (> 0)")
    parser.add_argument("--seed", type=int, default=1, help="noise seed")
    parser.add_argument("--scenario", type=pathlib.Path, default=ROOT / "scenarios" / "quickstart.json")
    args = parser.parse_args(argv)
    if args.width <= 0 or args.height <= 0 or not args.seconds > 0:
        parser.error("--width, --height and --seconds must be > 0")
    args.out.mkdir(parents=True, exist_ok=True)

    frame = camera_frame(args.width, args.height, args.seed)
    color = frame["color"]
    view_s = best(lambda: frame["color"], 5, 200)
    copy_s = best(lambda: frame["color"].copy(), 5, 5)
    same = frame["color"].__array_interface__["data"][0] == color.__array_interface__["data"][0]
    python_s, cli_s, frames = scenario_seconds(args.scenario, args.seconds, args.seed, args.out)

    rows = [("cpu", cpu_name()), ("channel", f"color {color.shape} {color.dtype}"),
            ("channel_mb", f"{color.nbytes / 1e6:.1f}"), ("view_us", f"{view_s * 1e6:.2f}"),
            ("copy_us", f"{copy_s * 1e6:.0f}"), ("copy_over_view", f"{copy_s / view_s:.0f}"),
            ("same_memory_every_access", str(same)), ("scenario", str(args.scenario.name)),
            ("scenario_frames", str(frames)), ("python_run_s", f"{python_s:.2f}"), ("cli_run_s", f"{cli_s:.2f}"),
            ("python_over_cli", f"{python_s / cli_s:.3f}")]
    with open(args.out / "python-frames.csv", "w", newline="") as f:
        csv.writer(f).writerows([("figure", "value"), *rows])
    for key, value in rows:
        print(f"{key} {value}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except sensorcl.Error as e:
        print(f"python_frames: {e}", file=sys.stderr)
        sys.exit(1)
