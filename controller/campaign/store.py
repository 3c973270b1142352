"""The campaign's Parquet dataset: one row per run, written as runs finish.

Layout of a campaign folder ``DIR``::

    DIR/campaign.json          what the rows are (fingerprint, quantities, metrics, controllers)
    DIR/runs/run-0000017-1.parquet   one file per finished run (run id 17, the campaign's 2nd controller)
    DIR/runs/part-0001.parquet       the finished runs gathered into one file at the end of a campaign
    DIR/timeseries/run-0000017-1.parquet   full time series of the runs the campaign keeps

Each run's file is written beside its place under a name starting with a dot (which Parquet readers
skip) and renamed into place, so a kill at any moment leaves only whole rows. At the end the rows are
gathered into one ``part-`` file, written the same way before the single files are removed; a row
present twice (a kill between the two) is read once. :func:`read_rows` reads the dataset as a
``pyarrow.Table`` (``pyarrow.dataset`` over ``DIR/runs``), whatever state a kill left.

Every file carries the campaign's fingerprint in its schema's metadata. Before a resume writes anything,
every row file is read: a file of another campaign (another fingerprint) is refused, whatever
``campaign.json`` says; a file that cannot be read as this campaign's rows (cut short, empty, not
Parquet, rows that are not the ones its name says) is damaged, set aside into ``DIR/damaged/`` (moved,
never deleted) and its runs are flown again.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.dataset as pads
import pyarrow.parquet as pq

from controller.campaign.metrics import METRICS
from controller.campaign.spec import CampaignSpec
from controller.campaign.task import TaskResult
from plant.errors import OutputError, ParameterError
from plant.files import atomic_file, check_writable_folder

RUNS_DIR = "runs"
TIMESERIES_DIR = "timeseries"
DAMAGED_DIR = "damaged"
MANIFEST = "campaign.json"

_RUN_FILE = re.compile(r"^run-(\d+)-(\d+)\.parquet$")
_PART_FILE = re.compile(r"^part-(\d+)\.parquet$")


def row_schema(spec: CampaignSpec) -> pa.Schema:
    """The rows' columns: keys, seed, status, completed, error, every quantity and every metric (units in the
    field metadata, the fingerprint in the schema's)."""
    fields = [pa.field("run_id", pa.int64(), nullable=False), pa.field("controller", pa.string(), nullable=False),
              pa.field("seed", pa.int64()), pa.field("status", pa.string()), pa.field("completed", pa.bool_()),
              pa.field("error", pa.string())]
    fields += [pa.field(q.name, pa.float64(), metadata={"unit": q.unit}) for q in spec.quantities]
    fields += [pa.field(name, pa.float64(), metadata={"unit": unit}) for name, unit in METRICS]
    return pa.schema(fields, metadata={"fingerprint": spec.fingerprint(), "campaign": spec.name})


def run_file_name(run_id: int, controller_index: int) -> str:
    return f"run-{run_id:07d}-{controller_index}.parquet"


def _write_table(table: pa.Table, path: Path) -> None:
    with atomic_file(path, "wb") as fh:
        pq.write_table(table, fh)


def manifest(spec: CampaignSpec) -> dict[str, Any]:
    """What ``DIR/campaign.json`` says of the rows."""
    return {"name": spec.name, "source": spec.source, "fingerprint": spec.fingerprint(),
            "controllers": [{"name": c.name, "kind": c.kind} for c in spec.controllers],
            "sampling": spec.sampling, "runs": spec.runs, "seed": spec.seed,
            "integrator": spec.integrator_label,
            "quantities": [{"name": q.name, "unit": q.unit, "distribution": q.distribution.describe(),
                            "known_to_controller": q.known_to_controller} for q in spec.quantities],
            "metrics": [{"name": n, "unit": u} for n, u in METRICS]}


class RunStore:
    """The rows of one campaign in ``out``, checked before any run.

    Parameters
    ----------
    out : str or Path
        The campaign folder (created if missing).
    spec : CampaignSpec
    resume : bool
        Continue the rows already in ``out`` (they must be of the same campaign); without it ``out``
        must not hold a campaign's rows yet.

    Attributes
    ----------
    damaged : list of Path
        With ``resume``: the row files that cannot be read as this campaign's rows, which :meth:`open`
        sets aside into ``out/damaged/``.
    set_aside : list of Path
        Where :meth:`open` moved them.

    Raises
    ------
    OutputError
        If ``out`` cannot be written, or holds rows and ``resume`` is false.
    ParameterError
        If ``resume`` and ``out`` holds the rows of another campaign (its manifest's or any row file's
        fingerprint is another).
    """

    def __init__(self, out: str | Path, spec: CampaignSpec, *, resume: bool = False) -> None:
        self.out = Path(out)
        self.spec = spec
        self.schema = row_schema(spec)
        check_writable_folder(self.out, "--out")
        self.runs_dir = self.out / RUNS_DIR
        held = self._held_files()
        manifest_path = self.out / MANIFEST
        if (held or manifest_path.exists()) and not resume:
            raise OutputError(f"--out '{self.out}' already holds the rows of a campaign; add --resume to complete "
                              "it, or choose another folder")
        if resume and manifest_path.exists():
            try:
                found = json.loads(manifest_path.read_text("utf-8")).get("fingerprint")
            except (OSError, ValueError, AttributeError) as exc:
                raise OutputError(f"--out '{self.out}': cannot read {MANIFEST} ({exc})") from None
            if found != spec.fingerprint():
                raise ParameterError(f"--resume: '{self.out}' holds the rows of another campaign (fingerprint "
                                     f"{found}, this file's {spec.fingerprint()}): the campaign file or its "
                                     "parameter and settings files changed; choose another --out")
        self.damaged: list[Path] = []
        self.set_aside: list[Path] = []
        self._done: set[tuple[int, str]] = set()
        for path in held:
            keys = self._rows_of(path)
            if keys is None:
                self.damaged.append(path)
            else:
                self._done |= keys

    def _rows_of(self, path: Path) -> set[tuple[int, str]] | None:
        """The ``(run_id, controller)`` of a row file of this campaign; None for a damaged file.

        Raises
        ------
        ParameterError
            If the file holds the rows of another campaign.
        """
        try:
            table = pq.read_table(path) if path.is_file() else None
        except (OSError, ValueError, pa.ArrowException):
            table = None
        metadata = (table.schema.metadata or {}) if table is not None else {}
        found = metadata.get(b"fingerprint", b"").decode("utf-8", errors="replace")
        if table is None or not found:
            return None
        if found != self.spec.fingerprint():
            raise ParameterError(f"--resume: '{self.out}' holds the rows of another campaign ('{path.name}' has "
                                 f"the fingerprint {found}, this file's is {self.spec.fingerprint()}): the "
                                 "campaign file or its parameter and settings files changed; choose another --out")
        if [(f.name, f.type) for f in table.schema] != [(f.name, f.type) for f in self.schema]:
            return None
        keys = set(zip(table["run_id"].to_pylist(), table["controller"].to_pylist()))
        names = self.spec.controller_names
        if not keys or any(c not in names or not isinstance(k, int) or k < 0 for k, c in keys):
            return None
        if (m := _RUN_FILE.match(path.name)) is not None:
            index = int(m.group(2))
            expected = {(int(m.group(1)), names[index])} if index < len(names) else set()
            if table.num_rows != 1 or keys != expected:
                return None
        return keys

    def _held_files(self) -> list[Path]:
        if not self.runs_dir.is_dir():
            return []
        return sorted(p for p in self.runs_dir.iterdir() if _RUN_FILE.match(p.name) or _PART_FILE.match(p.name))

    def open(self) -> None:
        """Create the folders, set the damaged row files aside and write the manifest (before the first run)."""
        try:
            self.runs_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"--out '{self.out}': cannot create '{self.runs_dir}' ({exc.strerror})") from None
        for folder in (self.out, self.runs_dir, self.out / TIMESERIES_DIR):
            _remove_partial(folder)
        self.set_aside = [_set_aside(path, self.out / DAMAGED_DIR) for path in self.damaged]
        with atomic_file(self.out / MANIFEST) as fh:
            json.dump(manifest(self.spec), fh, indent=2)
            fh.write("\n")

    def done(self) -> set[tuple[int, str]]:
        """``(run_id, controller)`` of the rows already written (of the files that are not damaged)."""
        return set(self._done)

    def write(self, result: TaskResult) -> None:
        """Write one finished run (and its time series), atomically."""
        row = result.row
        index = self.spec.controller_names.index(row["controller"])
        table = pa.Table.from_pylist([row], schema=self.schema)
        _write_table(table, self.runs_dir / run_file_name(row["run_id"], index))
        if result.series is not None:
            units = result.units or {}
            fields = [pa.field(n, pa.float64(), metadata={"unit": units.get(n, "-")}) for n in result.series]
            series = pa.Table.from_arrays([pa.array(v) for v in result.series.values()], schema=pa.schema(fields))
            _write_table(series, self.out / TIMESERIES_DIR / run_file_name(row["run_id"], index))

    def compact(self) -> Path | None:
        """Gather every row into one new ``part-`` file and remove the files it replaces."""
        held = self._held_files()
        if len(held) <= 1:
            return held[0] if held else None
        table = read_rows(self.out, spec=self.spec)
        parts = [int(m.group(1)) for p in held if (m := _PART_FILE.match(p.name))]
        target = self.runs_dir / f"part-{max(parts, default=0) + 1:04d}.parquet"
        _write_table(table, target)
        for path in held:
            path.unlink(missing_ok=True)
        return target


def _dataset_files(runs_dir: Path) -> list[str]:
    return sorted(str(p) for p in runs_dir.iterdir()
                  if p.is_file() and (_RUN_FILE.match(p.name) or _PART_FILE.match(p.name)))


def read_rows(out: str | Path, *, columns: Sequence[str] | None = None, spec: CampaignSpec | None = None) -> pa.Table:
    """The campaign's rows in ``out`` as a ``pyarrow.Table``, one per ``(run_id, controller)``, sorted
    by run id and then by the controllers' order (their names without ``spec``).

    Raises
    ------
    ParameterError
        If ``out`` holds no campaign rows.
    """
    runs_dir = Path(out) / RUNS_DIR
    files = _dataset_files(runs_dir) if runs_dir.is_dir() else []
    if not files:
        raise ParameterError(f"'{out}' holds no campaign rows (no Parquet files in '{runs_dir}')")
    schema = row_schema(spec) if spec is not None else None
    table = pads.dataset(files, format="parquet", schema=schema).to_table(columns=list(columns) if columns else None)
    return _unique_sorted(table, spec.controller_names if spec is not None else None)


def _unique_sorted(table: pa.Table, controllers: Sequence[str] | None) -> pa.Table:
    ids = table["run_id"].to_numpy()
    names = table["controller"].to_pylist()
    order = {n: i for i, n in enumerate(controllers if controllers else sorted(set(names)))}
    rank = np.array([order.get(n, len(order)) for n in names], dtype=np.int64)
    keys = ids.astype(np.int64) * (len(order) + 1) + rank
    _, first = np.unique(keys, return_index=True)  # sorted keys, first occurrence of each
    return table.take(pa.array(first))


def missing_runs(done: Iterable[tuple[int, str]], runs: int, controllers: Sequence[str]) -> list[tuple[int, str]]:
    """``(run_id, controller)`` of the runs ``0 .. runs - 1`` not in ``done``, in run order."""
    have = set(done)
    return [(k, c) for k in range(runs) for c in controllers if (k, c) not in have]


def _set_aside(path: Path, folder: Path) -> Path:
    """Move a damaged file into ``folder`` (created if missing) under a name not taken there; its new path."""
    try:
        folder.mkdir(exist_ok=True)
        target = folder / path.name
        n = 1
        while target.exists():
            target = folder / f"{path.name}.{n}"
            n += 1
        os.rename(path, target)
    except OSError as exc:
        raise OutputError(f"--out: cannot move the damaged '{path}' into '{folder}' ({exc.strerror})") from None
    return target


def _remove_partial(folder: Path) -> None:
    """Remove the temporary files a kill may have left (names starting with a dot, ending .partial)."""
    if folder.is_dir():
        for p in folder.iterdir():
            if p.name.startswith(".") and p.name.endswith(".partial") and p.is_file():
                os.unlink(p)
