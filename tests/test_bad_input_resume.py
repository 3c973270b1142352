"""A resume never adopts wrong rows: damaged row files (cut short, empty, not Parquet, another run's row)
are named in one line, set aside into ``damaged/`` (moved, byte for byte) and their runs flown again, to
the dataset of an uninterrupted campaign; the rows of another campaign (``campaign.json`` deleted, KL
sampled where KM was) are refused in one line naming the folder, with nothing changed. A Dask scheduler
that is not there is refused at once, before anything is written."""

from __future__ import annotations

import os
import re
import shutil
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from campaign_support import canonical, write_campaign

from controller.campaign import read_rows, run_campaign
from controller.campaign.store import DAMAGED_DIR, MANIFEST, RUNS_DIR
from htauv_cli.main import main

CAMPAIGN = """runs = 3
seed = 5
[mission]
cycles = 1
shallow_depth = 2.0
deep_depth = 5.0
[controllers."no elevator"]
kind = "no_elevator"
[uncertain.hydrodynamics]
{sampled} = {{distribution = "uniform", relative = 0.1}}
"""
"""Three short runs of the piston-only baseline with one hydrodynamic coefficient sampled."""

CUT_SIZE = 300
"""Bytes a cut-short row file keeps."""
REFUSAL_TIME = 15.0
"""s: a scheduler that is not there is refused within this (the toolkit's imports included)."""


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("resume_campaigns")
    return {name: write_campaign(folder, CAMPAIGN.format(sampled=name), f"{name}.toml") for name in ("KM", "KL")}


@pytest.fixture(scope="module")
def flown(files, tmp_path_factory) -> tuple[Path, list[dict]]:
    """The KM campaign flown whole (its rows: the reference) and a folder of its first two runs."""
    whole = run_campaign(files["KM"], tmp_path_factory.mktemp("whole") / "c", executor="serial")
    part = tmp_path_factory.mktemp("part") / "c"
    run_campaign(files["KM"], part, executor="serial", runs=2)
    return part, canonical(whole.rows)


def _copy(folder: Path, tmp_path: Path) -> Path:
    out = tmp_path / "c"
    shutil.copytree(folder, out)
    return out


def _listing(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _damage(runs: Path, kind: str) -> str:
    """Damage the folder's rows one way; the name of the damaged file."""
    part = runs / "part-0001.parquet"
    if kind == "cut short":
        part.write_bytes(part.read_bytes()[:CUT_SIZE])
        return part.name
    target = runs / "run-0000002-0.parquet"
    if kind == "empty":
        target.write_bytes(b"")
    elif kind == "not Parquet":
        target.write_bytes(os.urandom(2048))
    else:  # another run's row under run 2's name
        pq.write_table(pq.read_table(part).slice(0, 1), target)
    return target.name


@pytest.mark.parametrize("kind", ["cut short", "empty", "not Parquet", "another run's row"])
def test_damaged_rows_are_named_set_aside_and_flown_again(kind, files, flown, tmp_path, capsys):
    out = _copy(flown[0], tmp_path)
    name = _damage(out / RUNS_DIR, kind)
    damaged = (out / RUNS_DIR / name).read_bytes()
    assert main(["campaign", str(files["KM"]), "--out", str(out), "--resume", "--executor", "serial"]) == 0
    err = capsys.readouterr().err
    assert re.fullmatch(rf"htauv campaign: note: set aside 1 damaged row file into '{re.escape(str(out))}/damaged' "
                        rf"\({re.escape(name)}\); their runs fly again\n", err), err
    assert (out / DAMAGED_DIR / name).read_bytes() == damaged  # moved, not deleted
    assert canonical(read_rows(out)) == flown[1]


def test_the_python_api_warns_of_the_damaged_rows_it_sets_aside(files, flown, tmp_path):
    out = _copy(flown[0], tmp_path)
    _damage(out / RUNS_DIR, "empty")
    with pytest.warns(UserWarning, match=r"set aside 1 damaged row file .*run-0000002-0\.parquet"):
        result = run_campaign(files["KM"], out, executor="serial", resume=True)
    assert canonical(result.rows) == flown[1]


@pytest.mark.parametrize("manifest", ["deleted", "kept"])
def test_the_rows_of_another_campaign_are_refused_and_nothing_changes(manifest, files, flown, tmp_path, capsys):
    """KL sampled where the folder's rows sampled KM: refused whether campaign.json says so or not,
    before a damaged file is set aside or anything else is written."""
    out = _copy(flown[0], tmp_path)
    if manifest == "deleted":
        (out / MANIFEST).unlink()
    (out / RUNS_DIR / "run-0000002-0.parquet").write_bytes(b"")
    before = _listing(out)
    assert main(["campaign", str(files["KL"]), "--out", str(out), "--resume", "--executor", "serial"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"htauv campaign: error: --resume: '{out}' holds the rows of another campaign"), err
    assert _listing(out) == before


@pytest.mark.parametrize(("address", "reason"), [
    ("tcp://127.0.0.1:1", "no Dask scheduler answers there (connection refused)"),
    ("not a url", "must be an address such as tcp://host:8786"),
    ("http://127.0.0.1:8786", "unknown address scheme 'http'"),
    ("tcp://127.0.0.1", "missing port number"),
])
def test_a_scheduler_that_is_not_there_is_refused_at_once_with_nothing_written(address, reason, files, tmp_path,
                                                                              capsys):
    out = tmp_path / "c"
    start = time.monotonic()
    assert main(["campaign", str(files["KM"]), "--out", str(out), "--executor", "dask", "--scheduler", address]) == 2
    assert time.monotonic() - start < REFUSAL_TIME
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("htauv campaign: error: --scheduler"), err
    assert reason in err
    assert not out.exists() and list(tmp_path.iterdir()) == []
