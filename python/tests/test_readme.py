"""The README's Python example runs as written (from the repository root)."""
import os
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def readme_python_example():
    text = (ROOT / "README.md").read_text()
    section = text.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(blocks) == 1
    return blocks[0]


def test_the_readme_example_runs(tmp_path, capsys, monkeypatch):
    code = readme_python_example().replace('"scenarios/quickstart.json"', repr(str(ROOT / "scenarios/quickstart.json")))
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    printed = capsys.readouterr().out
    assert "frames per sensor" in printed and "camera frames" in printed
    assert (tmp_path / "out/python/run.mcap").is_file()
    assert re.search(r"^top 3 0\.42", printed, re.M)  # lidar frames 0..3: available 0.12, ..., 0.42 s
