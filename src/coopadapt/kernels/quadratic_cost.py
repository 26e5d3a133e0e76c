"""The quadratic posture cost of Eq. (103), compiled: one robot's, or every robot's at once."""

from __future__ import annotations

from numba import njit

__all__ = ["quadratic_cost_into", "quadratic_costs_into"]


@njit(cache=True, inline="always")
def _block_cost(m_h, q_c, q, v, gradient, hessian_v, a, b, with_rate):
    """Eq. (103) on the joints ``a:b`` of the arrays, indexed in place; returns H.

    Writes ``M_h (q - q_c)`` into ``gradient[a:b]`` and ``M_h v`` into ``hessian_v[a:b]``
    (zero without ``with_rate``).
    """
    value = 0.0
    for i in range(a, b):
        g = 0.0
        for j in range(a, b):
            g += m_h[i, j] * (q[j] - q_c[j])
        gradient[i] = g
        value += 0.5 * (q[i] - q_c[i]) * g
    for i in range(a, b):
        h = 0.0
        if with_rate:
            for j in range(a, b):
                h += m_h[i, j] * v[j]
        hessian_v[i] = h
    return value


@njit(cache=True)
def quadratic_cost_into(m_h, q_c, q, v, gradient, hessian_v):
    """Eq. (103), ``H = 1/2 (q - q_c)^T M_h (q - q_c)``, with its gradient and Hessian.

    Returns H and writes ``M_h (q - q_c)`` into ``gradient`` and ``M_h v`` into
    ``hessian_v`` (zero when v is None).
    """
    if v is None:
        return _block_cost(m_h, q_c, q, q, gradient, hessian_v, 0, q.size, False)
    return _block_cost(m_h, q_c, q, v, gradient, hessian_v, 0, q.size, True)


@njit(cache=True)
def quadratic_costs_into(m_h, q_c, starts, modes, q, v, gradient, hessian_v, costs):
    """:func:`quadratic_cost_into` for every robot at once, H_i into ``costs`` (k,).

    Robot i owns the block ``starts[i]:starts[i + 1]`` of the stacked ``m_h`` (n, n; only
    the diagonal blocks are read), ``q_c``, ``q``, ``v`` and the outputs; ``modes[i]`` is
    0 for no cost here (H_i = 0, its gradient outputs untouched), 1 for a cost without its
    rate (``hessian_v`` zeroed), 2 for a cost with ``M_h v``. The blocks are indexed in
    place (no views: each would cost a few tens of ns).
    """
    for r in range(starts.size - 1):
        costs[r] = 0.0
        if modes[r] != 0:
            costs[r] = _block_cost(m_h, q_c, q, v, gradient, hessian_v, starts[r],
                                   starts[r + 1], modes[r] == 2)  # fmt: skip
