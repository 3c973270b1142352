"""The sampling plan: the value of every quantity in each run, and each run's noise seed.

A run id ``k`` is one sampled case (flown by every controller of the campaign); its values are a
pure function of the campaign and ``k``, so a task computes its own (:func:`case_values`) and any
executor gives the same. The plans, each a stream of the master seed (numpy ``SeedSequence``):

- ``random``: independent uniform numbers per run (stream 1, run id) -- any prefix is the same plan;
- ``lhs``: a Latin hypercube of the file's ``runs`` points (``scipy.stats.qmc.LatinHypercube``,
  stream 2); ``--runs N`` takes its first N points;
- ``sobol``: a scrambled Sobol' sequence (``scipy.stats.qmc.Sobol``, stream 3), run ``k`` its
  ``k``-th point -- any prefix is the same plan;
- ``grid``: the full factorial of the grid quantities, the first quantity varying slowest.

The uniform numbers go through each distribution's inverse CDF
(:meth:`controller.campaign.distributions.Distribution.ppf`). Each run's measurement noise and
dropouts are seeded from stream 0 and the run id: the same for every controller (a paired comparison).
"""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np
from scipy.stats import qmc

from controller.campaign.limits import MAX_RUNS, check_missions
from controller.campaign.spec import CampaignSpec
from plant.errors import ParameterError

_NOISE, _RANDOM, _LHS, _SOBOL = 0, 1, 2, 3
"""Streams of the master seed."""


def check_runs(spec: CampaignSpec, runs: int | None) -> int:
    """The number of runs to fly: the file's, or ``runs`` (``--runs``) taken from the same plan.

    Raises
    ------
    ParameterError
        If ``runs`` is not a whole number >= 1, exceeds :data:`~controller.campaign.spec.MAX_RUNS` (before
        anything is allocated for them), or exceeds the plan of a Latin hypercube or grid.
    """
    if runs is None:
        return spec.runs
    if isinstance(runs, bool) or not isinstance(runs, (int, np.integer)) or runs < 1:
        raise ParameterError(f"The number of runs must be a whole number >= 1. Got {runs!r} instead.")
    if runs > MAX_RUNS:
        raise ParameterError(f"--runs {runs} exceeds the most runs of a campaign, {MAX_RUNS} (the limit of "
                             "'campaign.runs' too)")
    check_missions(int(runs), len(spec.controllers), "--runs")
    if spec.sampling in ("lhs", "grid") and runs > spec.runs:
        raise ParameterError(f"--runs {runs} exceeds the campaign's {spec.sampling} plan of {spec.runs} runs "
                             f"(a {'Latin hypercube' if spec.sampling == 'lhs' else 'grid'} has a fixed size: "
                             "raise 'campaign.runs' instead)")
    return int(runs)


def run_seed(spec: CampaignSpec, run_id: int) -> int:
    """The noise and dropout seed of run ``run_id`` (every controller of the run gets the same)."""
    return int(np.random.SeedSequence([spec.seed, _NOISE, run_id]).generate_state(1, np.uint32)[0])


def _rng(spec: CampaignSpec, *stream: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([spec.seed, *stream]))


@functools.lru_cache(maxsize=8)
def _latin_hypercube(seed: int, d: int, n: int) -> np.ndarray:
    rng = np.random.default_rng(np.random.SeedSequence([seed, _LHS]))
    return qmc.LatinHypercube(d, rng=rng).random(n)


def unit_row(spec: CampaignSpec, run_id: int) -> np.ndarray:
    """Uniform numbers in [0, 1) of run ``run_id`` for the drawn quantities, shape (d,)."""
    d = sum(1 for q in spec.quantities if q.distribution.sampled)
    if d == 0:
        return np.zeros(0)
    if spec.sampling == "random":
        return _rng(spec, _RANDOM, run_id).random(d)
    if spec.sampling == "lhs":
        if run_id >= spec.runs:
            raise ParameterError(f"run {run_id} is outside the Latin hypercube of {spec.runs} runs")
        return _latin_hypercube(spec.seed, d, spec.runs)[run_id]
    if spec.sampling == "sobol":
        sobol = qmc.Sobol(d, scramble=True, rng=_rng(spec, _SOBOL))
        if run_id:
            sobol.fast_forward(run_id)
        return sobol.random(1)[0]
    raise ParameterError(f"the '{spec.sampling}' plan draws no random numbers")


def _grid_point(spec: CampaignSpec, run_id: int) -> dict[str, float]:
    grids = [q for q in spec.quantities if q.distribution.kind == "grid"]
    sizes = [len(q.distribution.values) for q in grids]
    if run_id >= math.prod(sizes):
        raise ParameterError(f"run {run_id} is outside the grid of {math.prod(sizes)} points")
    out = {}
    rest = run_id
    for q, size, stride in zip(grids, sizes, _strides(sizes)):
        out[q.name] = q.distribution.values[(rest // stride) % size]
    return out


def _strides(sizes: list[int]) -> list[int]:
    """Mixed-radix strides, the first size slowest."""
    out = []
    for i in range(len(sizes)):
        out.append(math.prod(sizes[i + 1:]))
    return out


def check_run_id(run_id: int, what: str = "A run id") -> int:
    """``run_id`` as an int if it is a whole number in ``[0, MAX_RUNS)``; ParameterError naming ``what``."""
    if isinstance(run_id, bool) or not isinstance(run_id, (int, np.integer)) or run_id < 0:
        raise ParameterError(f"{what} must be a whole number >= 0. Got {run_id!r} instead.")
    if run_id >= MAX_RUNS:
        raise ParameterError(f"{what} must be below {MAX_RUNS}, the most runs of a campaign. Got {run_id} instead.")
    return int(run_id)


def case_values(spec: CampaignSpec, run_id: int) -> dict[str, float]:
    """Every quantity's value in run ``run_id`` (SI units), by name, in the campaign's order.

    Raises
    ------
    ParameterError
        If ``run_id`` is negative, not below :data:`~controller.campaign.spec.MAX_RUNS`, or outside a
        fixed-size plan (Latin hypercube, grid).
    """
    run_id = check_run_id(run_id)
    grid = _grid_point(spec, run_id) if spec.sampling == "grid" else {}
    u = iter(unit_row(spec, run_id)) if spec.sampling != "grid" else iter(())
    out = {}
    for q in spec.quantities:
        dist = q.distribution
        if dist.kind == "grid":
            out[q.name] = float(grid[q.name])
        elif dist.sampled:
            out[q.name] = float(dist.ppf(next(u)))
        else:
            out[q.name] = dist.a
    return out


def plan_table(spec: CampaignSpec, runs: int | None = None) -> dict[str, np.ndarray]:
    """The values of every quantity over runs ``0 .. runs - 1`` (default the file's), shape (runs,) each."""
    n = check_runs(spec, runs)
    rows = [case_values(spec, k) for k in range(n)]
    names = [q.name for q in spec.quantities]
    return {name: np.array([r[name] for r in rows]) for name in names}


def grid_points(spec: CampaignSpec) -> list[tuple[float, ...]]:
    """The full factorial of the grid quantities (for checks), in run-id order."""
    grids = [q.distribution.values for q in spec.quantities if q.distribution.kind == "grid"]
    return list(itertools.product(*grids))
