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
along-track position or the depth, not both). Observability is the same on the dual system (a state
alone seen by the outputs). The energy accumulators are left out first
(:func:`~controller.analysis.vehicle_dynamics`).

Scaling
-------
Ranks, subspaces and the PBH test are computed on the scaled pair of :func:`scaled_pair` (states
balanced, inputs to unit columns, time by the norm of ``A``), where every Kalman block has norm 1 at
most, and decided by the tolerances of :mod:`~controller.analysis.tolerances`. Subspace membership
does not depend on the units of the states; rank decisions on a Kalman matrix in SI units would (its
blocks ``A^k B`` span many orders of magnitude).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg

from plant.linearize import LinearModel

from ._common import DEFAULT_MEASURED, DOMINANT_SHARE, _names_index, vehicle_dynamics
from .eigenmodes import Mode, modes
from .tolerances import (
    EIG_CLUSTER_TOL,
    PBH_TOL,
    RANK_RTOL,
    REACH_TOL,
    clean_eigenvalue,
    structural_zeros,
)

MAX_MODE_SETS = 256
"""Most sets of modes sharing an eigenvalue tried when telling which of them are lost."""


# --------------------------------------------------------------- controllability
@dataclass(frozen=True)
class RankTest:
    """Kalman rank test and PBH test of one input set (controllability) or output set (observability).

    Attributes
    ----------
    signals : tuple of str
        Inputs (controllability) or outputs (observability) tested.
    rank, n : int
        Rank of the controllability/observability matrix of the scaled pair (:func:`scaled_pair`: its
        singular values above :data:`~controller.analysis.tolerances.RANK_RTOL` of the largest) and number
        of states.
    condition : float
        ``sigma_max / sigma_rank`` of that scaled matrix (dimensionless): conditioning of the part it reaches.
    sigma_min : float
        Its smallest singular value relative to the largest (zero to round-off when rank-deficient).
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


BALANCE_PASSES = 3
"""Rounds of balancing and of scaling the states that balancing leaves alone (:func:`scaled_pair`)."""


def _power_of_two(x: float) -> float:
    return float(2.0 ** np.round(np.log2(x)))


def scaled_pair(A: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """The pair ``(A, M)`` in dimensionless coordinates, for ranks and subspaces.

    Entries zero to :data:`~controller.analysis.tolerances.STRUCTURAL_ZERO_RTOL` are set to 0. The states
    are balanced (``scipy.linalg.matrix_balance``: each off-diagonal row and column of comparable norm);
    balancing leaves alone a state whose off-diagonal row or column is zero (a path state, an integrator,
    a servo that only drives), so such a state is scaled to bring its other side to the median norm of
    the balanced ones, and a state without either by its row of ``M``. Time is scaled by the 2-norm
    ``alpha`` of the result, and each column of ``M`` to unit norm: ``A_s = D^-1 A D / alpha``,
    ``M_s = D^-1 M N``. Every scale is a power of 2 (exact), and none depends on the units of a state
    or an input but through those powers of 2. Ranks, PBH rank drops and reachable subspaces
    (``x = D x_s``) are those of ``(A, M)``; eigenvalues are ``alpha`` times those of ``A_s``.

    Returns
    -------
    A_s : numpy.ndarray, shape (n, n)
    M_s : numpy.ndarray, shape (n, m)
    alpha : float
        The time scale (1/s); 1 for a zero ``A``.
    d : numpy.ndarray, shape (n,)
        The state scales: ``D = diag(d)``.
    """
    A = np.where(structural_zeros(A), 0.0, A)
    M = np.where(structural_zeros(M), 0.0, M)
    n = A.shape[0]
    off = A != 0.0
    np.fill_diagonal(off, False)
    no_row, no_col = ~off.any(axis=1), ~off.any(axis=0)
    both = ~no_row & ~no_col
    d = np.ones(n)
    for _ in range(BALANCE_PASSES):
        S = A * d[None, :] / d[:, None]
        if np.any(off):
            d = d * scipy.linalg.matrix_balance(S, permute=False, separate=True)[1][0]
            S = A * d[None, :] / d[:, None]
        S_off = np.abs(np.where(off, S, 0.0))
        rows, cols = S_off.sum(axis=1), S_off.sum(axis=0)
        ref = float(np.median(np.concatenate([rows[both], cols[both]]))) if both.any() else 1.0
        for k in np.flatnonzero(no_col & ~no_row):
            d[k] *= _power_of_two(rows[k] / ref)
        for k in np.flatnonzero(no_row & ~no_col):
            d[k] *= _power_of_two(ref / cols[k])
    for k in np.flatnonzero(no_row & no_col):
        m = float(np.abs(M[k]).sum())
        d[k] = _power_of_two(m) if m > 0.0 else 1.0
    S = A * d[None, :] / d[:, None]
    alpha = float(np.linalg.norm(S, 2)) if np.any(S) else 1.0
    Ms = M / d[:, None]
    norms = np.linalg.norm(Ms, axis=0)
    return S / alpha, Ms / np.where(norms > 0.0, norms, 1.0), alpha, d


def _kalman_rank(kalman: np.ndarray) -> tuple[int, np.ndarray]:
    """Rank (singular values above :data:`RANK_RTOL` of the largest) and singular values of a scaled
    Kalman matrix."""
    sv = np.linalg.svd(kalman, compute_uv=False)
    rank = int(np.sum(sv > RANK_RTOL * sv[0])) if sv.size and sv[0] > 0.0 else 0
    return rank, sv


def reachable_basis(As: np.ndarray, Ms: np.ndarray) -> np.ndarray:
    """Orthonormal basis (columns, scaled coordinates) of the subspace the scaled pair ``(As, Ms)`` of
    :func:`scaled_pair` reaches: the range of its Kalman matrix."""
    kalman = control.ctrb(As, Ms)
    rank, _ = _kalman_rank(kalman)
    return np.linalg.svd(kalman)[0][:, :rank]


def _distinct(eigs: Sequence[complex] | np.ndarray) -> list[complex]:
    """Scaled eigenvalues (the scaled matrix has norm 1) once each, conjugate pairs by their upper member:
    those within :data:`EIG_CLUSTER_TOL` of one another are one."""
    out: list[complex] = []
    for lam in eigs:
        upper = complex(complex(lam).real, abs(complex(lam).imag))
        if all(abs(upper - o) > EIG_CLUSTER_TOL for o in out):
            out.append(upper)
    return out


def _unreachable_eigenvalues(As: np.ndarray, Ms: np.ndarray) -> np.ndarray:
    """Eigenvalues of ``As`` that ``(As, Ms)`` cannot reach, with multiplicity: those of ``As.T`` on the
    orthogonal complement of the reachable subspace."""
    Q = reachable_basis(As, Ms)
    if Q.shape[1] >= As.shape[0]:
        return np.zeros(0, dtype=complex)
    U = np.linalg.svd(Q, full_matrices=True)[0][:, Q.shape[1]:]
    return np.linalg.eigvals(U.T @ As.T @ U).astype(complex)


def _counts(unreachable: np.ndarray, values: Sequence[complex]) -> list[int]:
    """How many of the ``unreachable`` eigenvalues are each of ``values`` (distinct, upper members; a
    conjugate pair counted once): each goes to the value (or conjugate) nearest to it. A repeated eigenvalue
    of a Jordan chain (the along-track position and the surge drift at rest) comes out of the unreachable
    block split by ~sqrt(eps) or more, so no fixed distance would tell its members."""
    counts = [0] * len(values)
    if not values:
        return counts
    targets = np.array([*values, *np.conj(values)])
    for mu in unreachable:
        counts[int(np.argmin(np.abs(targets - mu))) % len(values)] += 1
    return [c // 2 if v.imag > 0.0 else c for c, v in zip(counts, values)]


def _lost_modes(As: np.ndarray, Ms: np.ndarray, values: Sequence[complex], groups: Sequence[Sequence[Mode]],
                all_modes: Sequence[Mode], state_names: Sequence[str]
                ) -> tuple[tuple[Mode, ...], tuple[tuple[int, tuple[Mode, ...]], ...]]:
    """The modes of ``all_modes`` that the scaled pair ``(As, Ms)`` cannot reach (see the module docstring):
    ``(lost, either)``, ``either`` holding ``(count, options)`` where only a combination of the options is
    reachable. ``values`` are the distinct scaled eigenvalues of the modes, ``groups`` the modes of each.

    For observability pass the scaled dual ``(A.T, C.T)``.
    """
    n = As.shape[0]
    names = list(state_names)
    Q = reachable_basis(As, Ms)

    def unit(m: Mode) -> np.ndarray:
        e = np.zeros(n)
        e[names.index(m.dominant[0])] = 1.0
        return e

    def reached(m: Mode) -> bool:  # the mode's leading state alone is reachable
        e = unit(m)
        return bool(np.linalg.norm(e - Q @ (Q.T @ e)) < REACH_TOL)

    lost: list[Mode] = []
    either: list[tuple[int, tuple[Mode, ...]]] = []
    for k, count in enumerate(_counts(_unreachable_eigenvalues(As, Ms), values)):
        candidates = list(groups[k])
        if count == 0:
            continue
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
                if _counts(_unreachable_eigenvalues(As, np.column_stack([Ms, *map(unit, group)])), values)[k] == 0]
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


def _rank_test(kind: str, A: np.ndarray, M: np.ndarray, state_names: Sequence[str],
               signals: Sequence[str], all_modes: Sequence[Mode] = ()) -> RankTest:
    """Rank and conditioning of the Kalman matrix of ``(A, M)``, PBH test on ``[A - lambda I, M]``, and the
    modes of ``all_modes`` lost, all on the scaled pair (:func:`scaled_pair`).

    The PBH test runs at the modes' eigenvalues (exact zeros for the structural ones), or at those of ``A``
    when no modes are given. For controllability ``A``, ``M = B``; for observability the dual ``A.T``,
    ``M = C.T``.
    """
    n = A.shape[0]
    As, Ms, alpha, _ = scaled_pair(A, M)
    rank, sv = _kalman_rank(control.ctrb(As, Ms))
    cond = float(sv[0] / sv[rank - 1]) if rank > 0 else math.inf
    values = _distinct([m.eigenvalue / alpha for m in all_modes] if all_modes else np.linalg.eigvals(As))
    missing = []
    for mu in values:
        u, s, _ = np.linalg.svd(np.hstack([As - mu * np.eye(n), Ms]))
        count = int(np.sum(s < PBH_TOL * s[0])) + max(n - s.size, 0)
        if count:
            w = np.abs(u[:, n - count:]).sum(axis=1)
            w = w / w.sum()
            states = tuple(state_names[k] for k in np.argsort(-w) if w[k] >= DOMINANT_SHARE)
            missing.append({"eigenvalue": clean_eigenvalue(alpha * mu, alpha), "count": count, "states": states})
    lost: tuple[Mode, ...] = ()
    either: tuple[tuple[int, tuple[Mode, ...]], ...] = ()
    if rank < n and all_modes:
        groups = [[m for m in all_modes if abs(complex(m.eigenvalue.real, abs(m.eigenvalue.imag)) / alpha - v)
                   <= EIG_CLUSTER_TOL] for v in values]
        lost, either = _lost_modes(As, Ms, values, groups, all_modes, state_names)
    sigma_min = float(sv[-1] / sv[0]) if sv.size and sv[0] > 0.0 else 0.0
    return RankTest(kind, tuple(signals), rank, n, cond, sigma_min, missing, lost, either)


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
    return _rank_test("controllability", lin.A, B, lin.state_names, names, modes(lin))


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
    return _rank_test("observability", lin.A.T, C.T, lin.state_names, names, modes(lin))


def moves_vehicle(lin: LinearModel, input: str) -> bool:
    """Whether an input moves any state beyond the actuator states it drives directly.

    False for an input with no authority over the vehicle at the operating point, e.g. the elevator at
    rest (V = 0: no flow over it), which reaches only its own servo.
    """
    lin = vehicle_dynamics(lin)
    (i,) = _names_index(lin.input_names, [input], "input")
    b = lin.B[:, [i]]
    driven = np.flatnonzero(~structural_zeros(b[:, 0]))
    reach = reachable_basis(*scaled_pair(lin.A, b)[:2])
    others = [k for k in range(lin.A.shape[0]) if k not in driven]
    return bool(np.any(np.linalg.norm(reach[others], axis=1) > REACH_TOL))
