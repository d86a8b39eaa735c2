"""Optional compiled (C) evaluation of the reference model's symbolic terms.

sympy's C printer generates one C function that evaluates, with shared
common subexpressions, the open-tree mass matrix, forcing, constraint matrix
and ``(dA/dt) u``; gcc (or ``$CC``) builds it into a shared library loaded
with :mod:`ctypes`.  No Python extension toolchain (Cython, a Fortran
compiler) is needed.  The linear algebra of the nonholonomic elimination stays
in numpy, identical to :meth:`ReferenceModel.reduced_equations`.

The library is built in a temporary directory owned by the returned object;
nothing is written into the package.
"""
from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
import tempfile
import time

import numpy as np

from bike_pin.reference import derivation as _der
from bike_pin.reference.model import ReferenceModel

_DBL_P = ctypes.POINTER(ctypes.c_double)


def _c_function(name: str, signature: str, outputs, sub) -> list:
    """C source lines of one function assigning ``outputs`` [(array, expr)] with cse."""
    sm, _ = _der.require_sympy()
    repl, reduced = sm.cse([e for _, e in outputs], symbols=sm.numbered_symbols("x"))
    lines = [f"void {name}({signature}) {{"]
    for s, e in repl:
        lines.append(f"  const double {s} = {sm.ccode(e.xreplace(sub))};")
    counters: dict = {}
    for (arr, _), e in zip(outputs, reduced):
        i = counters.get(arr, 0)
        lines.append(f"  {arr}[{i}] = {sm.ccode(e.xreplace(sub))};")
        counters[arr] = i + 1
    lines.append("}")
    return lines


def _c_source(sym: _der.SymbolicModel) -> str:
    """C99 source of ``constraint_matrix(q, p, A)`` and ``terms(q, u, tau, p, M, f, Adu)``."""
    sm, _ = _der.require_sympy()
    sub = {}
    for arr, syms in (("q", sym.q), ("u", sym.u), ("tau", sym.tau), ("p", sym.p)):
        for i, s in enumerate(syms):
            sub[s] = sm.Symbol(f"{arr}[{i}]")
    lines = ["#include <math.h>"]
    lines += _c_function("constraint_matrix", "const double *q, const double *p, double *A",
                         [("A", e) for e in sym.constraint_matrix], sub)
    lines += _c_function(
        "terms",
        "const double *q, const double *u, const double *tau, const double *p, "
        "double *M, double *f, double *Adu",
        [("M", e) for e in sym.mass_matrix] + [("f", e) for e in sym.forcing]
        + [("Adu", e) for e in sym.constraint_dot_u], sub)
    return "\n".join(lines) + "\n"


class CompiledTerms:
    """C-compiled evaluation of the reference model's terms for one model.

    Parameters
    ----------
    model : ReferenceModel
    cc : str, optional
        C compiler; default ``$CC`` or ``gcc``.
    opt : str
        Optimisation flag.

    Attributes
    ----------
    build_seconds : float
        Code generation plus compilation time [s].

    Raises
    ------
    RuntimeError
        If the compiler is missing or fails (message includes its output).
    """

    def __init__(self, model: ReferenceModel, cc: str | None = None, opt: str = "-O2"):
        t0 = time.perf_counter()
        sym = _der.derive(model.has_rider)
        src = _c_source(sym)
        self._dir = tempfile.mkdtemp(prefix="bike_pin_ref_")
        c_path = os.path.join(self._dir, "terms.c")
        so_path = os.path.join(self._dir, "terms.so")
        with open(c_path, "w") as fh:
            fh.write(src)
        cc = cc or os.environ.get("CC", "gcc")
        if shutil.which(cc) is None:
            raise RuntimeError(f"C compiler {cc!r} not found")
        proc = subprocess.run([cc, opt, "-shared", "-fPIC", "-o", so_path, c_path, "-lm"],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"compilation failed: {proc.stderr[-2000:]}")
        lib = ctypes.CDLL(so_path)
        lib.constraint_matrix.restype = None
        lib.constraint_matrix.argtypes = [_DBL_P] * 3
        lib.terms.restype = None
        lib.terms.argtypes = [_DBL_P] * 7
        self._lib = lib
        self.model = model
        n = len(model.ref_q_names)
        self._n = n
        self._p = np.array(model._p, dtype=float)
        self._M = np.zeros(n * n)
        self._f = np.zeros(n)
        self._A = np.zeros(5 * n)
        self._Adu = np.zeros(5)
        self.build_seconds = time.perf_counter() - t0

    def close(self) -> None:
        """Remove the build directory."""
        shutil.rmtree(self._dir, ignore_errors=True)

    def constraint_matrix(self, q_ref) -> np.ndarray:
        """``A(q)``, (5, n) (a view of an internal buffer)."""
        q = np.ascontiguousarray(q_ref, dtype=float)
        self._lib.constraint_matrix(q.ctypes.data_as(_DBL_P), self._p.ctypes.data_as(_DBL_P),
                                    self._A.ctypes.data_as(_DBL_P))
        return self._A.reshape(5, self._n)

    def terms(self, q_ref, u_ref, tau):
        """``(M_full (n, n), f_full (n,), Adot_u (5,))`` (views of internal buffers)."""
        q = np.ascontiguousarray(q_ref, dtype=float)
        u = np.ascontiguousarray(u_ref, dtype=float)
        t = np.ascontiguousarray(tau, dtype=float)
        ptr = lambda a: a.ctypes.data_as(_DBL_P)  # noqa: E731
        self._lib.terms(ptr(q), ptr(u), ptr(t), ptr(self._p), ptr(self._M), ptr(self._f), ptr(self._Adu))
        return self._M.reshape(self._n, self._n), self._f, self._Adu

    def accelerations(self, q, u, tau) -> np.ndarray:
        """Same as :meth:`ReferenceModel.accelerations`, with compiled terms.

        Parameters
        ----------
        q : array_like, (13,) or (12,)
        u : array_like, (4,) or (3,)
        tau : array_like, (2,) or (1,)

        Returns
        -------
        ndarray, (4,) or (3,) [rad/s^2]
        """
        m = self.model
        q_ref = m.from_project(q)
        u = np.asarray(u, dtype=float)
        n, dep, ind = self._n, m._dep, m._ind
        A = self.constraint_matrix(q_ref)
        Ad = A[:, dep]
        T = np.zeros((n, len(ind)))
        T[ind, np.arange(len(ind))] = 1.0
        T[dep] = -np.linalg.solve(Ad, A[:, ind])
        u_ref = T @ u
        M, f, Adu = self.terms(q_ref, u_ref, tau)
        c = np.zeros(n)
        c[dep] = -np.linalg.solve(Ad, Adu)
        return np.linalg.solve(T.T @ M @ T, T.T @ (f - M @ c))
