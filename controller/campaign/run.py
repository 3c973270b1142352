"""Running a campaign, and replaying one of its runs.

:func:`run_campaign` checks everything first (the campaign, the run count, the executor's flags and
scheduler, the output folder and, on a resume, every row file in it, every controller built once on the
base model) and starts the executor, all before it writes anything; then it submits the missing runs to
the executor (:mod:`controller.campaign.executors`) a few per worker at a time and writes each row the
moment its future completes (:mod:`controller.campaign.store`), so an interrupted campaign keeps every
finished run and ``resume=True`` flies only the missing ones. A run an interruption (Ctrl-C, SIGTERM:
:mod:`plant.interrupts`) reached is never stored, whatever the run made of it. At the end the rows are
gathered and the report is written (:mod:`controller.campaign.report`).

:func:`replay_run` flies one run id alone, in this process, through the same task, and writes its full
mission outputs.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import sys
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from controller.campaign.executors import ExecutorError, check_executor, check_scheduler, open_executor
from controller.campaign.report import check_report_destinations, write_report
from controller.campaign.sampling import check_run_id, check_runs
from controller.campaign.spec import CampaignSpec, load_campaign
from controller.campaign.store import (
    DAMAGED_DIR,
    MANIFEST,
    RUNS_DIR,
    TIMESERIES_DIR,
    RunStore,
    missing_runs,
    read_rows,
    row_schema,
)
from controller.campaign.task import (
    STATUS_ERROR,
    STATUS_PLANT_FAILURE,
    TaskResult,
    build_controller,
    close_controller,
    fly,
    run_task,
)
from controller.reports.mission import mission_output_names, write_mission_outputs
from plant import interrupts
from plant.errors import HtauvError, OutputError, ParameterError
from plant.output_folder import OutputFolder

TASKS_PER_SLOT = 2
"""Tasks submitted per worker slot at a time: every worker has its next task waiting, and an
interrupted campaign has little work in flight."""


@dataclass
class CampaignResult:
    """What :func:`run_campaign` did.

    Attributes
    ----------
    out : Path
        The campaign folder.
    rows : pyarrow.Table
        Every row in the folder (:func:`controller.campaign.store.read_rows`).
    flown, failed : int
        Runs flown now, and how many of them failed (error or plant failure).
    executor : str
        Where they ran.
    report : Path
        ``out/summary.md``.
    """

    out: Path
    rows: pa.Table
    flown: int
    failed: int
    executor: str
    report: Path


def _spec(campaign: CampaignSpec | str | Path) -> CampaignSpec:
    return campaign if isinstance(campaign, CampaignSpec) else load_campaign(campaign)


def preflight(spec: CampaignSpec) -> None:
    """Build every controller once on the base model: a settings or trim problem that every run would
    hit is refused before any run."""
    for c in spec.controllers:
        try:
            close_controller(build_controller(spec, c))
        except HtauvError as exc:
            raise type(exc)(f"{spec.source}: controller '{c.name}': {exc}") from None


def _progress_bar(enabled: bool, total: int, label: str):
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc=label, disable=not enabled, file=sys.stderr, dynamic_ncols=True)


def _fly_all(spec: CampaignSpec, store: RunStore, todo: list[tuple[int, str]], executor: cf.Executor, slots: int,
             description: str, progress: bool, on_row: Callable[[dict[str, Any]], None] | None) -> tuple[int, int]:
    """Submit ``todo`` a window at a time, write each row as it completes; returns (flown, failed)."""
    window = 1 if slots <= 1 else TASKS_PER_SLOT * slots
    pending = iter(todo)
    inflight: dict[cf.Future, tuple[int, str]] = {}
    flown = failed = 0
    bar = _progress_bar(progress, len(todo), spec.name)

    def refill() -> None:
        while len(inflight) < window:
            key = next(pending, None)
            if key is None:
                return
            inflight[executor.submit(run_task, spec, *key)] = key

    try:
        refill()
        while inflight:
            done, _ = cf.wait(inflight, return_when=cf.FIRST_COMPLETED)
            for future in done:
                run_id, controller = inflight.pop(future)
                try:
                    result: TaskResult = future.result()
                except Exception as exc:  # noqa: BLE001 (a worker lost, a task that could not be shipped)
                    interrupts.check()  # a worker ended by the signal that stops this process: no lost run
                    raise ExecutorError(f"the executor ({description}) lost run {run_id} ({controller}): "
                                        f"{type(exc).__name__}: {' '.join(str(exc).split())}; the {flown} runs "
                                        f"finished now are kept in '{store.runs_dir}': run again with --resume "
                                        "to fly the rest") from None
                # a run whose interruption a library took as its own failure (an error row) is no result
                interrupts.check()
                store.write(result)
                if on_row is not None:
                    on_row(result.row)
                flown += 1
                failed += result.row["status"] in (STATUS_ERROR, STATUS_PLANT_FAILURE)
                bar.update(1)
                bar.set_postfix(failed=failed, refresh=False)
            refill()
    finally:
        for future in inflight:
            future.cancel()
        bar.close()
    return flown, failed


def run_campaign(campaign: CampaignSpec | str | Path, out: str | Path, *, executor: str = "processes",
                 workers: int | None = None, scheduler: str | None = None, runs: int | None = None,
                 resume: bool = False, progress: bool = False,
                 on_row: Callable[[dict[str, Any]], None] | None = None,
                 on_note: Callable[[str], None] | None = None) -> CampaignResult:
    """Fly a campaign's runs and write its dataset and report into ``out``.

    Parameters
    ----------
    campaign : CampaignSpec or path
        A loaded campaign (:func:`controller.campaign.load_campaign`) or its file.
    out : str or Path
        The campaign folder: ``runs/`` (Parquet rows), ``summary.md`` and the figures.
    executor : {"serial", "processes", "dask"}
        Where the runs fly (:mod:`controller.campaign.executors`); the rows are the same on any.
    workers : int, optional
        Worker processes of the local pool or LocalCluster (default: the machine's cores).
    scheduler : str, optional
        Address of an existing Dask scheduler (with ``executor="dask"``).
    runs : int, optional
        Fly runs ``0 .. runs - 1`` of the same plan instead of the file's number.
    resume : bool
        Complete the campaign already in ``out``: fly only its missing runs.
    progress : bool
        Draw a progress bar (runs done, failures, runs/s, ETA) on stderr.
    on_row : callable, optional
        Called with each row (a dict) once it is written.
    on_note : callable, optional
        Called with a one-line note (damaged row files set aside on a resume); default: a warning.

    Returns
    -------
    CampaignResult

    Raises
    ------
    ParameterError, OutputError
        For a bad campaign, run count, flag, scheduler or output folder, or a resume onto another
        campaign's rows -- before anything is written.
    ExecutorError
        If the executor cannot start (before anything is written) or loses a run (the finished rows are kept).
    plant.interrupts.Interrupted
        On SIGINT or SIGTERM inside :func:`plant.interrupts.stop_signals` (the finished rows are kept).
    """
    spec = _spec(campaign)
    n = check_runs(spec, runs)
    check_executor(executor, workers, scheduler)
    if executor == "dask" and scheduler is not None:
        check_scheduler(scheduler)
    check_report_destinations(out, (TIMESERIES_DIR,) if spec.timeseries else ())
    store = RunStore(out, spec, resume=resume)
    preflight(spec)
    todo = missing_runs(store.done(), n, spec.controller_names)
    flown = failed = 0
    description = "nothing to fly"
    with contextlib.ExitStack() as stack:
        if todo:
            pool, slots, description = stack.enter_context(open_executor(executor, workers, scheduler))
        store.open()  # the first write
        if store.set_aside:
            _note(on_note, f"set aside {len(store.set_aside)} damaged row file"
                           f"{'s' if len(store.set_aside) > 1 else ''} into '{store.out / DAMAGED_DIR}' "
                           f"({', '.join(p.name for p in store.damaged)}); their runs fly again")
        if todo:
            flown, failed = _fly_all(spec, store, todo, pool, slots, description, progress, on_row)
    store.compact()
    rows = read_rows(store.out, spec=spec)
    report = write_report(store.out, spec, rows)
    return CampaignResult(store.out, rows, flown, failed, description, report)


def _note(on_note: Callable[[str], None] | None, text: str) -> None:
    if on_note is not None:
        on_note(text)
    else:
        warnings.warn(text, stacklevel=3)


@dataclass
class ReplayResult:
    """What :func:`replay_run` wrote: the rows of the run (one per controller) and the files."""

    rows: pa.Table
    paths: dict[str, Path]


def replay_run(campaign: CampaignSpec | str | Path, run_id: int, out: str | Path, *,
               controllers: Sequence[str] | None = None) -> ReplayResult:
    """Fly run ``run_id`` alone (every controller, or ``controllers``) and write its full mission outputs.

    Writes into ``out``: a CSV per controller (every state, input, output and log column per step),
    ``mission.png``, ``summary.md`` and ``run.parquet`` (the run's rows, as in the campaign's dataset).

    Raises
    ------
    ParameterError
        For a run id outside the plan or an unknown controller name; OutputError for ``out``.
    """
    spec = _spec(campaign)
    run_id = check_run_id(run_id, "--replay")
    if (Path(out) / MANIFEST).exists() or (Path(out) / RUNS_DIR).is_dir():
        raise OutputError(f"--out '{out}' holds a campaign ({MANIFEST}, {RUNS_DIR}/): a replay there would "
                          "overwrite its summary.md; give the replay a folder of its own")
    if spec.sampling in ("lhs", "grid") and run_id >= spec.runs:
        raise ParameterError(f"--replay {run_id}: the campaign's {spec.sampling} plan has runs 0 to {spec.runs - 1}")
    names = list(controllers) if controllers else list(spec.controller_names)
    for name in names:
        spec.controller(name)
    preflight(spec)
    folder = OutputFolder(out, [*mission_output_names([spec.controller(n) for n in names]), "run.parquet"],
                          what="--out")
    flown = [fly(spec, run_id, name) for name in names]
    rows = pa.Table.from_pylist([row for row, _ in flown], schema=row_schema(spec))
    results = [r for _, r in flown if r is not None]
    with folder:
        paths: dict[str, Path] = {}
        if results:
            title = f"{spec.name}: run {run_id}"
            paths = {k: folder.final(v.name) for k, v in write_mission_outputs(results, folder.folder, title).items()}
        pq.write_table(rows, folder.path("run.parquet"))
        paths["rows"] = folder.final("run.parquet")
    return ReplayResult(rows, paths)
