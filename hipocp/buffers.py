"""CasADi Functions evaluated on numpy arrays in place, through their buffers.

A call through CasADi's Python interface converts every numpy input to a ``DM`` and every
output back, about 50 ns per number: a millisecond per call for a vector of thousands of
parameters (an NLP with the cartilage's faces as parameters). :class:`NumpyFunction` reads and
writes numpy arrays directly; the NLP's solvers, term values and Hessian check
(:mod:`hipocp.nlp`) and the Newton method's KKT parts (:mod:`hipocp.newton`) are called
through it.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


class NumpyFunction:
    """A CasADi Function evaluated on numpy vectors through its buffers (``Function.buffer``).

    A call through CasADi's Python interface converts every numpy input to a ``DM`` and every
    output back, about 40 µs for a vector of 500 numbers; here the inputs are copied into
    arrays the function reads directly and the outputs are copied out of arrays it writes. Inputs
    and outputs must be dense (outputs are the values, inputs are flattened column by column).
    Inputs not given are zero. The function keeps one memory for all its calls (a hot-started
    solver stays hot) and the buffers are shared: one evaluation at a time.
    """

    def __init__(self, fn: ca.Function):
        for i in range(fn.n_out()):
            if not fn.sparsity_out(i).is_dense():
                raise ValueError(f"{fn.name()}: output {fn.name_out(i)!r} is not dense")
        for i in range(fn.n_in()):
            if not fn.sparsity_in(i).is_dense():
                raise ValueError(f"{fn.name()}: input {fn.name_in(i)!r} is not dense")
        self.fn = fn
        self._index = {name: i for i, name in enumerate(fn.name_in())}
        self._args = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        self._res = [np.zeros(fn.nnz_out(i)) for i in range(fn.n_out())]
        self._names_out = fn.name_out()
        self._given: set[int] = set()
        self._buffer, self._eval = fn.buffer()
        for i, a in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self._res):
            self._buffer.set_res(i, memoryview(r))

    def __call__(self, *args, **kwargs) -> dict[str, np.ndarray]:
        """The outputs by name (copies) at the inputs, given in order or by name."""
        given = set()
        for i, value in enumerate(args):
            self._args[i][:] = np.ravel(value, order="F")
            given.add(i)
        for name, value in kwargs.items():
            i = self._index[name]
            self._args[i][:] = np.ravel(value, order="F")
            given.add(i)
        for i in self._given - given:
            self._args[i][:] = 0.0
        self._given = given
        self._eval()
        return {name: r.copy() for name, r in zip(self._names_out, self._res, strict=True)}

    def stats(self) -> dict:
        """The statistics of the last evaluation (as ``Function.stats``)."""
        return dict(self._buffer.stats())

    def __getstate__(self):
        return {"fn": self.fn}

    def __setstate__(self, state):
        self.__init__(state["fn"])
