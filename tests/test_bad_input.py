"""Bad input never crashes or corrupts: every command answers a bad flag, file or request with exit
status 2 and one line on stderr naming what is wrong, writes nothing new and leaves existing files
alone (the corpus is in ``tests/bad_input_cases.py``, ``tests/bad_input_mission_cases.py``,
``tests/bad_input_campaign_cases.py`` and ``tests/bad_input_plan_cases.py``); valid edge inputs are
accepted."""

from __future__ import annotations

import hashlib
import zipfile
from pathlib import Path

import pytest
from bad_input_campaign_cases import CAMPAIGN_CASES, CAMPAIGN_FILES
from bad_input_cases import CASES, FILES
from bad_input_mission_cases import MISSION_CASES
from bad_input_plan_cases import PLAN_CASES, PLAN_FILES

from htauv_cli.main import main

ALL_CASES = CASES + MISSION_CASES + CAMPAIGN_CASES + PLAN_CASES
"""Every bad command line of the corpus."""

ALL_FILES = {**FILES, **CAMPAIGN_FILES, **PLAN_FILES}
"""Every file of the corpus, by its name in the ``{files}`` folder."""

KEEP = b"results of an earlier run\n"
"""Content of the file that waits in every output folder."""


@pytest.fixture(scope="session")
def corpus_files(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("bad_input_files")
    for name, content in ALL_FILES.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
    return folder


@pytest.fixture(scope="session")
def fmus(tmp_path_factory, built_fmu, htauv_model, slocum_model) -> dict[str, str]:
    """The FMUs the cosim cases need: good, without a binary, with a damaged one, ME only, another
    vehicle's, and one whose step does not divide the controller's sample time."""
    from fmu.export import build_fmu

    good = built_fmu(htauv_model, 2, "cs")
    folder = tmp_path_factory.mktemp("bad_fmus")
    out = {"fmu": str(good), "fmu_me": str(built_fmu(htauv_model, 2, "me")),
           "fmu_slocum": str(built_fmu(slocum_model, 2, "cs"))}
    for variant in ("nobin", "garbage"):
        path = folder / f"{variant}.fmu"
        with zipfile.ZipFile(good) as zin, zipfile.ZipFile(path, "w") as zout:
            for item in zin.infolist():
                if item.filename.startswith("binaries/"):
                    if variant == "garbage":
                        zout.writestr(item.filename, b"not a library")
                    continue
                zout.writestr(item, zin.read(item.filename))
        out[f"fmu_{variant}"] = str(path)
    out["fmu_step03"] = str(build_fmu(htauv_model, folder / "step03.fmu", interface="cs", step_size=0.3))
    return out


def _tree(folder: Path) -> dict[str, str]:
    """Every file below ``folder`` with the hash of its content."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()} | {
        str(p.relative_to(folder)) + "/": "" for p in sorted(folder.rglob("*")) if p.is_dir()}


def _ids() -> list[str]:
    seen: dict[str, int] = {}
    ids = []
    for argv, _ in ALL_CASES:
        key = " ".join(a.replace("{files}/", "").replace("{out}", "OUT") for a in argv)[:70]
        seen[key] = seen.get(key, 0) + 1
        ids.append(key if seen[key] == 1 else f"{key} #{seen[key]}")
    return ids


def test_the_corpus_is_large():
    assert len(ALL_CASES) >= 200
    commands = {argv[0] for argv, _ in ALL_CASES}
    assert {"trim", "simulate", "fit-hydro", "demo", "analyze", "mpc", "fmu", "cosim", "campaign"} <= commands


@pytest.mark.parametrize("argv, expected", ALL_CASES, ids=_ids())
def test_bad_input_is_one_line_exit_2_and_writes_nothing(argv, expected, corpus_files, fmus, tmp_path, capsys,
                                                        monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_bytes(KEEP)
    (out / "taken").mkdir()
    for name in ("simulation.csv", "elevator_effect.csv", "hydro_fit.toml", "analysis.json", "mission_mpc.csv",
                 "difference.json"):
        (out / "taken" / name).mkdir()
    (out / "taken.fmu").mkdir()
    (out / "report_taken" / "summary.md").mkdir(parents=True)
    (out / "ts_taken").mkdir()
    (out / "ts_taken" / "timeseries").write_bytes(KEEP)
    (out / "dangling").symlink_to(tmp_path / "nowhere")
    monkeypatch.chdir(tmp_path)
    fill = {"files": str(corpus_files), "out": str(out), **fmus}
    args = [a.format(**fill) for a in argv]
    before = _tree(tmp_path)
    try:
        status = main(args)
    except SystemExit as exc:  # argparse's own errors
        status = exc.code
    captured = capsys.readouterr()
    err = captured.err
    assert status == 2, (status, err)
    assert "Traceback" not in err and "Traceback" not in captured.out
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert err.startswith("htauv"), err
    assert expected.format(**fill) in err, err
    assert _tree(tmp_path) == before


@pytest.mark.parametrize("argv", [
    ["simulate", "--duration", "20", "--inputs", "{files}/i_good_bom_crlf.csv"],
    ["mpc", "--no-baselines", "--horizon", "1", "--cycles", "1", "--depth", "2:6"],
    ["fit-hydro", "{files}/h_good.csv"],
    ["trim", "--glide-angle", "25", "--piston", "0.05", "--json"],
])
def test_valid_edge_inputs_are_accepted(argv, corpus_files, tmp_path, capsys):
    out = tmp_path / "results"
    args = [a.format(files=corpus_files) for a in argv]
    if args[0] != "trim":
        args += ["--out", str(out)]
    assert main(args) == 0
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err and "error" not in captured.err
    if args[0] != "trim":
        assert any(out.iterdir())
        assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary folder left


def test_an_interrupted_command_writes_nothing(tmp_path, capsys, monkeypatch):
    """Ctrl-C during a run: exit 130, one line, no output folder."""
    from controller.missions import closed_loop

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(closed_loop, "run_mission", interrupted)
    out = tmp_path / "results"
    assert main(["mpc", "--no-baselines", "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert err == "htauv mpc: interrupted; nothing was written\n"
    assert not out.exists() and not list(tmp_path.iterdir())


def test_an_unexpected_error_is_one_line_and_debug_shows_the_traceback(tmp_path, capsys, monkeypatch):
    import plant.elevator_study as study

    def broken(*args, **kwargs):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(study, "run_study", broken)
    monkeypatch.setattr("htauv_cli.cmd_demo.run_study", broken)
    assert main(["demo", "--out", str(tmp_path / "a")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error: ZeroDivisionError: division by zero" in err
    assert "--debug" in err
    assert main(["demo", "--debug", "--out", str(tmp_path / "b")]) == 1
    assert "Traceback" in capsys.readouterr().err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_library_printouts_are_captured_unless_verbose(capfd, monkeypatch):
    """A C library's writes to the process's stdout and stderr, and the records of a logging handler a
    library sets up during the command (as Dask does), do not reach the user; --verbose shows them."""
    import ctypes
    import logging
    import sys

    from htauv_cli import cmd_trim

    libc = ctypes.CDLL(None)
    original = cmd_trim.run
    logger = logging.getLogger("a_library")
    monkeypatch.setattr(logger, "handlers", [])
    monkeypatch.setattr(logger, "propagate", False)
    monkeypatch.setattr(logger, "level", logging.INFO)

    def noisy(args):
        libc.write(2, b"CVODES: chatter from C\n", 23)
        libc.write(1, b"IPOPT banner\n", 13)
        logger.handlers = [logging.StreamHandler(sys.stderr)]  # the command's stream, as Dask's on import
        logger.info("Batched Comm Closed")
        return original(args)

    monkeypatch.setattr(cmd_trim, "run", noisy)
    for flags, shown in (([], False), (["--verbose"], True)):
        assert main(["trim", "--glide-angle", "25", "--piston", "0.05", *flags]) == 0
        captured = capfd.readouterr()
        assert ("chatter from C" in captured.err) is shown, captured.err
        assert ("IPOPT banner" in captured.out + captured.err) is shown
        assert ("Batched Comm Closed" in captured.err) is shown, captured.err
        assert "steady dive" in captured.out
    assert logging.root.manager.disable == logging.NOTSET  # logging is back as it was
