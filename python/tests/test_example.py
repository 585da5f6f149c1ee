"""docs/python.md's example runs as written and makes its plot."""

import os
import subprocess
import sys

from conftest import CLI

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "examples", "before_after.py")


def test_the_documented_example_runs(tmp_path):
    out = tmp_path / "plot.png"
    r = subprocess.run([sys.executable, EXAMPLE, "--icocal", CLI, "--out", str(out)],
                       capture_output=True, text=True, env={**os.environ, "MPLCONFIGDIR":
                                                            str(tmp_path)})
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 10_000 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "calibration error" in r.stdout and "wrote" in r.stdout
