"""Campaigns that fly a controller FMU, and FMUs opened and closed in turn in one process (as a campaign's
worker does, run after run).

The controller kind ``"fmu"`` (registered by :mod:`fmu.controller`, its factory named by module path) flies
the file a campaign's controller names. A cheap campaign (a 2-5 m cycle, measurement noise and 2 % dropouts,
two runs on two worker processes, which never imported :mod:`fmu`) flies the Python MPC and the controller
FMU built with the same settings, both in the FMU's delay mode (one step): the FMU's commands agree with the
Python controller's to :data:`PARITY` of each input's range and its rows' summary figures to
:data:`ROW_TOLERANCE`. A file that is no controller FMU of the campaign's parameter set and settings is
refused before any run, naming the key.
"""

from __future__ import annotations

import math
import subprocess
import sys
from importlib import resources
from pathlib import Path

import fmpy.fmi1
import numpy as np
import pyarrow.parquet as pq
import pytest
from campaign_support import canonical, write_campaign

import fmu.controller  # noqa: F401 (registers the controller kind 'fmu')
from controller.campaign import load_campaign, run_campaign
from controller.campaign.metrics import METRIC_NAMES
from controller.campaign.spec import CAMPAIGN_TIME_LIMIT
from controller.campaign.store import TIMESERIES_DIR, run_file_name
from controller.kinds import CONTROLLER_KINDS, ControllerKind, make_controller, register_controller_kind
from controller.settings import load_settings
from fmu.controller.build import build_controller_fmu
from fmu.cosim import FmuPlant
from plant.errors import ParameterError

PARITY = 1e-9
"""Largest command difference of the FMU from the Python controller, as a fraction of each input's range."""

ROW_TOLERANCE = 1e-6
"""Largest relative difference of a summary figure of the FMU's row from the Python controller's: command
differences within :data:`PARITY`, carried through a mission's plant, move them by ~1e-10 (measured)."""

ROW_ABSOLUTE = 1e-12
"""Absolute tolerance of the figures that are round-off (limit violations of ~1e-16)."""

CORE = str(resources.files("controller.mpc.export").joinpath("core.toml"))

MISSION = {"cycles": 1, "shallow_depth": 2.0, "deep_depth": 5.0}

CONTROLLERS = ("MPC", "FMU")

CAMPAIGN = f"""runs = 2
settings = {CORE!r}
[mission]
cycles = 1
shallow_depth = 2.0
deep_depth = 5.0
[controllers.MPC]
kind = "mpc"
mpc = {{computational_delay = "one_step"}}
[controllers.FMU]
kind = "fmu"
file = "mpc.fmu"
mpc = {{computational_delay = "one_step"}}
[faults]
noise_scale = {{distribution = "uniform", low = 0.5, high = 2.0}}
dropout = 0.02
[report]
timeseries = [0]
"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory, htauv_model) -> Path:
    """A folder with the controller FMU (FMI 2.0) of the campaign's MPC settings and mission."""
    out = tmp_path_factory.mktemp("campaign_fmu")
    settings = load_settings(CORE, mission=MISSION, mpc={"computational_delay": "one_step",
                                                        "osqp": {"time_limit": CAMPAIGN_TIME_LIMIT}})
    build_controller_fmu(htauv_model, out / "mpc.fmu", settings=settings)
    return out


@pytest.fixture(scope="module")
def flown(folder):
    spec = load_campaign(write_campaign(folder, CAMPAIGN))
    return run_campaign(spec, folder / "out", executor="processes", workers=2)


def _rows(table, controller: str) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in ("controller", "wall_time")} for r in canonical(table)
            if r["controller"] == controller]


def _commands(flown, controller: str, model) -> np.ndarray:
    """Run 0's commands of a controller, from the campaign's time series."""
    table = pq.read_table(flown.out / TIMESERIES_DIR / run_file_name(0, CONTROLLERS.index(controller)))
    return np.column_stack([table[n].to_numpy() for n in model.input_names])


def test_the_fmu_flies_the_campaign_as_the_python_mpc_does(flown, htauv_model):
    assert flown.failed == 0
    fmu_rows, python_rows = _rows(flown.rows, "FMU"), _rows(flown.rows, "MPC")
    assert [r["status"] for r in fmu_rows] == ["completed", "completed"]
    assert all(r["dropouts"] > 0 for r in fmu_rows)
    for fmu_row, python_row in zip(fmu_rows, python_rows, strict=True):
        assert fmu_row.keys() == python_row.keys()
        for name, a in fmu_row.items():
            b = python_row[name]
            if isinstance(a, float) and name in METRIC_NAMES:
                assert math.isclose(a, b, rel_tol=ROW_TOLERANCE, abs_tol=ROW_ABSOLUTE), (fmu_row["run_id"], name)
            else:
                assert a == b, (fmu_row["run_id"], name)
    fmu_u, python_u = _commands(flown, "FMU", htauv_model), _commands(flown, "MPC", htauv_model)
    lo, hi = htauv_model.input_bounds
    span = np.where(hi > lo, hi - lo, 1.0)
    assert fmu_u.shape == python_u.shape
    assert (np.abs(fmu_u - python_u) / span).max() <= PARITY


def test_htauv_campaign_replays_the_fmu_s_run_in_a_fresh_process(flown, folder, tmp_path):
    """The command line registers the kind: a process that imported nothing of the toolkit reads the file."""
    out = tmp_path / "replay"
    proc = subprocess.run([sys.executable, "-m", "htauv_cli.main", "campaign", str(folder / "test.toml"), "--replay",
                           "0", "--controller", "FMU", "--out", str(out)], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    (row,) = [r for r in canonical(flown.rows) if r["run_id"] == 0 and r["controller"] == "FMU"]
    assert f"run 0, FMU: completed; pitch RMS {math.degrees(row['pitch_rms']):.3f} deg" in proc.stdout
    assert (out / "mission_fmu.csv").is_file()


def _refused(folder: Path, old: str, new: str, match: str) -> None:
    assert old in CAMPAIGN
    with pytest.raises(ParameterError, match=match):
        load_campaign(write_campaign(folder, CAMPAIGN.replace(old, new), "bad.toml"))


def test_a_file_that_is_no_controller_fmu_of_the_campaign_is_refused_naming_the_key(folder):
    (folder / "notes.fmu").write_text("not an archive")
    key = r"The 'campaign\.controllers\.FMU\.file' key must name"
    _refused(folder, 'file = "mpc.fmu"', 'file = "none.fmu"', f"{key} a file. Got '.*none.fmu', which does not exist")
    _refused(folder, 'file = "mpc.fmu"', 'file = "notes.fmu"',
             f"{key} a controller FMU for the parameter set 'htauv' .*notes.fmu' is not a readable FMU")
    _refused(folder, 'mpc = {computational_delay = "one_step"}\n[faults]',
             'mpc = {computational_delay = "one_step", sample_time = 1.0}\n[faults]',
             f"{key} a controller FMU .*samples every 0.5 s; the settings' 'mpc.sample_time' is 1 s")
    _refused(folder, 'file = "mpc.fmu"\n', "", "missing key 'campaign.controllers.FMU.file': the controller FMU")
    _refused(folder, 'kind = "mpc"\n', 'kind = "mpc"\nfile = "mpc.fmu"\n',
             r"The 'campaign\.controllers\.MPC\.file' key applies to a kind that flies a file. Got kind 'mpc'")
    known = '[uncertain.piston]\nstroke_max = {distribution = "uniform", low = 0.06, high = 0.07, ' \
            'known_to_controller = true}\n[faults]'
    _refused(folder, "[faults]", known,
             r"The 'campaign\.uncertain\.piston\.stroke_max' quantity is known_to_controller, but controller "
             r"'FMU' flies the file")


def test_controller_kinds_register_by_module_path(htauv_model, settings):
    fmu_kind = CONTROLLER_KINDS["fmu"]
    assert fmu_kind.file == "controller FMU" and isinstance(fmu_kind.build, str)
    assert register_controller_kind(fmu_kind) is fmu_kind  # the same entry again: nothing changes
    with pytest.raises(ParameterError, match="a controller kind named 'mpc' is registered already"):
        register_controller_kind(ControllerKind("mpc", "fmu.controller:FmuController", True, "another"))
    missing = ControllerKind("nowhere", "no_such_package.module:Controller", True, "missing")
    with pytest.raises(ParameterError, match="'nowhere' is built by 'no_such_package.module:Controller', which "
                                             "cannot be imported: No module named 'no_such_package'"):
        make_controller(missing, htauv_model, settings)
    with pytest.raises(ParameterError, match="the controller kind 'fmu' takes the path of its controller FMU. "
                                             "Got None instead."):
        make_controller("fmu", htauv_model, settings)


def test_plant_fmus_opened_and_closed_in_turn_keep_working(built_fmu, htauv_model, monkeypatch):
    """Each instance's library is unloaded once (FMPy's freeInstance does it): an instance closed while another
    of the same FMU runs leaves it running, and one opened after both gives the same outputs."""
    unloads: list[tuple[int, int]] = []
    free = fmpy.fmi1.freeLibrary
    monkeypatch.setattr(fmpy.fmi1, "freeLibrary", lambda handle: unloads.append((handle, free(handle))) or 0)
    u = np.zeros(htauv_model.nu)
    for version in (2, 3):
        path = built_fmu(htauv_model, version, "cs")
        first, second = FmuPlant(path, instance_name="first"), FmuPlant(path, instance_name="second")
        first.reset(None, 0.5)
        second.reset(None, 0.5)
        expected = first.advance(u)["theta"]
        first.close()
        assert second.advance(u)["theta"] == expected
        second.close()
        with FmuPlant(path, instance_name="third") as third:
            third.reset(None, 0.5)
            assert third.advance(u)["theta"] == expected
        # one dlclose per instance, each of a handle still open (a freed handle's address may be reused)
        assert len(unloads) == 3 and all(status == 0 for _, status in unloads), unloads
        unloads.clear()
