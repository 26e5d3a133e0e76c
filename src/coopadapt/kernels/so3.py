"""SO(3) exponential, logarithm, the logarithm's Jacobian and quaternions, compiled.

They follow Pinocchio's ``exp3``, ``log3`` and ``Jlog3`` branch for branch (small angles by
Taylor series, angles near pi by the axis of the largest diagonal entry), and are tested
against them, so a kernel can call them without leaving compiled code.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["exp3", "log3", "jlog3", "pose_xyzquat", "poses_xyzquat"]

_EPS = np.finfo(np.float64).eps
_PREC2 = _EPS ** (1.0 / 3.0)  # Pinocchio's TaylorSeriesExpansion precision<2>
_PREC3 = _EPS ** (1.0 / 4.0)  # precision<3>


@njit(cache=True)
def exp3(v):
    """``exp(S(v))``: the rotation by angle |v| (rad) about v, (3, 3), Rodrigues' formula."""
    t2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    theta = np.sqrt(t2)
    if theta < _PREC3:
        a = 1.0 - t2 / 6.0
        b = 0.5 - t2 / 24.0
    else:
        a = np.sin(theta) / theta
        b = (1.0 - np.cos(theta)) / t2
    x, y, z = v[0], v[1], v[2]
    out = np.empty((3, 3))
    out[0, 0] = 1.0 - b * (y * y + z * z)
    out[1, 1] = 1.0 - b * (x * x + z * z)
    out[2, 2] = 1.0 - b * (x * x + y * y)
    out[0, 1] = -a * z + b * x * y
    out[1, 0] = a * z + b * x * y
    out[0, 2] = a * y + b * x * z
    out[2, 0] = -a * y + b * x * z
    out[1, 2] = -a * x + b * y * z
    out[2, 1] = a * x + b * y * z
    return out


@njit(cache=True)
def _renormalised(r):
    """The nearest-by-Gram-Schmidt rotation of an almost orthonormal matrix (Pinocchio's)."""
    out = np.empty((3, 3))
    c0 = r[:, 0] / np.sqrt(r[0, 0] ** 2 + r[1, 0] ** 2 + r[2, 0] ** 2)
    c1 = r[:, 1] / np.sqrt(r[0, 1] ** 2 + r[1, 1] ** 2 + r[2, 1] ** 2)
    c2 = np.array(
        [
            c0[1] * c1[2] - c0[2] * c1[1],
            c0[2] * c1[0] - c0[0] * c1[2],
            c0[0] * c1[1] - c0[1] * c1[0],
        ]
    )
    c0 = np.array(
        [
            c1[1] * c2[2] - c1[2] * c2[1],
            c1[2] * c2[0] - c1[0] * c2[2],
            c1[0] * c2[1] - c1[1] * c2[0],
        ]
    )
    out[:, 0], out[:, 1], out[:, 2] = c0, c1, c2
    return out


@njit(cache=True)
def _theta_axis(i0, val, r):
    """Angle and axis near pi from the column of diagonal entry ``i0``."""
    i1 = (i0 + 1) % 3
    i2 = (i0 + 2) % 3
    sign = 1.0 if r[i2, i1] >= r[i1, i2] else -1.0
    s = np.sqrt(val + _EPS + _EPS * _EPS) * sign
    axis = np.empty(3)
    axis[i0] = s / 2.0
    axis[i1] = (r[i1, i0] + r[i0, i1]) / (2.0 * s)
    axis[i2] = (r[i2, i0] + r[i0, i2]) / (2.0 * s)
    w = (r[i2, i1] - r[i1, i2]) / (2.0 * s)
    norm = np.sqrt(axis[0] ** 2 + axis[1] ** 2 + axis[2] ** 2)
    return 2.0 * np.arctan2(norm, w), axis / norm


@njit(cache=True)
def log3(rotation):
    """``(log, theta)``: the rotation vector of a rotation matrix (theta in [0, pi], rad)."""
    r = _renormalised(rotation)
    tr = r[0, 0] + r[1, 1] + r[2, 2]
    cos_value = (tr - 1.0) / 2.0
    antisym = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2.0
    if cos_value >= -1.0 + _PREC2:
        acos_expansion = np.sqrt(2.0 * (1.0 - cos_value) + _EPS * _EPS)
        theta = np.arccos(cos_value) if tr <= 3.0 - _PREC2 else acos_expansion
        if theta >= _PREC2:
            t = theta / np.sin(theta)
        else:
            n2 = antisym[0] ** 2 + antisym[1] ** 2 + antisym[2] ** 2
            t = 1.0 + n2 / 6.0 + n2 * n2 * 3.0 / 40.0
        return t * antisym, theta
    vals = np.array([2.0 * r[i, i] - tr + 1.0 for i in range(3)])
    if vals[0] >= vals[1]:
        i0 = 0 if vals[0] >= vals[2] else 2
    else:
        i0 = 1 if vals[1] >= vals[2] else 2
    theta, axis = _theta_axis(i0, vals[i0], r)
    return theta * axis, theta


@njit(cache=True)
def jlog3(log, theta):
    """Pinocchio's ``Jlog3``: the derivative of ``log(R exp(d))`` in d at d = 0, (3, 3)."""
    st, ct = np.sin(theta), np.cos(theta)
    if theta < _PREC3:
        alpha = 1.0 / 12.0 + theta * theta / 720.0
        diag = 0.5 * (2.0 - theta * theta / 6.0)
    else:
        st_1mct = st / (1.0 - ct)
        alpha = 1.0 / (theta * theta) - st_1mct / (2.0 * theta)
        diag = 0.5 * theta * st_1mct
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = alpha * log[i] * log[j]
        out[i, i] += diag
    h = 0.5 * log
    out[0, 1] -= h[2]
    out[0, 2] += h[1]
    out[1, 0] += h[2]
    out[1, 2] -= h[0]
    out[2, 0] -= h[1]
    out[2, 1] += h[0]
    return out


@njit(cache=True)
def pose_xyzquat(position, rotation):
    """``[p; x, y, z, w]`` (7,): a position and the unit quaternion of a rotation, w >= 0.

    Shepperd's method: the branch on the largest of the trace and the diagonal keeps the
    square root away from zero (as Eigen's, which Pinocchio uses).
    """
    r = rotation
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    quat = np.empty(4)
    if trace >= max(r[0, 0], r[1, 1], r[2, 2]):
        s = 2.0 * np.sqrt(max(1.0 + trace, 0.0))
        quat[0], quat[1], quat[2] = (
            (r[2, 1] - r[1, 2]) / s,
            (r[0, 2] - r[2, 0]) / s,
            (r[1, 0] - r[0, 1]) / s,
        )
        quat[3] = 0.25 * s
    elif r[0, 0] >= r[1, 1] and r[0, 0] >= r[2, 2]:
        s = 2.0 * np.sqrt(max(1.0 + r[0, 0] - r[1, 1] - r[2, 2], 0.0))
        quat[0], quat[1] = 0.25 * s, (r[0, 1] + r[1, 0]) / s
        quat[2], quat[3] = (r[0, 2] + r[2, 0]) / s, (r[2, 1] - r[1, 2]) / s
    elif r[1, 1] >= r[2, 2]:
        s = 2.0 * np.sqrt(max(1.0 + r[1, 1] - r[0, 0] - r[2, 2], 0.0))
        quat[0], quat[1] = (r[0, 1] + r[1, 0]) / s, 0.25 * s
        quat[2], quat[3] = (r[1, 2] + r[2, 1]) / s, (r[0, 2] - r[2, 0]) / s
    else:
        s = 2.0 * np.sqrt(max(1.0 + r[2, 2] - r[0, 0] - r[1, 1], 0.0))
        quat[0], quat[1] = (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s
        quat[2], quat[3] = 0.25 * s, (r[1, 0] - r[0, 1]) / s
    quat /= np.sqrt(np.sum(quat * quat))
    if quat[3] < 0.0:
        quat = -quat
    out = np.empty(7)
    out[:3] = position
    out[3:] = quat
    return out


@njit(cache=True)
def poses_xyzquat(position, rotation, other_position, other_rotation):
    """Two poses as rows of :func:`pose_xyzquat`, (2, 7), in one compiled call."""
    out = np.empty((2, 7))
    out[0] = pose_xyzquat(position, rotation)
    out[1] = pose_xyzquat(other_position, other_rotation)
    return out
