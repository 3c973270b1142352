"""The README says what the toolkit does: its two set-up commands are the ones CI runs, every quoted
output is what the command prints today, and every tolerance it claims is the one a test checks.

A quoted output is marked ``<!-- output of: COMMAND -->`` (optionally ``COMMAND | FILE`` for a file the
command writes into ``{out}``) right before a fenced block or a table; every line of it (but ``...``,
and the ``$ command`` line itself) must appear in what the command prints (stdout and stderr) or in
that file. ``{out}`` is a fresh folder; ``my.toml`` is the htauv preset with ``elevator.max_angle = 25.0``.

A quoted line appears when its text matches exactly (a run of blanks matching any run of blanks: table
alignment follows the widths of the numbers) and each number in it, position by position, is within the
tolerance of the figures its command prints (:data:`QUOTE_KINDS`) of the printed one: a closed-loop RMS
may move by a change of BLAS kernel, CPU or library patch release, a trim coefficient hardly at all. Both
numbers are rounded, so half a unit in the last digit of each is allowed on top; an integer (a count, a
label) has no such allowance. ``below X`` in a quote stands for a printed number of magnitude below
``X``: a round-off figure such as a trim residual is quoted by its bound, never by its digits.
"""

from __future__ import annotations

import math
import re
import shlex
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import pytest

from htauv_cli.main import main

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")

INSTALL_COMMAND = "pip install -e . && htauv demo"
TEST_COMMAND = "bash .ci/system_deps.sh && pip install -e '.[test]' && ruff check . && mypy && python -m pytest -q"

_MARKER = re.compile(r"^<!-- output of: (?P<command>.+?) -->$")


@dataclass(frozen=True)
class Tolerance:
    """How far a printed figure may lie from its quote: ``rel`` of the quoted value plus ``abs``, plus half a
    unit in the last digit of each of the two."""

    rel: float
    abs: float = 0.0


TRIM = Tolerance(rel=1e-6)
"""Trim points and what their messages compute (feasible ranges, limits): Newton roots to residuals below
1e-12, moved by round-off only."""

LINEAR = Tolerance(rel=1e-6)
"""Figures of the linear model at a trim (eigenvalues, participation, margins): exact Jacobians and LAPACK,
moved by round-off only."""

FITTED = Tolerance(rel=1e-6)
"""Least-squares coefficients and their standard errors, from a fixed table."""

OPEN_LOOP = Tolerance(rel=1e-4)
"""Open-loop simulations with CVODES (relative tolerance 1e-8): a different step sequence moves the states
by a few times the integrator's tolerance over the run."""

CLOSED_LOOP = Tolerance(rel=2e-2, abs=1e-9)
"""Closed-loop figures over a mission (RMS errors, glide angles, speeds, energies, durations, event times,
counts): the QP solutions move within the solver's tolerance (eps 1e-4) with the numeric path, and the
loop carries that over the mission (the sawtooth's PID pitch RMS: 10.722 deg quoted, 10.731 deg printed on
an AMD EPYC with OpenBLAS 0.3.31: 0.1 %).
``abs``: a violation or an error of 0 may come out as the round-off of its bound."""

QUOTE_KINDS: tuple[tuple[str, Tolerance], ...] = (
    ("htauv trim", TRIM), ("htauv analyze", LINEAR), ("python examples/fit_hydro.py", FITTED),
    ("htauv demo", OPEN_LOOP), ("htauv mpc", CLOSED_LOOP), ("htauv mission", CLOSED_LOOP),
    ("htauv cosim", CLOSED_LOOP), ("htauv campaign", CLOSED_LOOP),
    ("python examples/hybrid_mission.py", CLOSED_LOOP),
    ("python examples/calibrate_glider.py", OPEN_LOOP),
)
"""The kind of figure each quoted command prints (by the start of the command), and its tolerance."""

_NUMBER = r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
_BOUNDED = rf"(?<![\w.])(?P<below>below )?(?P<num>{_NUMBER})(?=j?(?![\w.]))"
"""A number standing alone (not part of a name such as ``v1`` or a version such as ``0.3.31``); ``0.61j`` is
the number 0.61 and the text ``j``."""


def tolerance_of(command: str) -> Tolerance:
    for start, tol in QUOTE_KINDS:
        if command.startswith(start):
            return tol
    raise AssertionError(f"the README quotes '{command}': say in tests/test_readme.py QUOTE_KINDS which kind of "
                         "figure it prints")


def _half_unit(text: str) -> float:
    """Half a unit in the last digit of a printed number; 0 for an integer and for an exact 0 in e-notation."""
    mantissa, _, exponent = text.lower().partition("e")
    if "." not in mantissa and not exponent:
        return 0.0
    if exponent and float(mantissa) == 0.0:
        return 0.0
    decimals = len(mantissa.partition(".")[2])
    return 0.5 * 10.0 ** (int(exponent or 0) - decimals)


def _text_pattern(text: str) -> str:
    return r"\s+".join(re.escape(word) for word in re.split(r"\s+", text))


def quoted_line(line: str) -> tuple[re.Pattern[str], list[tuple[str, bool]]]:
    """The pattern of a quoted line (its text exact, a number wherever it has one) and its numbers as
    ``(text, is a bound)``."""
    parts, numbers, pos = [], [], 0
    for m in re.finditer(_BOUNDED, line):
        parts += [_text_pattern(line[pos:m.start()]), rf"(?<![\w.])({_NUMBER})(?=j?(?![\w.]))"]
        numbers.append((m.group("num"), m.group("below") is not None))
        pos = m.end()
    parts.append(_text_pattern(line[pos:]))
    return re.compile("".join(parts)), numbers


def number_misses(numbers: list[tuple[str, bool]], printed: tuple[str, ...], tol: Tolerance) -> list[str]:
    """The quoted numbers that the printed ones do not match within ``tol``, in words (empty when all do)."""
    misses = []
    for (quoted, bound), shown in zip(numbers, printed):
        q, p = float(quoted), float(shown)
        if bound:
            if not abs(p) < q:
                misses.append(f"{shown} is not below {quoted}")
        elif not abs(p - q) <= tol.rel * abs(q) + tol.abs + _half_unit(quoted) + _half_unit(shown):
            misses.append(f"{shown} for {quoted}")
    return misses


def line_misses(line: str, actual: list[str], tol: Tolerance) -> str | None:
    """None when ``line`` appears in one of the ``actual`` lines within ``tol``, else why not."""
    pattern, numbers = quoted_line(line.strip())
    nearest = None
    for a in actual:
        for match in pattern.finditer(a):
            misses = number_misses(numbers, match.groups(), tol)
            if not misses:
                return None
            nearest = nearest or f"nearest: {a.strip()!r} ({'; '.join(misses)})"
    return nearest or "no printed line has its text"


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
def test_quoted_output_is_what_the_command_prints(command, file, expected, tmp_path, capsys, monkeypatch,
                                                 example_run):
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
        proc, out = example_run(*shlex.split(command)[1:])  # once per session: other tests check its files
        assert proc.returncode == 0, proc.stderr
        printed = proc.stdout + proc.stderr
    else:
        raise AssertionError(f"the README quotes an unknown command: {command}")
    text = (out / file).read_text(encoding="utf-8") if file else printed
    actual = [line.rstrip() for line in text.splitlines()]
    tol = tolerance_of(command)
    for line in expected:
        why = line_misses(line, actual, tol)
        assert why is None, f"not printed by '{command}' (relative tolerance {tol.rel:g}): {line}\n{why}"


@pytest.mark.parametrize("quoted, printed, kind, matches", [
    ("| pitch RMS error, whole mission [deg] | 9.159 | 10.722 | 14.258 |",
     "| pitch RMS error, whole mission [deg] | 9.159 | 10.731 | 14.258 |", CLOSED_LOOP, True),
    ("| 2 | inspect | PID | 849.5 | 200.5 | 197.0 | 0.101 | 0.167 | 3.17 | 14 | 0 |",
     "| 2 | inspect | PID | 849.5 | 200.5 | 197.0 | 0.101 | 0.168 | 3.16 | 14 | 0 |", CLOSED_LOOP, True),
    ("| pitch RMS error | 10.722 |", "| pitch RMS error | 11.2 |", CLOSED_LOOP, False),
    ("| solver failures | 0 |", "| solver failures | 1 |", CLOSED_LOOP, False),
    ("| 2 | inspect | PID |", "| 3 | inspect | PID |", CLOSED_LOOP, False),
    ("| elevator sign violation [rad] | 0.00e+00 |", "| elevator sign violation [rad] | 3.00e-03 |", CLOSED_LOOP,
     False),
    ("| piston stroke violation [m] | 0.00e+00 |", "| piston stroke violation [m] | 1.00e-17 |", CLOSED_LOOP, True),
    ("| pitch RMS error | 10.722 |", "| pitch  RMS error | 10.722 |", CLOSED_LOOP, True),
    ("| pitch RMS error | 10.722 |", "| pitch RMS errors | 10.722 |", CLOSED_LOOP, False),
    ("KL               299.9878     0.1281  kg/m/rad", "KL               299.9879     0.1281  kg/m/rad", FITTED, True),
    ("KL               299.9878     0.1281  kg/m/rad", "KL               299.9890     0.1281  kg/m/rad", FITTED, False),
    ("level flight of 'htauv' at 30 m and 1 m/s (residual below 1e-12)",
     "level flight of 'htauv' at 30 m and 1 m/s (residual 1.99e-16)", TRIM, True),
    ("hover of 'htauv' at 30 m (residual below 1e-12)", "hover of 'htauv' at 30 m (residual 2.00e-09)", TRIM, False),
    ("| pendulum | -0.9358 ± 0.6133j | v1 0.79 |", "| pendulum | -0.9358 ± 0.6134j | v1 0.79 |", LINEAR, True),
    ("| pendulum | -0.9358 ± 0.6133j | v1 0.79 |", "| pendulum | -0.9358 ± 0.6135j | v1 0.79 |", LINEAR, False),
    ("| x 1.00 | 5-30 m | v0.3.31 |", "| x 1.00 | 5-30 m | v0.3.31 |", LINEAR, True),
])
def test_quotes_are_compared_number_by_number(quoted, printed, kind, matches):
    assert (line_misses(quoted, [printed], kind) is None) == matches


def test_every_quoted_command_has_a_kind_of_figure():
    for command, _, _ in QUOTED:
        assert math.isfinite(tolerance_of(command).rel)


def test_claimed_tolerances_are_the_tested_ones():
    import test_fmu_openloop
    import test_model

    energy = re.search(r"conserves energy to (\S+) of the kinetic", README)
    assert energy and float(energy.group(1)) == test_model.ENERGY_REL_TOL
    me = re.search(r"matches the CasADi CVODES simulation to (\S+) of each output's range", README)
    assert me and float(me.group(1)) == test_fmu_openloop.TOLERANCE
