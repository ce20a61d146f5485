"""The solvers of one built NLP: Ipopt (cold and warm start, created on first use), qpOASES for
the instants that are convex QPs, the check of that convexity, and the quiet standard output
and single-threaded BLAS they are run with (:mod:`hipocp.nlp` builds the NLP)."""

from __future__ import annotations

import io
import logging
import os
import shutil
import sys
from contextlib import contextmanager, redirect_stdout
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from hipocp.buffers import NumpyFunction

if TYPE_CHECKING:
    from hipocp.nlp import SolverOptions

log = logging.getLogger("hipocp")


def ipopt_options(options: SolverOptions, *, warm: bool) -> dict:
    """Ipopt's options for an NLP of ``options``, for a cold or a warm start."""
    opts = {
        "print_time": False,
        "ipopt.print_level": options.print_level,
        "ipopt.sb": "yes",
        "ipopt.tol": options.tol,
        "ipopt.constr_viol_tol": 1e-3 * options.force_tol_bw,
        "ipopt.max_iter": options.max_iter,
    }
    if warm:
        push = options.bound_push_warm
        opts |= {
            "ipopt.warm_start_init_point": "yes",
            "ipopt.mu_init": options.mu_init_warm,
            "ipopt.warm_start_bound_push": push,
            "ipopt.warm_start_bound_frac": push,
            "ipopt.warm_start_slack_bound_push": push,
            "ipopt.warm_start_slack_bound_frac": push,
            "ipopt.warm_start_mult_bound_push": push,
        }
    if options.jit:
        compiler = shutil.which("gcc") or shutil.which("cc") or shutil.which("clang")
        if compiler is None:
            log.warning("jit requested but no C compiler was found; running without jit")
        else:
            opts |= {
                "jit": True,
                "compiler": "shell",
                "jit_options": {"compiler": compiler, "flags": ["-O1"], "verbose": False},
            }
    return opts


class NLPSolvers:
    """The cold- and warm-start Ipopt solvers of one NLP, each created on first use (creating
    one costs about as much as building the NLP's graph; a study warm-started from earlier runs
    never needs the cold one). Shared by the copies :meth:`InstantNLP.with_cartilage` makes."""

    def __init__(self, name: str, nlp: dict, options: SolverOptions, term_values: ca.Function):
        self._name, self._nlp, self._options = name, nlp, options
        self._made: dict[bool, NumpyFunction] = {}
        self._qp: NumpyFunction | None = None
        self._terms = NumpyFunction(term_values)

    def term_values(self, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        """The weighted objective terms at ``x`` and ``p``."""
        return self._terms(x, p)["terms"]

    def restart_qp(self) -> None:
        """Forget qpOASES's active set: the next QP starts afresh, so that a run's solutions do
        not depend on what the NLP solved before it (a new solver costs a few milliseconds)."""
        self._qp = None

    def solve_qp(self, **data) -> tuple[dict, dict]:
        """Solution and statistics of qpOASES on the NLP (a convex QP), called as Ipopt is.

        qpOASES prints its licence banner to the C standard output when it is created and
        at its first solve, and error messages when a solve fails, so it is created and called
        with that output sent to the null device (about 4 µs a call). It is called through its
        buffers (:class:`NumpyFunction`): the solution's vectors are numpy arrays."""
        if self._qp is None:
            opts = {"printLevel": "none", "sparse": True, "error_on_fail": False}
            opts["print_time"] = False
            with quiet_stdout():
                self._qp = NumpyFunction(ca.qpsol(f"{self._name}_qp", "qpoases", self._nlp, opts))
        with quiet_stdout():
            sol = self._qp(**data)
        return sol, self._qp.stats()

    def get(self, *, warm: bool) -> NumpyFunction:
        """Ipopt, called through its buffers (:class:`NumpyFunction`: an NLP with the faces as
        parameters has thousands of them, about 50 ns each to convert per call)."""
        if warm not in self._made:
            label = f"{self._name}_{'warm' if warm else 'cold'}"
            solver = ca.nlpsol(label, "ipopt", self._nlp, ipopt_options(self._options, warm=warm))
            self._made[warm] = NumpyFunction(solver)
        return self._made[warm]


_C_FFLUSH = None  # the C library's fflush, looked up once (a ctypes.CDLL costs a class)


def _c_fflush():
    global _C_FFLUSH
    if _C_FFLUSH is None:
        import ctypes

        _C_FFLUSH = ctypes.CDLL(None).fflush
    return _C_FFLUSH


@contextmanager
def quiet_stdout():
    """Send the standard output to the null device for a while: Python's, through which
    CasADi prints, and the process's C-level one."""
    sys.stdout.flush()
    with redirect_stdout(io.StringIO()):
        try:
            flush = _c_fflush()
            saved, null = os.dup(1), os.open(os.devnull, os.O_WRONLY)
        except (OSError, AttributeError, TypeError, ValueError):  # no C library or no fd 1
            yield
            return
        os.dup2(null, 1)
        try:
            yield
        finally:
            flush(None)
            os.dup2(saved, 1)
            os.close(saved)
            os.close(null)


def _single_threaded_blas() -> None:
    """Run CasADi's own OpenBLAS (qpOASES's and Ipopt's MUMPS's) on one thread, from the import
    of this module on.

    With several threads its sums are split by thread count, so a QP solved in a worker whose
    environment asks for one thread (as dask's do) differed from the same QP solved in the main
    process in the last bits; on matrices this small threads only cost (their waiting took up
    to 0.1 CPU s of the tutorial's 151 QPs). The library is loaded here with
    ``OPENBLAS_NUM_THREADS=1`` in the environment (restored at once), so that it starts no
    worker thread at all: loaded with its default it starts one, which spends about 0.05 CPU s
    setting itself up in the background after the import, even when told to use one thread
    right away. Where the library is not found (another platform's file name) nothing is
    changed."""
    path = os.path.join(os.path.dirname(ca.__file__), "libcasadi-tp-openblas.so.0")
    if not os.path.exists(path):
        return
    key, before = "OPENBLAS_NUM_THREADS", os.environ.get("OPENBLAS_NUM_THREADS")
    try:
        import ctypes

        os.environ[key] = "1"
        ctypes.CDLL(path).openblas_set_num_threads(1)
    except (OSError, AttributeError):
        log.debug("could not set the threads of %s", path)
    finally:
        if before is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = before


_single_threaded_blas()


class QuadraticForm:
    """The Hessian of a QP's objective as a function of the parameters, to tell at each instant
    whether it is convex (a diagonal Hessian by its diagonal, others by their eigenvalues)."""

    def __init__(self, hessian: ca.MX | ca.SX, p):
        rows, cols = hessian.sparsity().get_triplet()
        self.diagonal = rows == cols
        self.n = hessian.size1()
        expr = ca.diag(hessian) if self.diagonal else hessian
        fn = ca.Function("qp_hessian", [p], [ca.densify(expr)], ["p"], ["h"])
        self._fn = NumpyFunction(fn)

    def convex(self, p: np.ndarray) -> bool:
        """Whether the objective is convex at the parameters ``p``."""
        h = self._fn(p)["h"]
        if self.diagonal:
            return bool(np.all(h >= 0))
        h = h.reshape(self.n, self.n, order="F")
        h = 0.5 * (h + h.T)
        eig = np.linalg.eigvalsh(h)
        return bool(eig.min() >= -1e-12 * max(1.0, float(np.abs(eig).max())))


def quadratic_form(f, g, x, p) -> QuadraticForm | None:
    """The objective's Hessian when ``f`` is quadratic and ``g`` linear in ``x``, else None."""
    hessian = ca.hessian(f, x)[0]
    if ca.depends_on(hessian, x) or ca.depends_on(ca.jacobian(g, x), x):
        return None
    return QuadraticForm(hessian, p)
