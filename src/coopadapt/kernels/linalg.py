"""Small dense linear algebra for the kernels: products by loops, Cholesky that reports failure.

A failed factorisation returns ``False`` instead of raising, so the caller can name what
lost rank (which robot's Jacobian, which grasp) in its own error.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "cholesky_into",
    "cholesky_solve",
    "forward_substitute",
    "back_substitute",
    "eigenvalues_above",
    "matmul",
    "matmul_tn",
    "gram",
    "matvec",
    "matvec_into",
    "matvec_t",
    "quadratic_form_upper",
    "max_abs",
]


@njit(cache=True, inline="always")
def cholesky_into(a, low, shift, floor):
    """``L L^T = A - shift I`` into ``low``'s lower triangle; False at a pivot <= ``floor``.

    NaN fails the test too. Only the lower triangle of A is read; ``low`` may be A itself
    (each entry of A is read before its place in L is written).
    """
    m = a.shape[0]
    for j in range(m):
        d = a[j, j] - shift
        for p in range(j):
            d -= low[j, p] * low[j, p]
        if not d > floor:  # also catches NaN
            return False
        d = np.sqrt(d)
        low[j, j] = d
        for i in range(j + 1, m):
            s = a[i, j]
            for p in range(j):
                s -= low[i, p] * low[j, p]
            low[i, j] = s / d
    return True


@njit(cache=True)
def _cholesky_lower(a, shift, floor):
    """``(L, ok)`` with ``L L^T = A - shift I`` (:func:`cholesky_into` into a new array)."""
    low = np.zeros(a.shape)
    return low, cholesky_into(a, low, shift, floor)


@njit(cache=True)
def cholesky_solve(a, b):
    """``(X, ok)`` with ``A X = B`` for a symmetric positive-definite A (m, m), B (m, c).

    ``ok`` is False (and X undefined) when a pivot is below ``1e-13`` times the largest
    diagonal entry, that is when A is singular or indefinite to within round-off (a
    condition number beyond about 1e13), or not finite.
    """
    m = a.shape[0]
    c = b.shape[1]
    scale = 0.0
    for j in range(m):
        scale = max(scale, abs(a[j, j]))
    low, ok = _cholesky_lower(a, 0.0, 1e-13 * scale)
    if not ok:
        return np.empty((m, c)), False
    x = np.empty((m, c))
    for i in range(m):
        for col in range(c):
            x[i, col] = b[i, col]
    forward_substitute(low, x)  # L y = b, all columns at once
    back_substitute(low, x)  # L^T x = y
    return x, True


@njit(cache=True, inline="always")
def forward_substitute(low, x):
    """``x <- L^-1 x`` in place for a lower-triangular L (m, m), x (m, c)."""
    m, c = x.shape
    for i in range(m):
        for p in range(i):
            f = low[i, p]
            for col in range(c):
                x[i, col] -= f * x[p, col]
        inv = 1.0 / low[i, i]
        for col in range(c):
            x[i, col] *= inv


@njit(cache=True, inline="always")
def back_substitute(low, x):
    """``x <- L^-T x`` in place for a lower-triangular L (m, m), x (m, c)."""
    m, c = x.shape
    for i in range(m - 1, -1, -1):
        for p in range(i + 1, m):
            f = low[p, i]
            for col in range(c):
                x[i, col] -= f * x[p, col]
        inv = 1.0 / low[i, i]
        for col in range(c):
            x[i, col] *= inv


@njit(cache=True)
def eigenvalues_above(a, bound):
    """Whether every eigenvalue of the symmetric A (m, m) exceeds ``bound`` (False if NaN).

    ``A - bound I`` is positive definite exactly then, which one Cholesky factorisation
    tells (its pivots all positive): the test of assumption A4, ``sigma_min(J) >
    threshold``, as ``lambda_min(J J^T) > threshold^2`` without an eigen- or SVD
    decomposition (tested against NumPy's SVD).
    """
    return _cholesky_lower(a, bound, 0.0)[1]


@njit(cache=True)
def matmul(a, b):
    """``A B`` by loops (BLAS calls cost more than the arithmetic at these sizes)."""
    p, q = a.shape
    r = b.shape[1]
    out = np.zeros((p, r))
    for i in range(p):
        for t in range(q):
            x = a[i, t]
            for j in range(r):
                out[i, j] += x * b[t, j]
    return out


@njit(cache=True)
def matmul_tn(a, b):
    """``A^T B`` by loops."""
    q, p = a.shape
    r = b.shape[1]
    out = np.zeros((p, r))
    for t in range(q):
        for i in range(p):
            x = a[t, i]
            for j in range(r):
                out[i, j] += x * b[t, j]
    return out


@njit(cache=True)
def gram(a):
    """``A A^T`` by loops."""
    p, q = a.shape
    out = np.empty((p, p))
    for i in range(p):
        for j in range(i, p):
            s = 0.0
            for t in range(q):
                s += a[i, t] * a[j, t]
            out[i, j] = s
            out[j, i] = s
    return out


@njit(cache=True)
def matvec(a, x):
    """``A x`` by loops, as a new array (:func:`matvec_into`)."""
    out = np.empty(a.shape[0])
    matvec_into(a, x, out)
    return out


@njit(cache=True)
def matvec_into(a, x, out):
    """``A x`` by loops into ``out``: each entry one sum, in column order."""
    p, q = a.shape
    for i in range(p):
        s = 0.0
        for t in range(q):
            s += a[i, t] * x[t]
        out[i] = s


@njit(cache=True)
def matvec_t(a, x):
    """``A^T x`` by loops."""
    q, p = a.shape
    out = np.zeros(p)
    for t in range(q):
        xt = x[t]
        for i in range(p):
            out[i] += a[t, i] * xt
    return out


@njit(cache=True)
def quadratic_form_upper(a, x):
    """``x^T A x`` for a symmetric A of which only the upper triangle is read."""
    n = x.size
    out = 0.0
    for i in range(n):
        row = 0.0
        for j in range(i + 1, n):
            row += a[i, j] * x[j]
        out += x[i] * (a[i, i] * x[i] + 2.0 * row)
    return out


@njit(cache=True)
def max_abs(x):
    """``max |x_i|`` of an array of any shape, or inf if any entry is not finite (NaN too)."""
    out = 0.0
    for value in x.flat:
        a = abs(value)
        if not a <= 1.7976931348623157e308:  # inf or NaN
            return np.inf
        out = max(out, a)
    return out
