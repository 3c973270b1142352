"""The Python API refuses bad input with the toolkit's own errors (subclasses of ValueError or OSError),
never a bare library exception, and names what is wrong."""

from __future__ import annotations

import math

import numpy as np
import pytest
from bad_input_files import FILES

from controller.campaign import case_values, load_campaign, replay_run, run_campaign
from controller.missions.closed_loop import run_mission
from controller.mpc.controller import MpcController
from controller.settings import load_settings
from plant import GliderModel, HtauvError, load_params
from plant.files import atomic_file
from plant.hydro.fit import fit_hydro, read_hydro_table
from plant.input_table import read_input_table
from plant.linearize import linearize
from plant.output_folder import OutputFolder
from plant.simulate import CasadiPlant, simulate, step_function
from plant.trim import steady_glide

PARAMS = [name for name in FILES if name.startswith("p_")]
SETTINGS = [name for name in FILES if name.startswith("s_") and name not in (
    "s_measure_other_vehicle.toml", "s_weight_unknown.toml", "s_piston_end.toml", "s_no_weight.toml")]
INPUTS = [name for name in FILES if name.startswith("i_") and name != "i_good_bom_crlf.csv"]
TABLES = [name for name in FILES if name.startswith("h_") and name not in ("h_good.csv", "h_too_few_rows.csv",
                                                                            "h_no_elevator.csv")]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("api_files")
    for name, content in FILES.items():
        (folder / name).write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))
    return folder


def _refused(error: BaseException) -> None:
    assert isinstance(error, HtauvError), type(error)
    assert isinstance(error, (ValueError, OSError)), type(error).__mro__
    assert str(error)


READERS = {"p": lambda path, model: load_params(path), "s": lambda path, model: load_settings(path),
           "i": read_input_table, "h": lambda path, model: read_hydro_table(path)}
"""The reader of each kind of file, by its name's prefix."""


@pytest.mark.parametrize("name", PARAMS + SETTINGS + INPUTS + TABLES)
def test_bad_files(files, name, htauv_model):
    with pytest.raises(HtauvError) as info:
        READERS[name[0]](files / name, htauv_model)
    _refused(info.value)
    if name[0] != "s":  # a settings file's errors name the key (after the file, but for a merge error)
        assert name in str(info.value)


@pytest.mark.parametrize("name", ["h_too_few_rows.csv", "h_no_elevator.csv"])
def test_tables_that_cannot_be_fitted(files, name):
    with pytest.raises(HtauvError) as info:
        fit_hydro(read_hydro_table(files / name), munk="keep")
    _refused(info.value)


@pytest.mark.parametrize("call, match", [
    (lambda m: steady_glide(m, glide_angle=math.nan, piston=0.05), "'glide_angle'"),
    (lambda m: steady_glide(m, glide_angle=0.4, piston="0.05"), "'piston'"),
    (lambda m: steady_glide(m, glide_angle=0.4, speed=0.5, piston=0.05), "exactly 2"),
    (lambda m: steady_glide(m, glide_angle=0.2, piston=0.05), "feasible glide angles"),
    (lambda m: simulate(m, np.zeros(3), np.arange(3.0), np.zeros(3)), "x0 must have 12 entries"),
    (lambda m: simulate(m, np.zeros(12), [0.0], np.zeros(3)), "at least 2 points"),
    (lambda m: simulate(m, np.zeros(12), [0.0, 1.0, 0.5], np.zeros(3)), "strictly increasing"),
    (lambda m: simulate(m, np.zeros(12), np.arange(3.0), np.zeros(5)), "inputs must have 3 entries"),
    (lambda m: simulate(m, np.zeros(12), np.arange(3.0), np.zeros(3), method="euler"), "'method'"),
    (lambda m: simulate(m, np.zeros(12), np.arange(3.0), np.zeros(3), rtol=-1.0), "'rtol'"),
    (lambda m: simulate(m, np.zeros(12), np.arange(2_000_001.0), np.zeros(3)), "at most 1000000 points"),
    (lambda m: simulate(m, np.full(12, np.nan), np.arange(3.0), np.zeros(3)), "x0 must be finite"),
    (lambda m: step_function(m, -1.0), "'dt'"),
    (lambda m: step_function(m, 0.5, method="rk4", substeps=0), "'substeps'"),
    (lambda m: linearize(m, np.eye(12)[3] * 0.5, np.zeros(3)), "not an equilibrium"),
    (lambda m: linearize(m, np.zeros(3), np.zeros(3)), "x0 must have 12 entries"),
    (lambda m: CasadiPlant(m, method="rk4"), "'rk4_step'"),
    (lambda m: CasadiPlant(m, method="cvodes", rk4_step=0.1), "'rk4_step'"),
    (lambda m: CasadiPlant(m, params=np.zeros(3)), "params must have"),
    (lambda m: CasadiPlant(m).reset(None, 0.5), "start state"),
    (lambda m: CasadiPlant(m, method="rk4", rk4_step=0.3).reset(np.zeros(12), 0.5), "must divide the sample time"),
    (lambda m: GliderModel("htauv"), "params must be"),
    (lambda m: load_params("no_such_preset"), "no_such_preset"),
    (lambda m: load_settings(mpc={"horizon": -1}), "'mpc.horizon'"),
    (lambda m: load_settings(mission={"glide_angle": 30.0}), "not degrees"),
    (lambda m: run_mission(MpcController(m, load_settings(mission={"cycles": 1})), t_end=-1.0), "'t_end'"),
    (lambda m: run_mission(MpcController(m, load_settings(mission={"cycles": 1})), plant_params=np.zeros(3)),
     "plant_params must have"),
    (lambda m: run_mission(MpcController(m, load_settings(mission={"cycles": 1})), plant=CasadiPlant(m),
                           rk4_step=0.05), "with plant=..."),
    (lambda m: run_mission(MpcController(m, load_settings(mission={"cycles": 1})), noise_std=[1.0]),
     "noise_std must have 5"),
])
def test_bad_api_arguments(htauv_model, call, match):
    with pytest.raises(HtauvError, match=match) as info:
        call(htauv_model)
    _refused(info.value)


def test_output_paths_are_checked_before_work(tmp_path):
    blocker = tmp_path / "file.txt"
    blocker.write_text("x")
    for destination, match in ((blocker, "exists and is not a folder"), (blocker / "below", "is a file"),
                               ("/proc/htauv_results", "/proc")):
        with pytest.raises(HtauvError, match=match) as info:
            OutputFolder(destination)
        _refused(info.value)
    (tmp_path / "out" / "result.csv").mkdir(parents=True)
    with pytest.raises(HtauvError, match="is a folder") as info:
        OutputFolder(tmp_path / "out", ["result.csv"])
    _refused(info.value)
    with pytest.raises(HtauvError, match="is a folder"), atomic_file(tmp_path / "out"):
        pass


def test_a_result_written_to_a_bad_path_is_an_output_error(tmp_path, htauv_model):
    blocker = tmp_path / "file.txt"
    blocker.write_text("x")
    result = simulate(htauv_model, steady_glide(htauv_model, glide_angle=0.44, piston=0.05).x, np.arange(3.0),
                      np.zeros(3))
    with pytest.raises(HtauvError, match="file.txt") as info:
        result.to_csv(blocker / "run.csv")
    _refused(info.value)
    assert blocker.read_text() == "x"


def test_a_failed_folder_leaves_nothing(tmp_path):
    out = tmp_path / "results"
    with pytest.raises(RuntimeError), OutputFolder(out, ["a.csv"]) as folder:
        folder.path("a.csv").write_text("partial")
        raise RuntimeError("the work failed")
    assert not out.exists() and list(tmp_path.iterdir()) == []
    out.mkdir()
    (out / "a.csv").write_text("old")
    with pytest.raises(RuntimeError), OutputFolder(out, ["a.csv"]) as folder:
        folder.path("a.csv").write_text("new")
        raise RuntimeError("the work failed")
    assert (out / "a.csv").read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["results"]
    with OutputFolder(out, ["a.csv"]) as folder:
        folder.path("a.csv").write_text("new")
    assert (out / "a.csv").read_text() == "new" and [p.name for p in out.iterdir()] == ["a.csv"]


CAMPAIGNS = [name for name in FILES if name.startswith("c_") and name not in ("c_good.toml", "c_no_trim.toml")]


@pytest.mark.parametrize("name", CAMPAIGNS)
def test_bad_campaign_files(files, name):
    with pytest.raises(HtauvError) as info:
        load_campaign(files / name)
    _refused(info.value)
    assert name in str(info.value)


@pytest.mark.parametrize("call, match", [
    (lambda spec, out: run_campaign(spec, out, executor="threads"),
     r"executor must be one of"),
    (lambda spec, out: run_campaign(spec, out, runs=0),
     r"number of runs must be a whole number >= 1"),
    (lambda spec, out: run_campaign(spec, out, workers=0),
     r"--workers"),
    (lambda spec, out: replay_run(spec, -1, out), r"--replay"),
    (lambda spec, out: case_values(spec, -2), r"run id"),
])
def test_bad_campaign_calls(files, tmp_path, call, match):
    with pytest.raises(HtauvError, match=match) as info:
        call(load_campaign(files / "c_good.toml"), tmp_path / "out")
    _refused(info.value)
    assert not (tmp_path / "out").exists()


def test_results_get_the_permissions_the_umask_gives(tmp_path):
    import os
    import stat

    mask = os.umask(0o022)
    try:
        with atomic_file(tmp_path / "a.csv") as fh:
            fh.write("x")
        with OutputFolder(tmp_path / "results", ["b.csv"]) as folder:
            folder.path("b.csv").write_text("y")
    finally:
        os.umask(mask)
    assert stat.S_IMODE((tmp_path / "a.csv").stat().st_mode) == 0o644
    assert stat.S_IMODE((tmp_path / "results").stat().st_mode) == 0o755
