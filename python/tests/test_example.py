"""The closed-loop example holds its distance to the wall."""
import pathlib
import re
import subprocess
import sys

EXAMPLE = pathlib.Path(__file__).resolve().parents[1] / "examples" / "follow_wall.py"


def test_follow_wall_holds_the_distance(tmp_path):
    result = subprocess.run([sys.executable, str(EXAMPLE), "--out", str(tmp_path), "--seed", "3", "--seconds", "12"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    rms = float(re.search(r"rms ([0-9.]+) mm", result.stdout).group(1))
    assert rms < 20.0, result.stdout
    rows = (tmp_path / "path.csv").read_text().splitlines()
    assert len(rows) == 1 + 1200 and (tmp_path / "summary.txt").is_file()


def test_follow_wall_usage_errors_exit_2(tmp_path):
    assert subprocess.run([sys.executable, str(EXAMPLE)], capture_output=True).returncode == 2
    assert subprocess.run([sys.executable, str(EXAMPLE), "--out", str(tmp_path), "--seconds", "-1"],
                          capture_output=True).returncode == 2


def test_the_python_frames_benchmark_runs(tmp_path):
    bench = EXAMPLE.parents[2] / "bench" / "python_frames.py"
    result = subprocess.run([sys.executable, str(bench), "--out", str(tmp_path), "--width", "64", "--height", "48",
                             "--seconds", "0.05"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "same_memory_every_access True" in result.stdout
    assert (tmp_path / "python-frames.csv").is_file()
    assert subprocess.run([sys.executable, str(bench)], capture_output=True).returncode == 2
