"""The closed-loop MPC step (filter + QP + projection) timed per solver and mode, for ``benchmarks/bench_mpc.py``.

Each mission is flown once per solver, recording the measurements its controller received. Fresh
controllers then replay them, ``REPEATS`` per solver, interleaved step by step: the controller is a
deterministic function of its measurements, so every replay takes the flight's steps again (checked
on the first inputs), and a step's time is the least over its replays, which drops the preemptions
of a shared machine. The QP's own time (the log's ``solve_time``) is taken the same way.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from controller.missions.result import MissionResult
from controller.modes.phases import Phase
from controller.mpc import MpcController

REPEATS = 3
"""Replays per flight; each step's time is the least of them."""

STEP_P95_TARGET = 0.5e-3
"""s: the closed-loop step's 95th percentile the MPC must stay under, on every mission and mode."""
STEP_MAX_TARGET = 2e-3
"""s: its largest step."""

MODES = ("glide", "level", "hover")


def mode_name(key: object) -> str:
    """The mode of a phase key (a sawtooth's :class:`Phase`, a plan's ``(leg, Phase)``)."""
    phase = key[1] if isinstance(key, tuple) else key
    return {Phase.LEVEL: "level", Phase.HOVER: "hover"}.get(phase, "glide")


@dataclass
class Flight:
    """One closed loop: the mission's label, the solver, a factory of fresh controllers for it, the
    measurements its controller received, each step's mode and the run."""

    mission: str
    solver: str
    make: Callable[[], MpcController]
    measurements: list[tuple[float, np.ndarray]]
    modes: np.ndarray
    result: MissionResult


def fly(mission: str, solver: str, make: Callable[[], MpcController],
        run: Callable[[MpcController], MissionResult]) -> Flight:
    """Fly ``run(controller)`` once with a controller from ``make``, recording what its ``step`` received."""
    ctrl = make()
    seen: list[tuple[float, np.ndarray]] = []
    step = ctrl.step

    def recording(t: float, y) -> np.ndarray:
        seen.append((t, np.array(y, dtype=float)))
        return step(t, y)

    ctrl.step = recording
    result = run(ctrl)
    modes = np.array([mode_name(key) for key, _ in ctrl.qp_parameters()])
    return Flight(mission, solver, make, seen, modes, result)


def replay(flights: list[Flight], repeats: int = REPEATS) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per solver of one mission's flights: ``(step times, QP times)`` (s, one per step), the least of
    ``repeats`` replays interleaved step by step across the flights."""
    ctrls = {f.solver: [f.make() for _ in range(repeats)] for f in flights}
    steps = {f.solver: np.full((repeats, len(f.measurements)), np.inf) for f in flights}
    for k in range(max(len(f.measurements) for f in flights)):
        for r in range(repeats):
            for f in flights:
                if k < len(f.measurements):
                    t, y = f.measurements[k]
                    start = time.perf_counter()
                    ctrls[f.solver][r].step(t, y)
                    steps[f.solver][r, k] = time.perf_counter() - start
    out = {}
    for f in flights:
        logs = [c.log() for c in ctrls[f.solver]]
        for name in f.result.model.input_names if f.result.model is not None else ():
            if not np.array_equal(logs[0][f"qp_{name}"], f.result.log[f"qp_{name}"]):
                raise RuntimeError(f"the replay of {f.mission} on {f.solver} took other steps than its flight")
        qp = np.min([np.asarray(log["solve_time"]) for log in logs], axis=0)
        out[f.solver] = (steps[f.solver].min(axis=0), qp)
    return out


def step_table(flights: list[Flight]) -> tuple[str, dict[str, tuple[float, float]]]:
    """The table of step and QP times per mission, mode and solver, and per solver its worst step p95 and
    largest step (s) over every mission and mode."""
    head = (f"{'mission':22s} {'mode':6s} {'solver':6s} {'steps':>6s} {'step median':>12s} {'p95':>7s} "
            f"{'max':>7s} {'QP median':>10s} {'p95':>7s} {'max':>7s} {'iters p95':>9s} {'max':>5s}")
    lines = [head, "-" * len(head)]
    worst: dict[str, tuple[float, float]] = {}
    for mission in dict.fromkeys(f.mission for f in flights):
        group = [f for f in flights if f.mission == mission]
        times = replay(group)
        for mode in MODES:
            for f in group:
                sel = f.modes == mode
                if not sel.any():
                    continue
                step, qp = times[f.solver][0][sel], times[f.solver][1][sel]
                iters = np.asarray(f.result.log["iterations"])[sel]
                p95, mx = float(np.percentile(step, 95)), float(step.max())
                w = worst.get(f.solver, (0.0, 0.0))
                worst[f.solver] = (max(w[0], p95), max(w[1], mx))
                lines.append(f"{mission:22s} {mode:6s} {f.solver.upper():6s} {int(sel.sum()):6d} "
                             f"{np.median(step) * 1e3:12.3f} {p95 * 1e3:7.3f} {mx * 1e3:7.3f} "
                             f"{np.median(qp) * 1e3:10.3f} {np.percentile(qp, 95) * 1e3:7.3f} {qp.max() * 1e3:7.3f} "
                             f"{np.percentile(iters, 95):9.0f} {iters.max():5.0f}")
    return "\n".join(lines), worst


def verdict(worst: dict[str, tuple[float, float]]) -> str:
    """One line per solver: its worst p95 and largest step against the targets."""
    lines = []
    for solver, (p95, mx) in worst.items():
        meets = p95 <= STEP_P95_TARGET and mx <= STEP_MAX_TARGET
        lines.append(f"{solver.upper()}: step p95 at most {p95 * 1e3:.3f} ms, largest {mx * 1e3:.3f} ms: "
                     f"{'meets' if meets else 'MISSES'} the {STEP_P95_TARGET * 1e3:g} / {STEP_MAX_TARGET * 1e3:g} ms "
                     "target")
    return "\n".join(lines)
