"""The plant's example scripts run as a user would run them."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize("script, figure", [("elevator_effect.py", "elevator_effect.png"),
                                            ("glide_simulation.py", "glide_simulation.png")])
def test_example_runs(script, figure, tmp_path):
    proc = subprocess.run([sys.executable, str(EXAMPLES / script), str(tmp_path)], capture_output=True,
                          text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / figure).stat().st_size > 10_000
