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
