"""The limits on what a campaign costs, each checked before anything is allocated, built or flown, the
message naming the key or flag (``campaign.runs``, ``--runs``, ``campaign.plant.rk4_step``, ...)."""

from __future__ import annotations

from plant.errors import ParameterError

MAX_RUNS = 10_000_000
"""Most sampled cases of one campaign (``runs``, ``--runs``); run ids are below it."""

MAX_MISSIONS = 20_000_000
"""Most missions of one campaign (runs times controllers): every one is a task listed before the first run."""

MAX_CONTROLLERS = 16
"""Most controllers of one campaign: each is built (trims, QPs) on the base model before the first run."""

MAX_LHS_VALUES = 10_000_000
"""Most values of a Latin hypercube (runs times drawn quantities): the whole plan is drawn at once (8 bytes each)."""

MAX_TIMESERIES = 100
"""Most runs whose full time series a campaign keeps (``[report] timeseries``; megabytes each)."""

MAX_RK4_STEPS_PER_SAMPLE = 10_000
"""Most RK4 steps of the plant per controller sample (``[plant] rk4_step`` at least the sample time
over this: 5e-5 s at 0.5 s, the least step ``htauv fmu build`` takes too)."""


def check_missions(runs: int, controllers: int, what: str) -> None:
    """Refuse more than :data:`MAX_MISSIONS` missions (``runs`` times ``controllers``), naming ``what``."""
    if runs * controllers > MAX_MISSIONS:
        raise ParameterError(f"{what} {runs} with {controllers} controllers makes {runs * controllers} missions; at "
                             f"most {MAX_MISSIONS} are allowed (each is a task listed before the first run)")
