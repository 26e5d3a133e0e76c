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
    "cholesky_solve_into",
    "forward_substitute",
    "back_substitute",
    "eigenvalues_above",
    "eigenvalues_above_into",
    "matmul",
    "matmul_into",
    "matmul_tn",
    "matmul_tn_into",
    "gram",
    "gram_into",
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
    x = np.empty((m, b.shape[1]))
    return x, cholesky_solve_into(a, b, np.zeros((m, m)), x)


@njit(cache=True)
def cholesky_solve_into(a, b, low, x):
    """:func:`cholesky_solve` into ``x`` (m, c), its factor into ``low`` (m, m): ``ok``.

    The same arithmetic; only ``low``'s lower triangle is written and read. ``x`` is
    undefined where ``ok`` is False.
    """
    m = a.shape[0]
    c = b.shape[1]
    scale = 0.0
    for j in range(m):
        scale = max(scale, abs(a[j, j]))
    if not cholesky_into(a, low, 0.0, 1e-13 * scale):
        return False
    for i in range(m):
        for col in range(c):
            x[i, col] = b[i, col]
    forward_substitute(low, x)  # L y = b, all columns at once
    back_substitute(low, x)  # L^T x = y
    return True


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
def eigenvalues_above_into(a, bound, low):
    """:func:`eigenvalues_above` with its factor in ``low`` (m, m), lower triangle."""
    return cholesky_into(a, low, bound, 0.0)


@njit(cache=True)
def matmul(a, b):
    """``A B`` by loops (BLAS calls cost more than the arithmetic at these sizes)."""
    out = np.empty((a.shape[0], b.shape[1]))
    matmul_into(a, b, out)
    return out


@njit(cache=True)
def matmul_into(a, b, out):
    """``A B`` by loops into ``out`` (p, r): each entry one sum over A's columns in order."""
    p, q = a.shape
    r = b.shape[1]
    for i in range(p):
        for j in range(r):
            out[i, j] = 0.0
        for t in range(q):
            x = a[i, t]
            for j in range(r):
                out[i, j] += x * b[t, j]


@njit(cache=True)
def matmul_tn(a, b):
    """``A^T B`` by loops."""
    out = np.empty((a.shape[1], b.shape[1]))
    matmul_tn_into(a, b, out)
    return out


@njit(cache=True)
def matmul_tn_into(a, b, out):
    """``A^T B`` by loops into ``out`` (p, r): each entry one sum over A's rows in order."""
    q, p = a.shape
    r = b.shape[1]
    for i in range(p):
        for j in range(r):
            out[i, j] = 0.0
    for t in range(q):
        for i in range(p):
            x = a[t, i]
            for j in range(r):
                out[i, j] += x * b[t, j]


@njit(cache=True)
def gram(a):
    """``A A^T`` by loops."""
    out = np.empty((a.shape[0], a.shape[0]))
    gram_into(a, out)
    return out


@njit(cache=True)
def gram_into(a, out):
    """``A A^T`` by loops into ``out`` (p, p), both triangles."""
    p, q = a.shape
    for i in range(p):
        for j in range(i, p):
            s = 0.0
            for t in range(q):
                s += a[i, t] * a[j, t]
            out[i, j] = s
            out[j, i] = s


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
