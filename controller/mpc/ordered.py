"""Matrix-vector products in one fixed order of operations, the one the C core (:mod:`controller.mpc.export`)
repeats: each entry summed over the columns in index order, ``((M[i,0] v[0] + M[i,1] v[1]) + M[i,2] v[2]) + ...``.

A BLAS product's order (and its fused multiply-adds) depends on the library and the CPU, so the same step in
NumPy and in C would differ in the last bits, and an iterative solver can grow such bits into a different
iteration count. Column by column, NumPy's element-wise products and sums are the correctly rounded IEEE
operations on every machine, and so are C's compiled without contraction: the Python and the C controller
compute the same bits (the per-step affine maps: filter, target, QP vectors, fallback law).
"""

from __future__ import annotations

import numpy as np


def matvec(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``M @ v`` summed over the columns in index order; shape (rows,) (zeros if ``M`` has no column)."""
    v = np.asarray(v, dtype=float)
    if M.shape[1] == 0:
        return np.zeros(M.shape[0])
    out = M[:, 0] * v[0]
    for j in range(1, M.shape[1]):
        out += M[:, j] * v[j]
    return out
