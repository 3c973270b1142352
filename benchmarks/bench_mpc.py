"""Benchmark of the MPC's QP: per-step solve time and first-input accuracy, side by side.

One closed-loop mission (one dive/climb cycle, a pitch-moment disturbance burst
during the dive) is recorded once; its sequence of QP parameters (state
estimate, disturbance estimate, target, previous input) is then replayed
identically to every solver:

- this MPC (condensed QP, default settings) on each backend, OSQP and DAQP, at N = 20, 40, 80;
- the same QP solved by Clarabel at tolerance 1e-10 (the accuracy reference);
- python-control's optimal-control MPC (``control.optimal.solve_ocp``) on the
  same problem without move blocking and with soft rows on every stage (its
  reference is Clarabel on that problem); on a subset of steps, being slow;
- do-mpc with IPOPT on that same problem (skipped with a message when do-mpc is not
  installed; it is a benchmark-only dependency: ``pip install do-mpc``).

The last two formulations are in ``benchmarks/mpc_other_tools.py``.

python-control's SLSQP often stops early ("positive directional derivative for
linesearch"), which its accuracy column shows; do-mpc/IPOPT matches Clarabel to ~1e-8,
which also checks that the three formulations are the same problem.

Accuracy: a first input is "within 1e-3" when each of its components is within
1e-3 of that input's range (elevator 2 x 25 deg, piston 2 x 2 mm/s, thrust 10 N) of the
reference. Times are wall times of the per-step update and solve, the least of 3 replays
interleaved step by step (OSQP's and DAQP's in turn), which drops the preemptions of a shared
machine; Clarabel, python-control and do-mpc are timed once. BLAS is pinned to one thread. The
modes table replays the glide, level-flight and hover QPs their own recorded sequences
(:func:`mode_table`). The closed-loop table times the whole MPC step (filter + QP + projection) on
both backends over the survey plan and a 3600 s sawtooth (``benchmarks/mpc_step_times.py``), with
their leg figures side by side. Finally the 3600 s mission at Ts = 0.5 s is timed on each plant and backend.

The "ratio" column is the median time relative to this MPC at N = 40 (first table) or to this
MPC on the unblocked N = 20 problem (second table).

Run: ``python benchmarks/bench_mpc.py`` (``--quick``: fewer steps, no LTV run, no closed-loop table,
no long mission; ``--long-mission``: only the 3600 s mission).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import importlib.util
import time
import warnings

import numpy as np
from mpc_other_tools import do_mpc_first_inputs, python_control_first_inputs
from mpc_step_times import REPEATS, fly, step_table, verdict

from controller.closed_loop import run_mission
from controller.modes.phases import GLIDE_PHASES, Phase
from controller.mpc import MpcController
from controller.mpc.qp import PhaseQP
from controller.settings import Settings, load_settings, replace_settings
from plant import GliderModel, load_params

ACCURACY = 1e-3
REFERENCE_TOL = 1e-10
SOLVERS = ("osqp", "daqp")
"""The MPC's QP backends, by their ``[mpc] solver`` names."""
LABELS = {"osqp": "OSQP", "daqp": "DAQP"}


def burst_disturbance(model: GliderModel, start: float, stop: float, km0: float):
    """Plant parameters with an extra hydrodynamic pitch moment ``km0 * V^2`` between two times."""
    base = model.p0.copy()
    burst = base.copy()
    burst[model.parameter_names.index("hydrodynamics.KM0")] = km0

    def p(t: float) -> np.ndarray:
        return burst if start <= t < stop else base

    return p


def record(model: GliderModel, settings: Settings) -> list[tuple[Phase, np.ndarray]]:
    ctrl = MpcController(model, settings)
    run_mission(ctrl, disturbance=burst_disturbance(model, 60.0, 90.0, 8.0), seed=1)
    return ctrl.qp_parameters()


def clarabel_first_inputs(qps: dict[Phase, PhaseQP], seq) -> tuple[np.ndarray, np.ndarray]:
    """Reference first inputs and Clarabel's solve times (s) over the sequence."""
    out = np.empty((len(seq), next(iter(qps.values())).nu))
    times = np.empty(len(seq))
    for k, (phase, ps) in enumerate(seq):
        qp = qps[phase]
        P, q, A, lo, hi = qp.qp_data(ps)
        start = time.perf_counter()
        v = solve_clarabel(P, q, A, lo, hi)
        times[k] = time.perf_counter() - start
        out[k] = qp.plan_from_decision(v)[0]
    return out, times


def solve_clarabel(P, q, A, lo, hi, tol: float = REFERENCE_TOL) -> np.ndarray:
    """``min 1/2 v'Pv + q'v, lo <= A v <= hi`` by Clarabel (rows with lo == hi as equalities)."""
    import clarabel
    import scipy.sparse as sp

    eq = np.isfinite(lo) & np.isfinite(hi) & (np.abs(hi - lo) < 1e-14)
    up = np.isfinite(hi) & ~eq
    dn = np.isfinite(lo) & ~eq
    Ac = sp.csc_matrix(np.vstack([A[eq], A[up], -A[dn]]))
    b = np.concatenate([hi[eq], hi[up], -lo[dn]])
    cones = []
    if eq.any():
        cones.append(clarabel.ZeroConeT(int(eq.sum())))
    cones.append(clarabel.NonnegativeConeT(int(up.sum() + dn.sum())))
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = tol
    s.tol_ktratio = 1e-8
    s.presolve_enable = False
    sol = clarabel.DefaultSolver(sp.csc_matrix(np.triu(P)), q, Ac, b, cones, s).solve()
    if str(sol.status) not in ("Solved", "SolverStatus.Solved", "AlmostSolved"):
        raise RuntimeError(f"Clarabel: {sol.status}")
    return np.asarray(sol.x)


def replay(copies: dict[str, list[dict]], seq) -> dict[str, tuple[np.ndarray, ...]]:
    """Per solver: first inputs, solve times (s), statuses and iteration counts of the replayed sequence.

    ``copies[solver]`` holds ``REPEATS`` independent sets of the same QPs (by phase key); each step is
    solved in every set, the solvers in turn, and its time is the least over the sets.
    """
    n = len(seq)
    nu = next(iter(next(iter(copies.values()))[0].values())).nu
    first = {s: np.empty((n, nu)) for s in copies}
    times = {s: np.empty((len(sets), n)) for s, sets in copies.items()}
    status = {s: np.empty(n, dtype=int) for s in copies}
    iters = {s: np.empty(n, dtype=int) for s in copies}
    for k, (phase, ps) in enumerate(seq):
        for r in range(REPEATS):
            for solver, sets in copies.items():
                sol = sets[r][phase].solve(ps)
                times[solver][r, k] = sol.solve_time
                if r == 0:
                    first[solver][k], status[solver][k], iters[solver][k] = sol.u0, sol.status, sol.iterations
    return {s: (first[s], times[s].min(axis=0), status[s], iters[s]) for s in copies}


def build_qps(model: GliderModel, settings: Settings) -> dict[Phase, PhaseQP]:
    """The glide phases' QPs (their free inputs: elevator and piston)."""
    ctrl = MpcController(model, settings)
    return {ph: ctrl.phase_qp(ph) for ph in GLIDE_PHASES}


def glide_copies(model: GliderModel, settings: Settings, solvers=SOLVERS) -> dict[str, list[dict]]:
    """``REPEATS`` sets of the glide QPs per solver, for :func:`replay`."""
    return {solver: [build_qps(model, replace_settings(settings, mpc={"solver": solver})) for _ in range(REPEATS)]
            for solver in solvers}


GLIDE_INPUTS = ("delta_cmd", "piston_speed_cmd")
"""The inputs a glide's QP moves (the thrust is held at zero)."""


def within(first: np.ndarray, ref: np.ndarray, model: GliderModel, names=GLIDE_INPUTS) -> np.ndarray:
    """Whether each first input is within ``ACCURACY`` of each input's range of the reference."""
    span = np.array([model.actuator(n).high - model.actuator(n).low for n in names])
    return np.all(np.abs(first - ref) <= ACCURACY * span, axis=1)


def stats(times: np.ndarray) -> tuple[float, float, float]:
    return float(np.median(times)), float(np.percentile(times, 95)), float(np.max(times))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="fewer python-control steps, no LTV run, no closed-loop table, no long mission")
    parser.add_argument("--long-mission", action="store_true", help="only the timing of the 3600 s mission")
    args = parser.parse_args()
    # third-party chatter: SLSQP's early stops (visible in the accuracy column), do-mpc's optional
    # features, casadi's numpy-mode notice
    warnings.filterwarnings("ignore", module="control.optimal")
    warnings.filterwarnings("ignore", module=r"do_mpc(\..*)?")
    warnings.filterwarnings("ignore", category=FutureWarning, module="casadi")
    model = GliderModel(load_params("htauv"))
    if args.long_mission:
        print(long_mission_table(model))
        return 0
    base = load_settings(mission={"cycles": 1})
    print("recording one closed-loop mission (1 cycle, pitch-moment burst 60-90 s) ...", flush=True)
    seq = record(model, base)
    print(f"replaying the same {len(seq)} QP parameter vectors to every solver "
          f"(first input 'within 1e-3' of its range of Clarabel at {REFERENCE_TOL:g})\n")

    rows = []
    for N in (20, 40, 80):
        blocks = max(1, round(base.mpc.blocks * N / 40))
        s = replace_settings(base, mpc={"horizon": N, "blocks": blocks})
        ref, t_ref = clarabel_first_inputs(build_qps(model, s), seq)
        for solver, (first, times, status, _) in replay(glide_copies(model, s), seq).items():
            rows.append((f"this MPC ({LABELS[solver]}) N={N}, {blocks} blocks", *stats(times),
                         within(first, ref, model).mean(), int(np.sum(status != 1))))
        rows.append((f"Clarabel tol {REFERENCE_TOL:g} N={N} (reference)", *stats(t_ref), 1.0, 0))
    print(_table(rows, rows[3][1]))
    print()
    print(mode_table(model, base, seq))

    # python-control: the problem without move blocking, soft rows on every stage (what it can express)
    steps = list(range(0, len(seq), max(1, len(seq) // (8 if args.quick else 30))))
    steps = [k for k in steps if seq[k][0] == Phase.DIVE]
    sub = [seq[k] for k in steps]
    s20 = replace_settings(base, mpc={"horizon": 20, "blocks": 20, "soft_stride": 1})
    ref20, t_ref20 = clarabel_first_inputs(build_qps(model, s20), sub)
    extra = []
    for solver, (first20, times20, status20, _) in replay(glide_copies(model, s20), seq).items():
        extra.append((f"this MPC ({LABELS[solver]}) N=20, no blocking, soft every stage ({len(steps)} dive steps)",
                      *stats(times20[steps]), within(first20[steps], ref20, model).mean(),
                      int(np.sum(status20[steps] != 1))))
    extra.append(("Clarabel tol 1e-10, same problem (reference)", *stats(t_ref20), 1.0, 0))
    first_pc, times_pc = python_control_first_inputs(build_qps(model, s20)[Phase.DIVE], sub)
    extra.append(("python-control solve_ocp (SLSQP), same problem", *stats(times_pc),
                  within(first_pc, ref20, model).mean(), 0))
    if importlib.util.find_spec("do_mpc") is None:
        skipped = "do-mpc with IPOPT: skipped, do-mpc is not installed (pip install do-mpc)"
    else:
        skipped = ""
        first_dm, times_dm = do_mpc_first_inputs(build_qps(model, s20)[Phase.DIVE], sub)
        extra.append(("do-mpc with IPOPT (tol 1e-10), same problem", *stats(times_dm),
                      within(first_dm, ref20, model).mean(), 0))
    print()
    print(_table(extra, extra[0][1]))
    if skipped:
        print(skipped)

    if not args.quick:
        print("\nLTI against LTV on the recorded mission's conditions (closed loop, 1 cycle, same burst and noise):")
        print(f"{'mode':6s} {'pitch RMS deg':>14s} {'dive':>7s} {'climb':>7s} {'depth max m':>12s} "
              f"{'median ms':>10s} {'p95 ms':>8s} {'max ms':>8s} {'wall s':>7s}")
        for mode in ("lti", "ltv"):
            ctrl = MpcController(model, replace_settings(base, mpc={"mode": mode}))
            r = run_mission(ctrl, disturbance=burst_disturbance(model, 60.0, 90.0, 8.0), seed=1)
            sm = r.summary()
            print(f"{mode:6s} {sm['pitch_rms_deg']:14.3f} {sm['pitch_rms_dive_deg']:7.3f} "
                  f"{sm['pitch_rms_climb_deg']:7.3f} {sm['depth_max']:12.2f} {sm['solve_time_median_ms']:10.3f} "
                  f"{sm['solve_time_p95_ms']:8.3f} {sm['solve_time_max_ms']:8.3f} {r.wall_time:7.2f}")
        print()
        print(closed_loop_tables(model))
        print(long_mission_table(model))
    return 0


MODES_PLAN = {"name": "bench", "start": {"depth": 30.0, "rest": True},
              "legs": [{"kind": "inspect", "depth": 30.0, "speed": 1.0, "distance": 300.0},
                       {"kind": "hover", "depth": 30.0, "duration": 120.0}]}
"""The level-flight and hover recording: from rest at 30 m, 300 m at 1 m/s, then a 120 s hover."""


def mode_table(model: GliderModel, settings: Settings, glide_seq) -> str:
    """Solve times of the glide, level and hover modes' QPs (default N = 40) on each backend, side by side:
    each mode's recorded closed-loop parameter sequence replayed to its QP, first inputs against Clarabel
    at 1e-10.

    Glide: the sawtooth recording above. Level and hover: :data:`MODES_PLAN`, with the same kind of
    pitch-moment burst (a tenth of a minute at 150 s).
    """
    from controller.missions.plan import plan_from_dict
    from controller.missions.plan_flight import PlanMission

    plan = plan_from_dict(MODES_PLAN)
    ctrl = MpcController(model, settings, PlanMission(model, plan, settings))
    run_mission(ctrl, disturbance=burst_disturbance(model, 150.0, 156.0, 5.0), seed=1)
    plan_seq = ctrl.qp_parameters()
    plan_ctrls = {}
    for solver in SOLVERS:
        s = replace_settings(settings, mpc={"solver": solver})
        plan_ctrls[solver] = [MpcController(model, s, PlanMission(model, plan, s)) for _ in range(REPEATS)]
    level, hover = (0, Phase.LEVEL), (1, Phase.HOVER)
    rows = []
    for label, copies, seq in (
            ("glide (dive and climb)", glide_copies(model, settings), glide_seq),
            *((name, {sv: [{key: c.phase_qp(key)} for c in cs] for sv, cs in plan_ctrls.items()},
               [e for e in plan_seq if e[0] == key]) for name, key in (("level flight (inspect)", level),
                                                                       ("hover", hover)))):
        qps = copies["osqp"][0]
        ref, _ = clarabel_first_inputs(qps, seq)
        names = next(iter(qps.values())).dm.inputs
        for solver, (first, times, status, iters) in replay(copies, seq).items():
            med, p95, mx = stats(times)
            rows.append(f"{label:24s} {LABELS[solver]:6s} {', '.join(names):44s} {len(seq):6d} {med * 1e3:10.3f} "
                        f"{p95 * 1e3:9.3f} {mx * 1e3:9.3f} {np.median(iters):6.0f} "
                        f"{100 * within(first, ref, model, names).mean():11.1f}% {int(np.sum(status != 1)):6d}")
    head = (f"{'mode (N = 40)':24s} {'solver':6s} {'free inputs':44s} {'steps':>6s} {'median ms':>10s} "
            f"{'p95 ms':>9s} {'max ms':>9s} {'iters':>6s} {'within 1e-3':>12s} {'fails':>6s}")
    return "\n".join(["modes of the MPC, each its recorded sequence replayed to its QP:", head, "-" * len(head), *rows])


SURVEY_PLAN = "examples/missions/survey.toml"
"""The survey plan (``htauv mission`` flies it)."""

LONG_MISSION_TARGET_S = 3.0
"""s of CPU: the target for the 3600 s mission on the fast plant, one core."""

FAST_PLANT_STEP = 0.005
"""s: the RK4 step of the fast (campaign) plant, compiled; as accurate as CVODES at its default tolerance."""

LONG_FIGURES = ("pitch_rms_deg", "pitch_rms_dive_deg", "pitch_rms_climb_deg", "glide_angle_dive_deg",
                "glide_angle_climb_deg", "depth_max", "slack_depth_max", "solver_failures", "iterations_median")
"""The 3600 s mission's figures compared between the backends."""


def long_settings(solver: str) -> Settings:
    """The 3600 s sawtooth: as many cycles as fit, the mission ended by the time."""
    return load_settings(mission={"cycles": 100, "max_duration": 3600.0}, mpc={"solver": solver})


def fast_plant(model: GliderModel):
    from plant.simulate import CasadiPlant

    return CasadiPlant(model, method="rk4", rk4_step=FAST_PLANT_STEP, compiled=True)


def closed_loop_tables(model: GliderModel) -> str:
    """The whole MPC step (filter + QP + projection) on each backend over the survey plan and the 3600 s
    sawtooth (on the fast plant), per mode, with the survey's leg figures and the long mission's figures
    side by side (``benchmarks/mpc_step_times.py``)."""
    from controller.kinds import make_controller
    from controller.missions.plan import load_plan
    from controller.reports.legs import leg_summaries, leg_table

    plan = load_plan(SURVEY_PLAN)
    flights = []
    for solver in SOLVERS:
        s = load_settings(mpc={"solver": solver})
        flights.append(fly("survey plan", solver, lambda s=s: make_controller("mpc", model, s, plan),
                           lambda c: run_mission(c, seed=0)))
    for solver in SOLVERS:
        s = long_settings(solver)
        flights.append(fly("3600 s sawtooth", solver, lambda s=s: MpcController(model, s),
                           lambda c: run_mission(c, plant=fast_plant(model), t_end=3600.0)))
    table, worst = step_table(flights)
    legs = [leg_summaries(f.result, plan) for f in flights[:2]]
    for f, rows in zip(flights, legs):
        for row in rows:
            row["controller"] = f"MPC ({LABELS[f.solver]})"
    survey = leg_table([row for pair in zip(*legs) for row in pair])
    summaries = [f.result.summary() for f in flights[2:]]
    head = f"{'quantity':24s} " + " ".join(f"{LABELS[f.solver]:>12s}" for f in flights[2:])
    figures = [head, "-" * len(head)] + [f"{k:24s} " + " ".join(f"{float(sm[k]):12.5g}" for sm in summaries)
                                         for k in LONG_FIGURES]
    done = ", ".join(f"{f.mission} on {LABELS[f.solver]}: {f.result.status}" for f in flights)
    title = f"closed-loop MPC step (filter + QP + projection), ms, the least of {REPEATS} replays interleaved:"
    return "\n".join([title, table, verdict(worst), "",
                      f"runs: {done}", "", "the survey plan's legs on each backend:", survey, "",
                      "the 3600 s sawtooth (fast plant) on each backend:", *figures, ""])


def long_mission_table(model, repeats: int = 3) -> str:
    """A 3600 s mission (7200 steps, N = 40) on the default CVODES plant and on the fast plant (RK4 of
    5 ms, compiled), on each backend: median wall and CPU time of ``repeats`` runs side by side."""
    plants = {"CVODES (default, tolerance 1e-8)": lambda: None,
              f"RK4 {FAST_PLANT_STEP * 1e3:g} ms, compiled (campaigns)": lambda: fast_plant(model)}
    fast_plant(model).reset(np.zeros(model.nx), 0.5)
    rows, base, fast_cpu = [], None, {}
    for label, make in plants.items():
        for solver in SOLVERS:
            walls, cpus = [], []
            for _ in range(repeats):
                ctrl = MpcController(model, long_settings(solver))
                cpu = time.process_time()
                r = run_mission(ctrl, plant=make(), t_end=3600.0)
                cpus.append(time.process_time() - cpu)
                walls.append(r.wall_time)
            wall = float(np.median(walls))
            base = base or wall
            fast_cpu[solver] = float(np.median(cpus))
            rows.append(f"{label:44s} {LABELS[solver]:6s} {wall:8.2f} {fast_cpu[solver]:8.2f} {wall / base:7.2f} "
                        f"{r.summary()['pitch_rms_deg']:10.4f} {ctrl.failures:6d}")
    head = (f"{'plant':44s} {'solver':6s} {'wall s':>8s} {'cpu s':>8s} {'ratio':>7s} {'pitch RMS':>10s} "
            f"{'fails':>6s}")
    verdicts = [f"fast plant on {LABELS[sv]}: {cpu:.2f} s of CPU, "
                f"{'meets' if cpu <= LONG_MISSION_TARGET_S else 'MISSES'} the {LONG_MISSION_TARGET_S:g} s target"
                for sv, cpu in fast_cpu.items()]
    return ("\n3600 s mission at Ts = 0.5 s (7200 steps, N = 40), median of "
            f"{repeats} runs:\n" + "\n".join([head, "-" * len(head), *rows, *verdicts]))


def _table(rows, base_median) -> str:
    head = (f"{'solver':64s} {'median ms':>10s} {'p95 ms':>9s} {'max ms':>9s} {'ratio':>7s} "
            f"{'within 1e-3':>12s} {'fails':>6s}")
    lines = [head, "-" * len(head)]
    for name, med, p95, mx, acc, fails in rows:
        ratio = med / base_median  # median relative to the reference row of the table (OSQP N = 40, or N = 20)
        lines.append(f"{name:64s} {med * 1e3:10.3f} {p95 * 1e3:9.3f} {mx * 1e3:9.3f} {ratio:7.2f} "
                     f"{100 * acc:11.1f}% {fails:6d}")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
