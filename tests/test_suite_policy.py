"""The suite's own rules, as pyproject.toml sets them: a leaked resource fails it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

LEAKS = '''
import gc


def test_leaks_a_file():
    open(__file__)
    gc.collect()
'''

CLOSES = '''
def test_closes_its_file():
    with open(__file__) as f:
        f.read()
'''


def _pytest(tmp_path: Path, name: str, text: str) -> subprocess.CompletedProcess[str]:
    test = tmp_path / name
    test.write_text(text)
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
         "-c", str(ROOT / "pyproject.toml"), "--rootdir", str(tmp_path), str(test)],
        capture_output=True, text=True, timeout=120, cwd=tmp_path)


def test_a_file_left_to_the_garbage_collector_fails_the_suite(tmp_path: Path) -> None:
    leaked = _pytest(tmp_path, "test_leak.py", LEAKS)
    assert leaked.returncode == 1, leaked.stdout + leaked.stderr
    assert "ResourceWarning" in leaked.stdout and "test_leak.py" in leaked.stdout
    closed = _pytest(tmp_path, "test_closed.py", CLOSES)
    assert closed.returncode == 0, closed.stdout + closed.stderr
