"""The scenario's controller table: the variant, its gains, weighting, costs and sub-tables.

The paper's law reads ``gamma``, ``k_r``, ``k_o``, ``adaptation_*`` and ``weighting``; the
composite law ``[controller.composite]``; the baselines ``[controller.impedance]`` and
``[controller.qp]`` (docs/comparison.md, docs/identification.md).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import (
    Field,
    model_validator,
)

from coopadapt.control import CONTROLLER_VARIANTS, Impedance, QPSettings
from coopadapt.control.weighting import WEIGHTING_KINDS
from coopadapt.errors import shown
from coopadapt.scenario.fields import (
    LIMIT,
    KeyedValueError,
    NonNegative,
    Positive,
    Real,
    StrictTable,
)

__all__ = [
    "CostSpec",
    "WeightingSpec",
    "RobustSpec",
    "ImpedanceSpec",
    "QPSpec",
    "CompositeSpec",
    "ControllerSpec",
]

PerRow = Positive | list[Positive]  # one number for every task row, or one per row


class CostSpec(StrictTable):
    """One redundancy cost term: ``quadratic`` (Eq. 103), ``joint_limits``, ``manipulability``."""

    kind: Literal["quadratic", "joint_limits", "manipulability"] = Field(
        description="quadratic (Eq. 103), joint_limits or manipulability (-1/2 log det J J^T)"
    )
    weight: Positive = Field(1.0, description="the term's weight")
    q_c: list[Real] | Literal["initial", "mid_range"] = Field(
        "initial",
        description="quadratic only: the preferred posture, one value per joint, or "
        "'initial' or 'mid_range' [rad, m]",
    )


class WeightingSpec(StrictTable):
    """The weighting w(t), Eq. (36)."""

    kind: Literal[WEIGHTING_KINDS] = Field(  # type: ignore[valid-type]
        "capped",
        description="exponential (the paper's w = exp(lambda t)), capped at w_max, or constant",
    )
    rate: NonNegative = Field(0.5, description="lambda, the growth rate of w [1/s]")
    w_max: Annotated[float, Field(ge=1.0, le=LIMIT)] = Field(
        10.0, description="capped only: the cap of w"
    )


class RobustSpec(StrictTable):
    """Robust adaptation (beyond the paper), all off by default: see ``control.robust``."""

    projection: Literal["none", "box", "physical"] = Field(
        "none",
        description="keep the estimates in a box around the initial ones, or physically consistent",
    )
    box_margin: NonNegative = Field(
        1.0, description="box only: half-width relative to |initial estimate| + scale"
    )
    sigma: NonNegative = Field(0.0, description="sigma-modification rate [1/s]")
    dead_zone: NonNegative = Field(
        0.0, description="no adaptation while ||[s_r; s_o]|| is below it [rad/s, m/s]"
    )


class ImpedanceSpec(StrictTable):
    """``variant = "object_impedance"``: the load's target impedance, per task row or one for all.

    Translation rows in kg, N s/m, N/m; rotation rows in kg m^2, N m s/rad, N m/rad (see
    :mod:`coopadapt.control.impedance`). ``self_motion_gain`` (1/s): how fast each arm's
    self-motion settles at the paper's ``-k_H P_J grad H``.
    """

    mass: PerRow = Field(
        Impedance.mass, description="target inertia M_d, one or one per task row [kg, kg m^2]"
    )
    damping: PerRow = Field(
        Impedance.damping,
        description="target damping D_d, one or one per task row [N s/m, N m s/rad]",
    )
    stiffness: PerRow = Field(
        Impedance.stiffness,
        description="target stiffness K_d, one or one per task row [N/m, N m/rad]",
    )
    self_motion_gain: Positive = Field(
        Impedance.self_motion_gain,
        description="rate at which each arm's self-motion follows -k_H P_J grad H [1/s]",
    )


class QPSpec(StrictTable):
    """``variant = "task_space_qp"``: task gains, cost weights and solver settings.

    ``kp`` (1/s^2) and ``kd`` (1/s) per task row or one for all; the weights of the task
    ((s^2/m)^2), internal-force (1/N^2) and posture ((s^2/rad)^2) costs; ``self_motion_gain``
    (1/s); ProxQP's absolute ``tolerance`` and ``max_iterations`` per sample (see
    :mod:`coopadapt.control.task_qp`). The torque limits are ``faults.torque_limits`` when
    set, else the URDF effort limits.
    """

    kp: PerRow = Field(
        QPSettings.kp, description="task position gain, one or one per task row [1/s^2]"
    )
    kd: PerRow = Field(
        QPSettings.kd, description="task velocity gain, one or one per task row [1/s]"
    )
    task_weight: Positive = Field(
        QPSettings.task_weight, description="weight of the task-acceleration cost [(s^2/m)^2]"
    )
    internal_force_weight: Positive = Field(
        QPSettings.internal_force_weight,
        description="weight of the internal-force cost [1/N^2]",
    )
    posture_weight: Positive = Field(
        QPSettings.posture_weight, description="weight of the posture cost [(s^2/rad)^2]"
    )
    self_motion_gain: Positive = Field(
        QPSettings.self_motion_gain,
        description="rate at which each arm's self-motion follows -k_H P_J grad H [1/s]",
    )
    tolerance: Annotated[float, Field(gt=0.0, le=1e-3)] = Field(
        QPSettings.tolerance, description="ProxQP's absolute tolerance per sample"
    )
    max_iterations: Annotated[int, Field(ge=1, le=100_000)] = Field(
        QPSettings.max_iterations, description="ProxQP's iteration limit per sample"
    )


class CompositeSpec(StrictTable):
    """The composite law's prediction term (``variant = "composite"``): see control.composite."""

    bandwidth: Positive = Field(10.0, description="l of the prediction filter l / (s + l) [rad/s]")
    load_force_gain: NonNegative = Field(
        1.0, description="R on the load's force rows of the prediction error [m/(N s)]"
    )
    load_moment_gain: NonNegative = Field(
        100.0, description="R on the load's moment rows of the prediction error [1/(N m s)]"
    )
    robot_gain: NonNegative = Field(
        10.0,
        description="R on every joint row of the prediction error [1/(N m s); 1/(N s) for a "
        "prismatic joint]",
    )


class ControllerSpec(StrictTable):
    """The controller: variant, gains, weighting, redundancy costs, desired internal force.

    ``gamma``, ``k_r``, ``k_o``, ``adaptation_*`` and ``weighting`` are the paper's law's;
    the baselines (``object_impedance``, ``task_space_qp``) read ``k_f``, ``null_space_gain``,
    ``costs``, ``squeeze`` and their own sub-table (``impedance``, ``qp``).
    """

    variant: Literal[CONTROLLER_VARIANTS] = Field(  # type: ignore[valid-type]
        "adaptive", description="the paper's law, or one of its ablations and baselines"
    )
    gamma: Positive = Field(2.0, description="task error rate in v_o = xdot_d - gamma e [1/s]")
    k_r: Positive | list[Positive] = Field(
        10.0, description="joint velocity-error gain K_r, one or one per joint [N m s/rad]"
    )
    k_o: Positive | list[Positive] = Field(
        50.0,
        description="load velocity-error gain K_o, one or one per task row [N s/m, N m s/rad]",
    )
    k_f: NonNegative = Field(
        0.0, description="internal-force error gain K_f, below 1 when sampled; 0: feed-forward"
    )
    k_i: NonNegative = Field(
        0.0,
        description="integral gain on the internal-force error, any variant; needs "
        "k_i T < 1 + k_f [1/s]",
    )
    composite: CompositeSpec = Field(
        CompositeSpec(), description="the composite law's filter and prediction weights"
    )
    adaptation_robot: NonNegative = Field(
        0.05, description="Gamma_r^-1, the robot parameters' adaptation rate"
    )
    adaptation_load: NonNegative = Field(
        0.5, description="Gamma_o^-1, the load parameters' adaptation rate"
    )
    null_space_gain: NonNegative = Field(
        1.0, description="k_H in v_r = J^+ v_o - k_H P_J grad H [1/s]"
    )
    weighting: WeightingSpec = Field(WeightingSpec(), description="the weighting w(t), Eq. (36)")
    costs: list[CostSpec] = Field(
        [CostSpec(kind="quadratic")], description="the redundancy cost H, a sum of terms"
    )
    squeeze: Real = Field(
        0.0, description="desired internal force towards the load frame origin at each grasp [N]"
    )
    robust: RobustSpec = Field(RobustSpec(), description="robust adaptation, beyond the paper")
    impedance: ImpedanceSpec = Field(
        ImpedanceSpec(), description="the object-impedance baseline's parameters"
    )
    qp: QPSpec = Field(QPSpec(), description="the task-space QP baseline's parameters")

    @model_validator(mode="after")
    def _composite_keys(self):
        if self.variant != "composite" and self.composite != CompositeSpec():
            raise KeyedValueError(
                "composite",
                f'[controller.composite] applies to variant = "composite", found variant '
                f"{shown(self.variant)}",
            )
        if self.variant == "composite" and not (self.adaptation_robot and self.adaptation_load):
            key = "adaptation_robot" if not self.adaptation_robot else "adaptation_load"
            raise KeyedValueError(
                key, "the composite law needs positive adaptation rates (they set Gamma(0))"
            )
        if self.variant == "composite" and (self.robust.sigma or self.robust.dead_zone):
            raise KeyedValueError(
                "robust",
                "the composite law takes no sigma or dead_zone (its least-squares gain "
                "replaces them); set them to 0",
            )
        if self.k_i and self.variant in ("object_impedance", "task_space_qp"):
            raise KeyedValueError(
                "k_i",
                f"the internal-force integral applies to the paper's law and the composite law, "
                f"not to the baseline {shown(self.variant)}; set k_i = 0",
            )
        return self
