"""The README's "The controller as an FMU": its figure comes from ``examples/controller_fmu.py``, run here."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from test_controller_fmu import DEPTH_TOLERANCE, PITCH_TOLERANCE

ROOT = Path(__file__).resolve().parents[1]
FIGURE = "controller_fmu_loop.png"


def test_the_example_flies_the_loop_in_ecos_and_draws_the_readme_figure(tmp_path):
    script = ROOT / "examples" / "controller_fmu.py"
    proc = subprocess.run([sys.executable, str(script), str(tmp_path)], capture_output=True, text=True, timeout=600,
                          check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (tmp_path / FIGURE).stat().st_size > 20_000
    found = re.search(r"largest \|ecos - Python\|: pitch (\S+) rad, depth (\S+) m", proc.stdout)
    assert found, proc.stdout
    assert float(found.group(1)) <= PITCH_TOLERANCE and float(found.group(2)) <= DEPTH_TOLERANCE
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme.partition("## The controller as an FMU")[2].partition("\n## ")[0]
    assert f"docs/figures/{FIGURE}" in section and (ROOT / "docs" / "figures" / FIGURE).is_file()
    assert "ecos simulate --path loop.ssp" in section
