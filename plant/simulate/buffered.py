"""CasADi functions evaluated on preallocated NumPy arrays, for the per-sample hot loops.

Calling a ``casadi.Function`` from Python converts every argument and result (tens of
microseconds a call); :class:`BufferedFunction` binds fixed arrays to the function once, through
CasADi's ``Function.buffer()``, so that one evaluation costs little more than the computation. What
CasADi prints during an evaluation (an integrator's warnings) becomes one warning
(:func:`plant.library_output.library_output`).
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

from plant.errors import ParameterError
from plant.library_output import library_output


class BufferedFunction:
    """A CasADi function with dense vector inputs and outputs, bound to NumPy arrays.

    Parameters
    ----------
    function : casadi.Function
        Every input and output dense (a vector or matrix, stored column-major).

    Attributes
    ----------
    args, results : list of numpy.ndarray
        The arrays the function reads and writes, shapes ``(nnz_in(i),)`` and ``(nnz_out(i),)``.
    """

    def __init__(self, function: ca.Function) -> None:
        for i in range(function.n_in()):
            if not function.sparsity_in(i).is_dense():
                raise ParameterError(f"input {i} of '{function.name()}' is sparse; a buffered function needs dense")
        for i in range(function.n_out()):
            if not function.sparsity_out(i).is_dense():
                raise ParameterError(f"output {i} of '{function.name()}' is sparse; a buffered function needs dense")
        self.function = function
        self.args = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self.results = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
        self._buffer, self._eval = function.buffer()
        # CasADi's stubs ask for a size argument its binding does not take: the buffer carries it
        for i, a in enumerate(self.args):
            self._buffer.set_arg(i, memoryview(a))  # type: ignore[call-arg, arg-type]
        for i, r in enumerate(self.results):
            self._buffer.set_res(i, memoryview(r))  # type: ignore[call-arg, arg-type]

    def __call__(self, *args: Sequence[float] | np.ndarray | float) -> list[np.ndarray]:
        """Copy ``args`` into the input arrays, evaluate, and return the result arrays (reused: copy
        what you keep).

        Raises
        ------
        RuntimeError
            What the function raises (e.g. an integrator failure).
        """
        for target, value in zip(self.args, args):
            target[:] = value
        with library_output():
            self._eval()
        return self.results
