"""The shipped Python examples run to their end."""

import subprocess
import sys

import pytest

from conftest import ROOT


@pytest.mark.parametrize("example", ["quickstart.py", "online_loop.py"])
def test_the_example_runs(tmp_path, example):
    done = subprocess.run([sys.executable, str(ROOT / "examples" / "python" / example)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "y1" in done.stdout
    assert list(tmp_path.iterdir()) == [], "an example writes nothing into the current folder"


def test_the_readme_example_runs(monkeypatch, capsys):
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## From Python"):]
    code = section[section.index("```python") + len("```python"):]
    code = code[:code.index("```")]
    monkeypatch.chdir(ROOT)
    exec(compile(code, "README.md", "exec"), {})
    assert "solved" in capsys.readouterr().out
