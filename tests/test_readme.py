"""The README says what the toolkit does: its two set-up commands are the ones CI runs, every quoted
output is what the command prints today, and every tolerance it claims is the one a test checks.

A quoted output is marked ``<!-- output of: COMMAND -->`` (optionally ``COMMAND | FILE`` for a file the
command writes into ``{out}``) right before a fenced block or a table; every line of it (but ``...``,
and the ``$ command`` line itself) must appear in what the command prints (stdout and stderr) or in
that file. ``{out}`` is a fresh folder; ``my.toml`` is the htauv preset with ``elevator.max_angle = 25.0``.
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from importlib import resources
from pathlib import Path

import pytest

from htauv_cli.main import main

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")

INSTALL_COMMAND = "pip install -e . && htauv demo"
TEST_COMMAND = "bash .ci/system_deps.sh && pip install -e '.[test]' && ruff check . && mypy && python -m pytest -q"

_MARKER = re.compile(r"^<!-- output of: (?P<command>.+?) -->$")


def quoted_outputs() -> list[tuple[str, str | None, list[str]]]:
    """``(command, file or None, expected lines)`` of every marked block or table."""
    lines = README.splitlines()
    out = []
    for i, line in enumerate(lines):
        match = _MARKER.match(line.strip())
        if not match:
            continue
        command, _, file = match.group("command").partition(" | ")
        body = []
        j = i + 1
        if lines[j].startswith("```"):
            j += 1
            while not lines[j].startswith("```"):
                body.append(lines[j])
                j += 1
        else:
            while j < len(lines) and lines[j].startswith("|"):
                if not re.fullmatch(r"\|(-+\|)+", lines[j].strip()):
                    body.append(lines[j])
                j += 1
        expected = [b.rstrip() for b in body if b.strip() and b.strip() != "..." and not b.startswith("$ ")]
        assert expected, f"README line {i + 1}: empty quoted output"
        out.append((command.strip(), file.strip() or None, expected))
    return out


QUOTED = quoted_outputs()


def test_the_readme_has_exactly_the_two_set_up_commands():
    setup = README.split("## Set-up", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```bash\n(.*?)```", setup, flags=re.DOTALL)
    assert [b.strip() for b in blocks] == [INSTALL_COMMAND, TEST_COMMAND]
    assert TEST_COMMAND in (ROOT / ".ci" / "run").read_text(encoding="utf-8")


def test_several_outputs_are_quoted():
    assert len(QUOTED) >= 6


@pytest.mark.parametrize("command, file, expected", QUOTED, ids=[c for c, _, _ in QUOTED])
def test_quoted_output_is_what_the_command_prints(command, file, expected, tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    monkeypatch.chdir(tmp_path)
    preset = resources.files("plant").joinpath("presets", "htauv.toml").read_text("utf-8")
    (tmp_path / "my.toml").write_text(preset.replace("max_angle = 0.4363", "max_angle = 25.0"), encoding="utf-8")
    argv = [a.replace("{out}", str(out)) for a in shlex.split(command)]
    if argv[0] == "htauv":
        main(argv[1:])
        captured = capsys.readouterr()
        printed = captured.out + captured.err
    elif argv[0] == "python":
        proc = subprocess.run([sys.executable, str(ROOT / argv[1]), *argv[2:]], capture_output=True, text=True,
                              timeout=600, check=False)
        assert proc.returncode == 0, proc.stderr
        printed = proc.stdout + proc.stderr
    else:
        raise AssertionError(f"the README quotes an unknown command: {command}")
    text = (out / file).read_text(encoding="utf-8") if file else printed
    actual = [line.rstrip() for line in text.splitlines()]
    for line in expected:
        assert any(line.strip() in a for a in actual), f"not printed by '{command}': {line}"


def test_claimed_tolerances_are_the_tested_ones():
    import test_fmu_openloop
    import test_model

    energy = re.search(r"conserves energy to (\S+) of the kinetic", README)
    assert energy and float(energy.group(1)) == test_model.ENERGY_REL_TOL
    me = re.search(r"matches the CasADi CVODES simulation to (\S+) of each output's range", README)
    assert me and float(me.group(1)) == test_fmu_openloop.TOLERANCE
