"""The computational delay's effect on the closed loop: the survey plan and the 3600 s sawtooth flown by the MPC
designed without the delay (``[mpc] computational_delay = "none"``) in the loop that applies each command at
once and in the loop that applies it one sample late (what a fixed-step Jacobi master at communication step =
sample time does), and by the MPC designed with it (``"one_step"``) in the delaying loop.

Run: ``python benchmarks/delay_modes.py [--no-noise]`` (about 1.5 minutes). Prints, per mission, each run's
pitch RMS error, its largest pitch difference from the zero-delay loop and from the other delayed run (phase
by phase, aligned at each phase's start), the largest shift of its phase switches from the zero-delay loop's,
and its solver failures.
"""

from __future__ import annotations

import argparse
import itertools
import math

import numpy as np

from controller.closed_loop import MissionResult, run_mission
from controller.kinds import make_controller
from controller.missions.plan import load_plan
from controller.settings import load_settings
from plant import GliderModel, load_params

SURVEY_PLAN = "examples/missions/survey.toml"
LONG_MISSION = {"cycles": 100, "max_duration": 3600.0}
"""The 3600 s sawtooth: as many cycles as fit, the mission ended by the time (as ``bench_mpc.py``)."""
RUNS = (("none", 0, "MPC 'none', loop without delay"), ("none", 1, "MPC 'none', loop delaying one sample"),
        ("one_step", 1, "MPC 'one_step', loop delaying one sample"))
"""``(mpc.computational_delay, the loop's command_delay, label)`` of each run."""


def _phases(result: MissionResult) -> np.ndarray:
    """Each sample's phase (and leg, in a plan) as one number."""
    return result.log["phase"] + 100.0 * result.log.get("leg", 0.0)


def _segments(result: MissionResult) -> list[tuple[int, int]]:
    """``(first, end)`` sample of each phase the run flew, in order."""
    edges = np.flatnonzero(np.diff(_phases(result)) != 0) + 1
    bounds = [0, *edges.tolist(), result.t.size]
    return list(itertools.pairwise(bounds))


def pitch_difference(a: MissionResult, b: MissionResult) -> float:
    """The largest |theta_a - theta_b| (deg), phase by phase with the runs' k-th phases aligned at their starts
    (one run's turns drift from the other's by seconds over a long mission: a sample-by-sample difference
    would then compare a dive with a climb)."""
    worst = 0.0
    for (sa, ea), (sb, eb) in zip(_segments(a), _segments(b)):
        n = min(ea - sa, eb - sb)
        worst = max(worst, float(np.abs(a["theta"][sa:sa + n] - b["theta"][sb:sb + n]).max()))
    return math.degrees(worst)


def switch_shift(a: MissionResult, b: MissionResult) -> float:
    """The largest difference (s) between the k-th phase switches of two runs (over the switches both have)."""
    times = [r.t[1:][np.diff(_phases(r)) != 0] for r in (a, b)]
    n = min(times[0].size, times[1].size)
    return float(np.abs(times[0][:n] - times[1][:n]).max()) if n else 0.0


def fly(model: GliderModel, mission: str, noise: bool) -> list[MissionResult]:
    """The three runs of one mission (same noise seed)."""
    plan = load_plan(SURVEY_PLAN) if mission == "survey" else None
    results = []
    for delay, loop, _ in RUNS:
        settings = load_settings(mission={} if plan is not None else LONG_MISSION,
                                 mpc={"computational_delay": delay})
        ctrl = make_controller("mpc", model, settings, plan)
        results.append(run_mission(ctrl, noise=noise, seed=0, command_delay=loop))
    return results


def table(mission: str, results: list[MissionResult]) -> str:
    head = (f"| {mission} | pitch RMS [deg] | worst pitch difference from the zero-delay loop [deg] | "
            "from the other delayed run [deg] | largest shift of a phase switch [s] | solver failures |")
    lines = [head, "|---|---|---|---|---|---|"]
    for k, (result, (_, _, label)) in enumerate(zip(results, RUNS)):
        cells = ["-", "-"]
        if k:
            others = (results[0], results[3 - k])
            cells = [f"{pitch_difference(result, other):.3f}" for other in others]
        fails = int(np.count_nonzero(result.log["fallback"]))
        lines.append(f"| {label} | {result.summary()['pitch_rms_deg']:.3f} | {' | '.join(cells)} | "
                     f"{switch_shift(result, results[0]):g} | {fails} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-noise", action="store_true", help="fly without measurement noise")
    args = parser.parse_args()
    model = GliderModel(load_params("htauv"))
    for mission in ("survey", "3600 s sawtooth"):
        print(table(mission, fly(model, mission, not args.no_noise)), end="\n\n")


if __name__ == "__main__":
    main()
