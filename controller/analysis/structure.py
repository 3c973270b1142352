"""Controllability and observability of a linear model of the vehicle.

:func:`controllability` / :func:`observability` -- rank and conditioning of the Kalman
matrices, the eigenvalues (PBH test) that an input set cannot reach or an output set cannot see,
and the named modes (:func:`~controller.analysis.modes`) lost that way; :func:`moves_vehicle` --
whether an input has any authority over the vehicle.

Which modes are lost
--------------------
The reachable subspace ``R`` (the range of the Kalman matrix) is invariant under ``A``, so its
orthogonal complement is invariant under ``A^T``, and the eigenvalues of ``A^T`` there are exactly
the eigenvalues the inputs cannot move, with their multiplicities (Kalman decomposition). Where one
such eigenvalue belongs to one mode, that mode is lost. Where several modes share it (the zero
eigenvalue of the path states, the integrating actuators and, at rest, the drifts) and only some of
them are lost, a mode is lost if its leading state alone (a unit vector) lies outside ``R``; if more
modes than the lost count are so, the sets of that many of them that, driven directly at their
leading states, make the eigenvalue reachable tell which are lost for certain (those in every set)
and which only in combination (:attr:`RankTest.lost_either`: one input reaches either the
along-track position or the depth, not both). Subspace membership does not depend on the units of
the states. Observability is the same on the dual system (a state alone seen by the outputs). The
energy accumulators are left out first (:func:`~controller.analysis.vehicle_dynamics`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import control
import numpy as np

from plant.linearize import LinearModel

from ._common import DEFAULT_MEASURED, DOMINANT_SHARE, _names_index, vehicle_dynamics
from .eigenmodes import Mode, modes

PBH_TOL = 1e-9
"""Relative singular-value threshold of the PBH rank test."""

EIG_CLUSTER_TOL = 1e-7
"""Eigenvalues closer than this (relative to 1 + |lambda|) are treated as one in the PBH test."""

REACH_TOL = 1e-8
"""Distance of a unit state vector from the reachable subspace below which that state alone is reachable."""

MAX_MODE_SETS = 256
"""Most sets of modes sharing an eigenvalue tried when telling which of them are lost."""

MODE_MATCH_TOL = 1e-6
"""Unreachable eigenvalues within this (relative to 1 + |lambda|) of a mode's eigenvalue are that mode's
(looser than :data:`EIG_CLUSTER_TOL`: a repeated eigenvalue of a Jordan chain spreads by ~sqrt(eps))."""


# --------------------------------------------------------------- controllability
@dataclass(frozen=True)
class RankTest:
    """Kalman rank test and PBH test of one input set (controllability) or output set (observability).

    Attributes
    ----------
    signals : tuple of str
        Inputs (controllability) or outputs (observability) tested.
    rank, n : int
        Rank of the controllability/observability matrix and number of states.
    condition : float
        ``sigma_max / sigma_rank`` of that matrix (SI units): conditioning of the part it reaches.
    sigma_min : float
        Its smallest singular value (zero when rank-deficient).
    missing : list of dict
        One entry per eigenvalue that fails the PBH test: ``eigenvalue`` (complex), ``count``
        (missing directions) and ``states`` (dominant states of the missing direction).
    lost : tuple of Mode
        The named modes the inputs cannot move (controllability) or the outputs cannot see
        (observability), in the order of :func:`~controller.analysis.modes`; a conjugate pair is one mode.
    lost_either : tuple of (int, tuple of Mode)
        ``(count, options)``: modes sharing an eigenvalue of which only combinations are reachable
        (seen), so that ``count`` of them are lost without any one being lost for certain, e.g. the
        along-track position and the depth from one input in a glide (one input cannot set both).
    """

    kind: str
    signals: tuple[str, ...]
    rank: int
    n: int
    condition: float
    sigma_min: float
    missing: list[dict] = field(default_factory=list)
    lost: tuple[Mode, ...] = ()
    lost_either: tuple[tuple[int, tuple[Mode, ...]], ...] = ()

    @property
    def full(self) -> bool:
        return self.rank == self.n

    @property
    def lost_names(self) -> tuple[str, ...]:
        """Names of the :attr:`lost` modes."""
        return tuple(m.name for m in self.lost)

    def lost_text(self) -> str:
        """The lost modes in words: ``"thruster lag, piston integrator and 1 of (along-track position, depth
        offset)"``, or ``"none"``."""
        parts = list(self.lost_names) + [f"{count} of ({', '.join(m.name for m in options)})"
                                         for count, options in self.lost_either]
        if not parts:
            return "none"
        return parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]

    def to_dict(self) -> dict:
        return {"kind": self.kind, "signals": list(self.signals), "rank": self.rank, "n": self.n,
                "full_rank": self.full, "condition": self.condition, "sigma_min": self.sigma_min,
                "missing_modes": [{"eigenvalue_real": m["eigenvalue"].real, "eigenvalue_imag": m["eigenvalue"].imag,
                                   "count": m["count"], "states": list(m["states"])} for m in self.missing],
                "lost_modes": [_mode_ref(m) for m in self.lost],
                "lost_either": [{"count": count, "options": [_mode_ref(m) for m in options]}
                                for count, options in self.lost_either]}


def _mode_ref(m: Mode) -> dict:
    return {"name": m.name, "eigenvalue_real": m.eigenvalue.real, "eigenvalue_imag": m.eigenvalue.imag}


def _distinct(eigs: np.ndarray) -> list[complex]:
    out: list[complex] = []
    for lam in eigs:
        if lam.imag < -1e-12:
            continue
        if all(abs(lam - o) > EIG_CLUSTER_TOL * (1 + abs(o)) for o in out):
            out.append(complex(lam))
    return out


def _near(a: complex, b: complex, tol: float) -> bool:
    return abs(a - b) <= tol * (1.0 + abs(b))


def _reachable_basis(A: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Orthonormal basis (columns) of the subspace ``(A, M)`` reaches: the range of the Kalman matrix."""
    K = control.ctrb(A, M)
    rank = int(np.linalg.matrix_rank(K))
    return np.linalg.svd(K)[0][:, :rank]


def _unreachable_eigenvalues(A: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Eigenvalues of ``A`` that ``(A, M)`` cannot reach, with multiplicity: those of ``A.T`` on the orthogonal
    complement of the reachable subspace."""
    Q = _reachable_basis(A, M)
    if Q.shape[1] >= A.shape[0]:
        return np.zeros(0, dtype=complex)
    U = np.linalg.svd(Q, full_matrices=True)[0][:, Q.shape[1]:]
    return np.linalg.eigvals(U.T @ A.T @ U).astype(complex)


def _upper(lam: complex) -> complex:
    """``lam`` with a non-negative imaginary part, real when the imaginary part is round-off."""
    imag = abs(lam.imag)
    return complex(lam.real, 0.0 if imag <= MODE_MATCH_TOL * (1.0 + abs(lam)) else imag)


def _count_at(eigs: np.ndarray, lam: complex) -> int:
    """How many of ``eigs`` are ``lam`` (a conjugate pair counted once)."""
    count = int(sum(_near(_upper(complex(mu)), lam, MODE_MATCH_TOL) for mu in eigs))
    return count // 2 if lam.imag > 0.0 else count


def _lost_modes(A: np.ndarray, M: np.ndarray, all_modes: Sequence[Mode], state_names: Sequence[str]
                ) -> tuple[tuple[Mode, ...], tuple[tuple[int, tuple[Mode, ...]], ...]]:
    """The modes of ``all_modes`` that ``(A, M)`` cannot reach (see the module docstring): ``(lost, either)``,
    ``either`` holding ``(count, options)`` where only a combination of the options is reachable.

    For observability pass the dual ``(A.T, C.T)``.
    """
    n = A.shape[0]
    names = list(state_names)
    Q = _reachable_basis(A, M)
    unreachable = _unreachable_eigenvalues(A, M)

    def unit(m: Mode) -> np.ndarray:
        e = np.zeros(n)
        e[names.index(m.dominant[0])] = 1.0
        return e

    def reached(m: Mode) -> bool:  # the mode's leading state alone is reachable
        e = unit(m)
        return bool(np.linalg.norm(e - Q @ (Q.T @ e)) < REACH_TOL)

    lost: list[Mode] = []
    either: list[tuple[int, tuple[Mode, ...]]] = []
    handled: list[complex] = []
    for mu in unreachable:
        lam = _upper(complex(mu))
        if any(_near(lam, h, MODE_MATCH_TOL) for h in handled):
            continue
        handled.append(lam)
        count = _count_at(unreachable, lam)
        candidates = [m for m in all_modes if _near(m.eigenvalue, lam, MODE_MATCH_TOL)]
        if len(candidates) <= count:
            lost += candidates
            continue
        # Modes sharing the eigenvalue: those whose leading state alone is out of reach; if more than
        # `count`, the sets of `count` of them that, driven directly at that state, leave nothing of the
        # eigenvalue unreachable: modes in every such set are lost, the others only in combination.
        out = [m for m in candidates if not reached(m)]
        if len(out) <= count:
            lost += out
            if len(out) < count:
                rest = tuple(m for m in candidates if m not in out)
                either.append((count - len(out), rest))
            continue
        if math.comb(len(out), count) > MAX_MODE_SETS:
            either.append((count, tuple(out)))
            continue
        sets = [set(map(id, group)) for group in itertools.combinations(out, count)
                if _count_at(_unreachable_eigenvalues(A, np.column_stack([M, *map(unit, group)])), lam) == 0]
        if not sets:
            either.append((count, tuple(out)))
            continue
        certain = set.intersection(*sets)
        options = set.union(*sets) - certain
        lost += [m for m in out if id(m) in certain]
        if options:
            either.append((count - len(certain), tuple(m for m in out if id(m) in options)))
    order = {id(m): i for i, m in enumerate(all_modes)}
    return tuple(sorted(lost, key=lambda m: order[id(m)])), tuple(either)


def _rank_test(kind: str, K: np.ndarray, A: np.ndarray, M: np.ndarray, state_names: Sequence[str],
               signals: Sequence[str], all_modes: Sequence[Mode] = ()) -> RankTest:
    """Rank and conditioning of the Kalman matrix ``K``, PBH test on ``[A - lambda I, M]``, and the
    modes of ``all_modes`` lost.

    For controllability ``A``, ``M = B``; for observability the dual ``A.T``, ``M = C.T``.
    """
    n = A.shape[0]
    sv = np.linalg.svd(K, compute_uv=False)
    rank = int(np.linalg.matrix_rank(K))
    cond = float(sv[0] / sv[rank - 1]) if rank > 0 else math.inf
    missing = []
    for lam in _distinct(np.linalg.eigvals(A)):
        pbh = np.hstack([A - lam * np.eye(n), M])
        u, s, _ = np.linalg.svd(pbh)
        scale = max(s[0], 1.0)
        count = int(np.sum(s < PBH_TOL * scale)) + max(n - s.size, 0)
        if count:
            w = np.abs(u[:, n - count:]).sum(axis=1)
            w = w / w.sum()
            states = tuple(state_names[k] for k in np.argsort(-w) if w[k] >= DOMINANT_SHARE)
            missing.append({"eigenvalue": lam, "count": count, "states": states})
    lost, either = _lost_modes(A, M, all_modes, state_names) if rank < n else ((), ())
    return RankTest(kind, tuple(signals), rank, n, cond, float(sv[-1]), missing, lost, either)


def controllability(lin: LinearModel, inputs: Sequence[str] | None = None) -> RankTest:
    """Controllability of the full state from an input set (default: all inputs).

    Parameters
    ----------
    lin : LinearModel
    inputs : sequence of str, optional
        Input names, e.g. ``["delta_cmd"]``.

    Returns
    -------
    RankTest
        Over the states of :func:`vehicle_dynamics`; ``missing`` lists the eigenvalues (PBH) the inputs
        cannot move, ``lost`` the named modes (e.g. the piston integrator, from the elevator alone).
    """
    lin = vehicle_dynamics(lin)
    names = tuple(lin.input_names if inputs is None else inputs)
    idx = _names_index(lin.input_names, names, "input")
    B = lin.B[:, idx]
    return _rank_test("controllability", control.ctrb(lin.A, B), lin.A, B, lin.state_names, names, modes(lin))


def observability(lin: LinearModel, outputs: Sequence[str] = DEFAULT_MEASURED) -> RankTest:
    """Observability of the full state from a measured-output set (default pitch, pitch rate, depth, speed).

    Parameters
    ----------
    lin : LinearModel
    outputs : sequence of str
        Output names, e.g. ``("theta", "q", "z", "V")``.

    Returns
    -------
    RankTest
        Over the states of :func:`vehicle_dynamics`; ``missing`` lists the eigenvalues (PBH) the outputs
        cannot see, ``lost`` the named modes.
    """
    lin = vehicle_dynamics(lin)
    names = tuple(outputs)
    idx = _names_index(lin.output_names, names, "output")
    C = lin.C[idx]
    return _rank_test("observability", control.obsv(lin.A, C), lin.A.T, C.T, lin.state_names, names, modes(lin))


def moves_vehicle(lin: LinearModel, input: str) -> bool:
    """Whether an input moves any state beyond the actuator states it drives directly.

    False for an input with no authority over the vehicle at the operating point, e.g. the elevator at
    rest (V = 0: no flow over it), which reaches only its own servo.
    """
    lin = vehicle_dynamics(lin)
    (i,) = _names_index(lin.input_names, [input], "input")
    b = lin.B[:, [i]]
    driven = np.flatnonzero(b[:, 0])
    K = control.ctrb(lin.A, b)
    rank = int(np.linalg.matrix_rank(K))
    if rank == 0:
        return False
    reach = np.linalg.svd(K)[0][:, :rank]
    others = [k for k in range(lin.A.shape[0]) if k not in driven]
    return bool(np.any(np.abs(reach[others]) > PBH_TOL))
