"""The rigid load: ten inertial parameters, Newton-Euler dynamics and its regressor.

Coordinates (paper Eqs. 5-9, written about a known load frame instead of the unknown centre
of mass, so that the centre of mass is one of the estimated parameters):

* pose: position ``p`` (m) of the load frame origin and its rotation ``R``, world axes;
* twist ``xdot = [v; w]``: velocity of the load frame origin and angular velocity, world axes;
* wrench ``F_o = [f; eta]``: total force and moment about the load frame origin, world axes.

With ``h = m R c`` (first moment, c the centre of mass in the load frame) and
``I_p = R I_o R^T`` (rotational inertia about the load frame origin), the equations of motion
are ``M(R) xdd + N(R, xdot) xdot + G_l(R) = F_o`` (Eq. 7) with

    M   = [[m I, -S(h)], [S(h), I_p]]
    N   = [[0, -S(w) S(h)], [S(w) S(h), S(w) I_p + S(h x v)]]
    G_l = [-m g; -h x g]

N is chosen so that ``Mdot - 2N`` is skew-symmetric (the paper's P3); every term is linear in
the parameters ``P_o = [m, m c, I_o]``, which gives the regressor ``Y_o`` of Eq. (18).

Parameter order (Pinocchio's ``Inertia.toDynamicParameters``): ``[m, m c_x, m c_y, m c_z,
I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`` with ``I`` about the load frame origin, in load-frame
axes; units kg, kg m, kg m^2.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from coopadapt.errors import ParameterError, ShapeError, as_vector
from coopadapt.kernels.geometry import load_regressor6
from coopadapt.spatial import cross, skew

__all__ = ["RigidLoad", "inertia_column_matrix"]

N_LOAD_PARAMETERS = 10


def inertia_column_matrix(a: np.ndarray) -> np.ndarray:
    """Matrix L(a) with ``I a = L(a) [Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`` for symmetric I, (3, 6)."""
    ax, ay, az = a
    return np.array(
        [[ax, ay, 0.0, az, 0.0, 0.0], [0.0, ax, ay, 0.0, az, 0.0], [0.0, 0.0, 0.0, ax, ay, az]]
    )


def _symmetric_from_six(six: np.ndarray) -> np.ndarray:
    ixx, ixy, iyy, ixz, iyz, izz = six
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


@dataclass(frozen=True)
class RigidLoad:
    """A rigid load given by its mass, centre of mass and inertia in a known load frame.

    Parameters
    ----------
    mass : float
        Mass (kg), positive.
    com : array (3,)
        Centre of mass in the load frame (m).
    inertia_com : array (3, 3)
        Rotational inertia about the centre of mass, load-frame axes (kg m^2); symmetric
        positive semi-definite.
    """

    mass: float
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia_com: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))

    def __post_init__(self):
        if not np.isfinite(self.mass) or self.mass <= 0.0:
            raise ParameterError("load mass", self.mass, "a positive number of kilograms")
        com = as_vector("load centre of mass", self.com, 3)
        inertia = np.asarray(self.inertia_com, dtype=float)
        if inertia.shape != (3, 3):
            raise ShapeError("load inertia", (3, 3), inertia.shape)
        if not np.allclose(inertia, inertia.T, atol=1e-12):
            raise ParameterError("load inertia", inertia.tolist(), "symmetric")
        if np.linalg.eigvalsh(inertia).min() < -1e-12:
            raise ParameterError("load inertia", inertia.tolist(), "positive semi-definite")
        object.__setattr__(self, "mass", float(self.mass))
        object.__setattr__(self, "com", com)
        object.__setattr__(self, "inertia_com", inertia)
        params = pin.Inertia(self.mass, com, inertia).toDynamicParameters().copy()
        object.__setattr__(self, "_parameters", params)
        object.__setattr__(self, "_inertia_origin", _symmetric_from_six(params[4:]))

    # -- constructors ---------------------------------------------------------------------
    @classmethod
    def box(cls, mass: float, size, com=(0.0, 0.0, 0.0)) -> RigidLoad:
        """A uniform box of the given mass (kg) and edge lengths ``size`` (m, along x, y, z)."""
        sx, sy, sz = as_vector("box size", size, 3)
        if min(sx, sy, sz) <= 0.0:
            raise ParameterError("box size", [sx, sy, sz], "three positive lengths in metres")
        inertia = mass / 12.0 * np.diag([sy**2 + sz**2, sx**2 + sz**2, sx**2 + sy**2])
        return cls(mass, np.asarray(com, dtype=float), inertia)

    @classmethod
    def cylinder(
        cls, mass: float, radius: float, length: float, axis: str = "z", com=(0.0, 0.0, 0.0)
    ) -> RigidLoad:
        """A uniform solid cylinder (kg, m) whose axis is the load frame's ``axis``."""
        if radius <= 0.0 or length <= 0.0:
            raise ParameterError("cylinder radius and length", (radius, length), "positive")
        axes = {"x": 0, "y": 1, "z": 2}
        if axis not in axes:
            raise ParameterError("cylinder axis", axis, "one of 'x', 'y', 'z'")
        across = mass * (3.0 * radius**2 + length**2) / 12.0
        diag = np.full(3, across)
        diag[axes[axis]] = 0.5 * mass * radius**2
        return cls(mass, np.asarray(com, dtype=float), np.diag(diag))

    @classmethod
    def from_parameters(cls, parameters) -> RigidLoad:
        """Rebuild a load from its 10 parameters; raises if they are not physical."""
        parameters = as_vector("load parameters", parameters, N_LOAD_PARAMETERS)
        mass = parameters[0]
        if mass <= 0.0:
            raise ParameterError("load mass", mass, "a positive number of kilograms")
        com = parameters[1:4] / mass
        inertia_origin = _symmetric_from_six(parameters[4:])
        inertia_com = inertia_origin - mass * skew(com).T @ skew(com)
        return cls(mass, com, inertia_com)

    # -- parameters -----------------------------------------------------------------------
    @property
    def parameters(self) -> np.ndarray:
        """The 10 inertial parameters P_o (see the module docstring for their order)."""
        return self._parameters.copy()

    # -- dynamics (Eq. 7) -------------------------------------------------------------------
    def _world_moments(self, rotation: np.ndarray):
        first_moment = rotation @ self._parameters[1:4]  # h = m R c, (3,)
        inertia = rotation @ self._inertia_origin @ rotation.T  # I_p, (3, 3)
        return self.mass, first_moment, inertia

    @property
    def body_mass_matrix(self) -> np.ndarray:
        """M in the load's own axes, ``M(I)`` (6, 6): ``M(R) = X M(I) X^T``, X = diag(R, R)."""
        cached = self.__dict__.get("_body_mass")
        if cached is None:
            cached = self.mass_matrix(np.eye(3))
            cached.flags.writeable = False
            object.__setattr__(self, "_body_mass", cached)
        return cached

    def mass_matrix(self, rotation: np.ndarray) -> np.ndarray:
        """M(R) of Eq. (7), symmetric positive definite, (6, 6)."""
        _, (hx, hy, hz), inertia = self._world_moments(rotation)
        out = np.zeros((6, 6))
        out[0, 0] = out[1, 1] = out[2, 2] = self.mass
        # lower-left S(h), upper-right -S(h) = S(h)^T
        out[4, 0], out[5, 0], out[3, 1], out[5, 1], out[3, 2], out[4, 2] = hz, -hy, -hz, hx, hy, -hx
        out[0, 4], out[0, 5], out[1, 3], out[1, 5], out[2, 3], out[2, 4] = hz, -hy, -hz, hx, hy, -hx
        out[3:, 3:] = inertia
        return out

    def coriolis_matrix(self, rotation: np.ndarray, twist: np.ndarray) -> np.ndarray:
        """N(R, xdot) of Eq. (7), with ``Mdot - 2N`` skew-symmetric (P3), (6, 6)."""
        _, h, inertia = self._world_moments(rotation)
        v, w = twist[:3], twist[3:]
        sw = skew(w)
        out = np.zeros((6, 6))
        out[3:, :3] = sw @ skew(h)
        out[:3, 3:] = -out[3:, :3]
        out[3:, 3:] = sw @ inertia + skew(cross(h, v))
        return out

    def gravity_wrench(self, rotation: np.ndarray, gravity: np.ndarray) -> np.ndarray:
        """G_l(R) of Eq. (7): minus the weight and its moment about the load frame origin."""
        _, h, _ = self._world_moments(rotation)
        return np.concatenate([-self.mass * gravity, -cross(h, gravity)])

    def bias_wrench(
        self, rotation: np.ndarray, twist: np.ndarray, gravity: np.ndarray
    ) -> np.ndarray:
        """``N xdot + G_l = [w x (w x h) - m g; w x I_p w - h x g]``, (6,)."""
        _, h, inertia = self._world_moments(rotation)
        w = twist[3:]
        iw = inertia @ w
        wx, wy, wz = w
        hx, hy, hz = h
        gx, gy, gz = gravity
        m = self.mass
        # w x h, then w x (w x h); w x (I w); h x g, as scalar arithmetic (3-vectors)
        ax, ay, az = wy * hz - wz * hy, wz * hx - wx * hz, wx * hy - wy * hx
        ix, iy, iz = iw
        return np.array(
            [
                wy * az - wz * ay - m * gx,
                wz * ax - wx * az - m * gy,
                wx * ay - wy * ax - m * gz,
                wy * iz - wz * iy - (hy * gz - hz * gy),
                wz * ix - wx * iz - (hz * gx - hx * gz),
                wx * iy - wy * ix - (hx * gy - hy * gx),
            ]
        )

    def kinetic_energy(self, rotation: np.ndarray, twist: np.ndarray) -> float:
        """Kinetic energy 1/2 xdot^T M xdot (J)."""
        return 0.5 * float(twist @ self.mass_matrix(rotation) @ twist)

    def potential_energy(
        self, position: np.ndarray, rotation: np.ndarray, gravity: np.ndarray
    ) -> float:
        """Gravitational potential energy -m g . (p + R c) (J)."""
        return -self.mass * float(gravity @ (position + rotation @ self.com))

    def regressor(
        self,
        rotation: np.ndarray,
        twist: np.ndarray,
        velocity_ref: np.ndarray,
        acceleration_ref: np.ndarray,
        gravity: np.ndarray,
    ) -> np.ndarray:
        """Y_o(x, xdot, v_o, a_o) of Eq. (18), (6, 10): ``Y_o P_o = M a_o + N v_o + G_l``.

        Depends on the geometry and the motion only, never on this load's own parameters.
        """
        return load_regressor(rotation, twist, velocity_ref, acceleration_ref, gravity)


def load_regressor(
    rotation: np.ndarray,
    twist: np.ndarray,
    velocity_ref: np.ndarray,
    acceleration_ref: np.ndarray,
    gravity: np.ndarray,
) -> np.ndarray:
    """Y_o of Eq. (18) for any load, (6, 10); see :meth:`RigidLoad.regressor`.

    The formulas are in :func:`coopadapt.kernels.geometry.load_regressor6`, which this calls.
    """
    f = np.asarray
    return load_regressor6(
        f(rotation, dtype=float),
        f(twist, dtype=float),
        f(velocity_ref, dtype=float),
        f(acceleration_ref, dtype=float),
        f(gravity, dtype=float),
    )
