"""Controllability and observability of a linear glide model.

:func:`controllability` / :func:`observability` -- rank and conditioning of the Kalman
matrices, and the modes (PBH test) that an input set cannot reach or an output set cannot see.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import control
import numpy as np

from plant.linearize import LinearModel

from ._common import DEFAULT_MEASURED, DOMINANT_SHARE, _names_index

PBH_TOL = 1e-9
"""Relative singular-value threshold of the PBH rank test."""

EIG_CLUSTER_TOL = 1e-7
"""Eigenvalues closer than this (relative to 1 + |lambda|) are treated as one in the PBH test."""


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
    """

    kind: str
    signals: tuple[str, ...]
    rank: int
    n: int
    condition: float
    sigma_min: float
    missing: list[dict] = field(default_factory=list)

    @property
    def full(self) -> bool:
        return self.rank == self.n

    def to_dict(self) -> dict:
        return {"kind": self.kind, "signals": list(self.signals), "rank": self.rank, "n": self.n,
                "full_rank": self.full, "condition": self.condition, "sigma_min": self.sigma_min,
                "missing_modes": [{"eigenvalue_real": m["eigenvalue"].real, "eigenvalue_imag": m["eigenvalue"].imag,
                                   "count": m["count"], "states": list(m["states"])} for m in self.missing]}


def _distinct(eigs: np.ndarray) -> list[complex]:
    out: list[complex] = []
    for lam in eigs:
        if lam.imag < -1e-12:
            continue
        if all(abs(lam - o) > EIG_CLUSTER_TOL * (1 + abs(o)) for o in out):
            out.append(complex(lam))
    return out


def _rank_test(kind: str, K: np.ndarray, A: np.ndarray, M: np.ndarray, state_names: Sequence[str],
               signals: Sequence[str]) -> RankTest:
    """Rank and conditioning of the Kalman matrix ``K``, PBH test on ``[A - lambda I, M]``.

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
    return RankTest(kind, tuple(signals), rank, n, cond, float(sv[-1]), missing)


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
        ``missing`` lists the modes (PBH) the inputs cannot move, e.g. the path state ``x``.
    """
    names = tuple(lin.input_names if inputs is None else inputs)
    idx = _names_index(lin.input_names, names, "input")
    B = lin.B[:, idx]
    return _rank_test("controllability", control.ctrb(lin.A, B), lin.A, B, lin.state_names, names)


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
        ``missing`` lists the modes (PBH) the outputs cannot see.
    """
    names = tuple(outputs)
    idx = _names_index(lin.output_names, names, "output")
    C = lin.C[idx]
    return _rank_test("observability", control.obsv(lin.A, C), lin.A.T, C.T, lin.state_names, names)
