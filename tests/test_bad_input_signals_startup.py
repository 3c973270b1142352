"""Stop signals at set moments of a command's life: inside the toolkit's imports (numpy's C core, CasADi,
the command modules), and while the results are moved into place. Each moment is reached
deterministically: a small wrapper runs ``htauv`` in a fresh process with an import hook (or a wrapped
``os.replace``) that sends the signal to the process at that moment. Whatever the moment: one line, exit
status 130 or 143, no traceback, and the output folder as it was or with every result file in it.

:mod:`plant.interrupts`' held and released blocks are checked in this process.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from plant import interrupts

ROOT = Path(__file__).resolve().parents[1]

EXIT_TIMEOUT = 120.0
"""s: longest wait for a command to exit after its signal (the imports and a short simulation)."""

WRAPPER = r"""
import os, sys
from htauv_cli.main import main  # the standard library only: main's handlers are the first set

moment, signum = sys.argv[1], int(sys.argv[2])
if moment.startswith("import:"):
    name = moment.removeprefix("import:")

    class SignalOnImport:
        def find_spec(self, fullname, path=None, target=None):
            if fullname == name:
                sys.meta_path.remove(self)
                os.kill(os.getpid(), signum)  # its handler runs here, inside the import
            return None

    sys.meta_path.insert(0, SignalOnImport())
elif moment.startswith("replace-into:"):
    folder, real_replace = moment.removeprefix("replace-into:"), os.replace

    def replace(src, dst):
        real_replace(src, dst)
        if os.path.dirname(dst) == folder:
            os.replace = real_replace
            os.kill(os.getpid(), signum)  # the first result file is in the folder, the others not yet

    os.replace = replace
sys.argv = ["htauv", *sys.argv[3:]]
sys.exit(main())
"""
"""``python -c WRAPPER MOMENT SIGNUM ARGS...``: ``htauv ARGS`` with ``SIGNUM`` sent at ``MOMENT``
(``import:MODULE`` as MODULE starts being imported, ``replace-into:DIR`` once the first result file is moved
into DIR)."""

SIMULATE = ["simulate", "--duration", "5"]
"""A command of a few seconds that writes two result files (a CSV and a figure)."""
RESULTS = ("simulation.csv", "simulation.png")

LINE = re.compile(r"htauv( [a-z]+)?: (interrupted|terminated \(SIGTERM\)); [^\n]+\n")

IMPORT_MOMENTS = {
    "datetime": signal.SIGTERM,  # imported by numpy's C core, which turned the exception into an ImportError
    "numpy._core._multiarray_umath": signal.SIGINT,
    "casadi": signal.SIGTERM,
    "scipy": signal.SIGINT,  # imported by the command modules, under plant.interrupts' handlers
    "htauv_cli.cmd_campaign": signal.SIGTERM,
}
"""Modules first imported after ``main``'s first line, and the signal sent as each starts."""


def _htauv(moment: str, signum: int, args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, MPLBACKEND="Agg",
               PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    return subprocess.run([sys.executable, "-c", WRAPPER, moment, str(int(signum)), *args], check=False, cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=EXIT_TIMEOUT)


@pytest.mark.parametrize("module", sorted(IMPORT_MOMENTS))
def test_a_signal_inside_the_imports_stops_the_command_before_it_starts(module, tmp_path):
    signum = IMPORT_MOMENTS[module]
    done = _htauv(f"import:{module}", signum, [*SIMULATE, "--out", str(tmp_path / "out")], tmp_path)
    assert done.returncode == 128 + signum, f"{module} was not imported after main started, or: {done.stderr}"
    assert "Traceback" not in done.stderr
    name = signal.Signals(signum).name
    how = "interrupted" if signum == signal.SIGINT else f"terminated ({name})"
    assert done.stderr == f"htauv: {how}; nothing was written\n"
    assert done.stdout == ""
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_while_the_results_move_in_leaves_every_new_file_in_place(signum, tmp_path):
    """The results replace those of an earlier run: the signal after the first file's move is held until
    every file is in (not one new file beside an old one), then the command stops with its one line."""
    out = tmp_path / "out"
    out.mkdir()
    for name in RESULTS:
        (out / name).write_bytes(b"an earlier run")
    done = _htauv(f"replace-into:{out}", signum, [*SIMULATE, "--out", str(out)], tmp_path)
    assert done.returncode == 128 + signum, done.stderr
    assert LINE.fullmatch(done.stderr), done.stderr
    assert done.stderr.endswith(f"; its results are in '{out}'\n")  # all of them: the line says so
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no .out.*.partial left
    assert sorted(p.name for p in out.iterdir()) == sorted(RESULTS)
    assert all((out / name).read_bytes() != b"an earlier run" for name in RESULTS)


def test_a_signal_after_the_results_are_in_says_where_they_are(tmp_path, capsys):
    from htauv_cli.boundary import run_guarded
    from plant.output_folder import OutputFolder

    def command() -> int:
        with OutputFolder(tmp_path / "out", ["a.txt"]) as out:
            out.path("a.txt").write_text("done")
        os.kill(os.getpid(), signal.SIGINT)  # after the move, before the command returns
        return 0

    assert run_guarded("simulate", command) == 128 + signal.SIGINT
    assert capsys.readouterr().err == f"htauv simulate: interrupted; its results are in '{tmp_path / 'out'}'\n"
    assert (tmp_path / "out" / "a.txt").read_text() == "done"

    def nothing() -> int:
        os.kill(os.getpid(), signal.SIGTERM)
        return 0

    assert run_guarded("simulate", nothing) == 128 + signal.SIGTERM
    assert capsys.readouterr().err == "htauv simulate: terminated (SIGTERM); nothing was written\n"


def test_a_held_signal_is_recorded_and_raises_where_the_block_releases_it():
    with interrupts.stop_signals():
        with interrupts.held():
            os.kill(os.getpid(), signal.SIGTERM)  # recorded only
            assert interrupts.pending() == signal.SIGTERM
            with pytest.raises(interrupts.Interrupted, match="SIGTERM"), interrupts.released():
                pytest.fail("the recorded signal raises as the block is entered")
            os.kill(os.getpid(), signal.SIGINT)  # after the first raised: recorded, not raised
        assert interrupts.pending() == signal.SIGTERM
    assert interrupts.pending() is None


def test_inside_a_held_block_released_lets_a_signal_raise_where_it_lands():
    with interrupts.stop_signals(), interrupts.held():
        with interrupts.held():
            os.kill(os.getpid(), signal.SIGINT)  # nested held blocks: recorded only
        assert interrupts.pending() == signal.SIGINT
    with interrupts.stop_signals(), interrupts.held():
        assert interrupts.pending() is None
        with pytest.raises(interrupts.Interrupted, match="SIGINT"), interrupts.released():
            os.kill(os.getpid(), signal.SIGINT)
            pytest.fail("the signal raises where it lands")
