"""The campaign report: ``summary.md`` and its figures, from the rows.

- ``success_rate.png``: share of runs per controller that succeeded (completed, within the depth
  tolerance), completed outside it, hit the time limit, failed in the plant, or raised;
- ``histograms.png``: the distribution of the main metrics (:data:`REPORT_METRICS`) per controller;
- ``sensitivity.png``: each main metric against each varying quantity, with its Spearman rank
  correlation (``scipy.stats.spearmanr``) per controller; ``tornado.png``: those correlations as a
  tornado chart (the quantities sorted by their largest |rho|);
- ``sensitivity.csv``: every (controller, metric, quantity) rank correlation and its p-value;
- ``summary.md``: the campaign, a table per figure and the 10 worst runs with the command that replays
  each alone.

Angles show in degrees (tables and plot axes only); the dataset keeps SI units.
"""

from __future__ import annotations

import csv
import math
import shlex
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
from matplotlib.figure import Figure
from scipy import stats

from controller.campaign.spec import CampaignSpec
from controller.campaign.task import STATUS_COMPLETED, STATUS_ERROR, STATUS_PLANT_FAILURE, STATUS_TIME_LIMIT
from plant.errors import OutputError
from plant.files import atomic_file
from plant.plotting import new_figure

REPORT_METRICS = ("pitch_rms", "depth_envelope_violation", "elevator_travel", "piston_travel", "pumping_energy",
                  "time_outside_fitted_range")
"""The metrics the report's figures and tables show."""

SENSITIVITY_METRICS = ("pitch_rms", "depth_envelope_violation", "pumping_energy")
"""The metrics of the sensitivity figures (the tables and ``sensitivity.csv`` have all of :data:`REPORT_METRICS`)."""

SENSITIVITY_QUANTITIES = 8
"""Most quantities the sensitivity figure shows: those with the largest rank correlations."""

_DISPLAY: dict[str, tuple[str, float]] = {
    "pitch_rms": ("pitch RMS error [deg]", math.degrees(1.0)),
    "depth_envelope_violation": ("depth envelope violation [m]", 1.0),
    "elevator_travel": ("elevator travel [deg]", math.degrees(1.0)),
    "piston_travel": ("piston travel [m]", 1.0),
    "pumping_energy": ("pumping energy [J]", 1.0),
    "time_outside_fitted_range": ("time outside fitted range [s]", 1.0),
}

OUTCOMES = ("success", "outside depth tolerance", STATUS_TIME_LIMIT, STATUS_PLANT_FAILURE, STATUS_ERROR)
"""How a run ended, best first (the worst runs are sorted by this, then by pitch RMS)."""

WORST = 10
"""Runs in the report's list of worst runs."""

FIGURES = ("success_rate.png", "histograms.png", "sensitivity.png", "tornado.png")
"""The figures :func:`write_report` writes (the last two only if a quantity varies)."""

REPORT_FILES = (*FIGURES, "sensitivity.csv", "summary.md")
"""Every file :func:`write_report` may write into the campaign folder."""


def check_report_destinations(out: str | Path, folders: Sequence[str] = (), what: str = "--out") -> None:
    """Refuse, before any run, a campaign folder in which a report file's name is taken by a folder, or the
    name of one of ``folders`` (the campaign's own, such as ``timeseries``) by a file.

    Raises
    ------
    OutputError
        Naming ``what``, the folder and the file.
    """
    for name in REPORT_FILES:
        target = Path(out) / name
        if target.is_dir():
            raise OutputError(f"{what} '{out}': '{target}' is a folder; the report file '{name}' cannot be "
                              "written there")
    for name in folders:
        target = Path(out) / name
        if target.exists() and not target.is_dir():
            raise OutputError(f"{what} '{out}': '{target}' is a file; the campaign's folder '{name}/' cannot be "
                              "made there")


def _column(rows: pa.Table, name: str) -> np.ndarray:
    return np.asarray(rows[name].to_numpy(zero_copy_only=False), dtype=float)


def outcomes(rows: pa.Table, depth_tolerance: float) -> list[str]:
    """The outcome (:data:`OUTCOMES`) of every row."""
    status = rows["status"].to_pylist()
    depth = _column(rows, "depth_envelope_violation")
    out = []
    for s, d in zip(status, depth):
        if s == STATUS_COMPLETED:
            out.append("success" if d <= depth_tolerance else "outside depth tolerance")
        else:
            out.append(s)
    return out


def rank_correlations(rows: pa.Table, quantities: Sequence[str], metrics: Sequence[str],
                      controllers: Sequence[str]) -> list[dict[str, Any]]:
    """Spearman's rank correlation of each metric with each quantity, per controller.

    Over the rows where both are finite; ``rho`` and ``p`` are NaN where fewer than 3 such rows exist
    or either is constant.

    Returns
    -------
    list of dict
        ``{"controller", "metric", "quantity", "rho", "p", "n"}``.
    """
    names = rows["controller"].to_pylist()
    out = []
    for c in controllers:
        mask = np.array([n == c for n in names], dtype=bool)
        for m in metrics:
            y = _column(rows, m)[mask]
            for q in quantities:
                x = _column(rows, q)[mask]
                ok = np.isfinite(x) & np.isfinite(y)
                rho = p = math.nan
                if ok.sum() >= 3 and np.ptp(x[ok]) > 0 and np.ptp(y[ok]) > 0:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        res = stats.spearmanr(x[ok], y[ok])
                    rho, p = float(res.statistic), float(res.pvalue)
                out.append({"controller": c, "metric": m, "quantity": q, "rho": rho, "p": p, "n": int(ok.sum())})
    return out


def worst_runs(rows: pa.Table, depth_tolerance: float, count: int = WORST) -> list[int]:
    """Row positions of the ``count`` worst runs: by outcome (:data:`OUTCOMES`), then by pitch RMS."""
    rank = [OUTCOMES.index(o) for o in outcomes(rows, depth_tolerance)]
    rms = np.nan_to_num(_column(rows, "pitch_rms"), nan=np.inf)
    order = sorted(range(len(rank)), key=lambda i: (-rank[i], -rms[i]))
    return order[:count]


def replay_command(spec: CampaignSpec, run_id: int, out: Path) -> str:
    """The command that replays ``run_id`` alone into ``out/replay-<id>``."""
    return (f"htauv campaign {shlex.quote(spec.source)} --replay {run_id} "
            f"--out {shlex.quote(str(out / f'replay-{run_id}'))}")


def strongest(quantities: Sequence[str], correlations: list[dict[str, Any]],
              count: int = SENSITIVITY_QUANTITIES) -> list[str]:
    """The ``count`` quantities of the largest |rho| with a metric of :data:`SENSITIVITY_METRICS`."""
    def strength(q: str) -> float:
        values = [abs(r["rho"]) for r in correlations
                  if r["quantity"] == q and r["metric"] in SENSITIVITY_METRICS and math.isfinite(r["rho"])]
        return max(values, default=0.0)

    return sorted(quantities, key=strength, reverse=True)[:count]


def _fmt(v: float, scale: float = 1.0) -> str:
    return "-" if not math.isfinite(v) else f"{v * scale:.4g}"


def _success_figure(controllers: Sequence[str], table: dict[str, dict[str, int]]) -> Figure:
    fig, ax = new_figure(1, 1, figsize=(7, 0.9 + 0.6 * len(controllers)))
    left = np.zeros(len(controllers))
    colours = ("tab:green", "tab:olive", "tab:orange", "tab:red", "tab:purple")
    for outcome, colour in zip(OUTCOMES, colours):
        share = np.array([table[c][outcome] / max(sum(table[c].values()), 1) for c in controllers]) * 100
        ax.barh(controllers, share, left=left, color=colour, label=outcome)
        left += share
    ax.set_xlim(0, 100)
    ax.invert_yaxis()  # the first controller on top
    ax.set_xlabel("runs [%]")
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=3, fontsize=8, frameon=False)
    fig.tight_layout()
    return fig


def _bins(values: np.ndarray) -> np.ndarray:
    """20 common bins over ``values``; one bin around a value that (nearly) never changes."""
    if not values.size:
        return np.array([0.0, 1.0])
    low, high = float(np.min(values)), float(np.max(values))
    width = max(abs(low), abs(high), 1.0) * 1e-9
    if high - low <= width:
        centre = 0.5 * (low + high)
        half = max(abs(centre) * 0.01, 1e-3)
        return np.array([centre - half, centre + half])
    return np.linspace(low, high, 21)


def _histograms(rows: pa.Table, controllers: Sequence[str]) -> Figure:
    fig, axes = new_figure(2, 3, figsize=(12, 6.5))
    names = rows["controller"].to_pylist()
    for ax, metric in zip(np.ravel(axes), REPORT_METRICS):
        label, scale = _DISPLAY[metric]
        values = _column(rows, metric) * scale
        finite = values[np.isfinite(values)]
        bins = _bins(finite)
        for c in controllers:
            v = values[[n == c for n in names]]
            ax.hist(v[np.isfinite(v)], bins=bins, alpha=0.55, label=c)
        ax.set_xlabel(label)
        ax.grid(True, alpha=0.3)
    np.ravel(axes)[0].set_ylabel("runs")
    np.ravel(axes)[0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def _sensitivity(rows: pa.Table, spec: CampaignSpec, quantities: Sequence[str],
                 correlations: list[dict[str, Any]]) -> Figure:
    metrics = SENSITIVITY_METRICS
    fig, axes = new_figure(len(quantities), len(metrics), figsize=(3.6 * len(metrics), 2.6 * len(quantities)),
                           squeeze=False)
    names = rows["controller"].to_pylist()
    rho = {(r["controller"], r["metric"], r["quantity"]): r["rho"] for r in correlations}
    units = {q.name: q.unit for q in spec.quantities}
    for i, q in enumerate(quantities):
        x = _column(rows, q)
        for j, m in enumerate(metrics):
            ax = axes[i][j]
            label, scale = _DISPLAY[m]
            y = _column(rows, m) * scale
            for c in spec.controller_names:
                sel = np.array([n == c for n in names])
                ax.plot(x[sel], y[sel], ".", ms=3, alpha=0.6, label=c)
            ax.set_title(", ".join(f"{c}: rho {_fmt(rho[(c, m, q)])}" for c in spec.controller_names), fontsize=7)
            ax.set_xlabel(f"{q} [{units[q]}]", fontsize=7)
            ax.set_ylabel(label, fontsize=7)
            ax.tick_params(labelsize=7)
            ax.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.6 / len(quantities), top=1 - 0.3 / len(quantities),
                        hspace=0.7, wspace=0.35)
    return fig


def _tornado(spec: CampaignSpec, quantities: Sequence[str], correlations: list[dict[str, Any]]) -> Figure:
    metrics = SENSITIVITY_METRICS
    controllers = spec.controller_names
    fig, axes = new_figure(len(metrics), len(controllers), squeeze=False,
                           figsize=(4.5 * len(controllers), (0.6 + 0.35 * len(quantities)) * len(metrics)))
    rho = {(r["controller"], r["metric"], r["quantity"]): r["rho"] for r in correlations}
    for i, m in enumerate(metrics):
        for j, c in enumerate(controllers):
            ax = axes[i][j]
            values = [rho[(c, m, q)] for q in quantities]
            order = sorted(range(len(quantities)), key=lambda k: abs(np.nan_to_num(values[k])))
            shown = [np.nan_to_num(values[k]) for k in order]
            ax.barh([quantities[k] for k in order], shown, color=["tab:red" if v > 0 else "tab:blue" for v in shown])
            ax.axvline(0.0, color="k", lw=0.6)
            ax.set_xlim(-1, 1)
            ax.set_title(f"{c}: {_DISPLAY[m][0].split(' [')[0]}", fontsize=9)
            ax.tick_params(labelsize=7)
            if not any(math.isfinite(v) for v in values):
                ax.text(0.5, 0.5, "the same in every run (or too few runs): no rank correlation",
                        transform=ax.transAxes, ha="center", va="center", fontsize=8, color="0.4")
            if i == len(metrics) - 1:
                ax.set_xlabel("Spearman rank correlation")
    fig.tight_layout()
    return fig


def _save(fig: Figure, path: Path) -> None:
    with atomic_file(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=110)


def write_report(out: str | Path, spec: CampaignSpec, rows: pa.Table) -> Path:
    """Write ``summary.md``, ``sensitivity.csv`` and the figures (:data:`FIGURES`) into ``out``."""
    out = Path(out)
    controllers = spec.controller_names
    names = rows["controller"].to_pylist()
    result = outcomes(rows, spec.depth_tolerance)
    counts = {c: {o: sum(1 for n, r in zip(names, result) if n == c and r == o) for o in OUTCOMES}
              for c in controllers}
    quantities = [q.name for q in spec.varying]
    correlations = rank_correlations(rows, quantities, REPORT_METRICS, controllers)
    _save(_success_figure(controllers, counts), out / "success_rate.png")
    _save(_histograms(rows, controllers), out / "histograms.png")
    if quantities:
        _save(_sensitivity(rows, spec, strongest(quantities, correlations), correlations), out / "sensitivity.png")
        _save(_tornado(spec, quantities, correlations), out / "tornado.png")
    with atomic_file(out / "sensitivity.csv", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=["controller", "metric", "quantity", "rho", "p", "n"])
        writer.writeheader()
        writer.writerows(correlations)
    text = _summary(spec, rows, out, counts, correlations, quantities)
    with atomic_file(out / "summary.md") as fh:
        fh.write(text)
    return out / "summary.md"


def _summary(spec: CampaignSpec, rows: pa.Table, out: Path, counts: dict[str, dict[str, int]],
             correlations: list[dict[str, Any]], quantities: list[str]) -> str:
    controllers = spec.controller_names
    cases = len(set(rows["run_id"].to_pylist()))
    integrator = spec.integrator_label
    lines = [f"# Campaign '{spec.name}'", "",
             (f"{cases} run{'s' if cases != 1 else ''} x {len(controllers)} controller"
              f"{'s' if len(controllers) != 1 else ''} ({rows.num_rows} missions) from `{spec.source}`; "
             f"{spec.sampling} plan, master seed {spec.seed}; {spec.mission_kind} mission; plant integrator "
             f"{integrator}; fingerprint `{spec.fingerprint()}`. A run succeeds if it completes within "
             f"{spec.depth_tolerance:g} m of its depth envelope."), "",
             "| quantity | unit | value | known to the controller |", "|---|---|---|---|"]
    lines += [f"| `{q.name}` | {q.unit} | {q.distribution.describe()} | {'yes' if q.known_to_controller else 'no'} |"
              for q in spec.quantities] or ["| (none: the runs differ by their noise only) | | | |"]
    lines += ["", "## Success per controller", "", "![success rate](success_rate.png)", "",
              "| controller | runs | " + " | ".join(OUTCOMES) + " | success rate |",
              "|---|---|" + "---|" * len(OUTCOMES) + "---|"]
    for c in controllers:
        total = sum(counts[c].values())
        rate = counts[c]["success"] / total if total else math.nan
        lines.append(f"| {c} | {total} | " + " | ".join(str(counts[c][o]) for o in OUTCOMES)
                     + f" | {_fmt(rate * 100)} % |")
    lines += ["", "## Metrics", "", "![histograms](histograms.png)", "",
              "| metric | controller | median | p95 | max |", "|---|---|---|---|---|"]
    names = rows["controller"].to_pylist()
    for m in REPORT_METRICS:
        label, scale = _DISPLAY[m]
        for c in controllers:
            v = _column(rows, m)[[n == c for n in names]]
            v = v[np.isfinite(v)]
            stat = [np.median(v), np.percentile(v, 95), np.max(v)] if v.size else [math.nan] * 3
            lines.append(f"| {label} | {c} | " + " | ".join(_fmt(s, scale) for s in stat) + " |")
    lines += ["", "## Sensitivities", ""]
    if quantities:
        lines += [("Spearman rank correlation of each metric with each varying quantity (`sensitivity.csv` "
                   "has them all, with p-values)."), "", "![tornado](tornado.png)", "",
                  "![sensitivity](sensitivity.png)", "",
                  "| controller | metric | " + " | ".join(f"`{q}`" for q in quantities) + " |",
                  "|---|---|" + "---|" * len(quantities)]
        rho = {(r["controller"], r["metric"], r["quantity"]): r["rho"] for r in correlations}
        for c in controllers:
            for m in REPORT_METRICS:
                lines.append(f"| {c} | {m} | " + " | ".join(_fmt(rho[(c, m, q)]) for q in quantities) + " |")
    else:
        lines.append("No quantity varies between the runs.")
    lines += ["", f"## The {WORST} worst runs", "",
              "| run | controller | outcome | pitch RMS [deg] | depth violation [m] | error | replay |",
              "|---|---|---|---|---|---|---|"]
    result = outcomes(rows, spec.depth_tolerance)
    ids, errors = rows["run_id"].to_pylist(), rows["error"].to_pylist()
    rms, depth = _column(rows, "pitch_rms"), _column(rows, "depth_envelope_violation")
    for i in worst_runs(rows, spec.depth_tolerance):
        err = (errors[i] or "").replace("|", "/")
        err = err if len(err) <= 90 else err[:87] + "..."
        lines.append(f"| {ids[i]} | {names[i]} | {result[i]} | {_fmt(rms[i], math.degrees(1.0))} | {_fmt(depth[i])} "
                     f"| {err} | `{replay_command(spec, ids[i], out)}` |")
    return "\n".join(lines) + "\n"
