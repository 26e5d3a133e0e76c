"""What a Pinocchio pass leaves in its data, read in place: frame placements, joint motions.

Reading a frame's placement through Pinocchio's Python layer (``updateFramePlacement(...)
.homogeneous``) converts it into a new NumPy array at each call, about 0.6 us a frame: with
the grasp frames read after each of the plant's four passes a control period, and the
controller's, more than a Pinocchio pass costs. Pinocchio keeps the frame placements
``data.oMf`` in one contiguous ``std::vector`` of SE3 (12 doubles each: the rotation,
column-major, then the translation), which eigenpy exposes as arrays that look at that
memory; :class:`FramePlacements` keeps one view over the whole vector, checked against the
per-frame arrays when it is made, and a compiled gather
(:func:`coopadapt.kernels.geometry.gather_placements`) writes the wanted frames as 4x4
placements. Where the check fails (another Pinocchio build's layout) it reads each frame
through ``homogeneous`` instead: the same numbers, more slowly. :class:`JointKinematics` does
the same for the joints' placements ``data.oMi`` and for the velocities ``data.v`` and bias
accelerations ``data.a_gf`` that the nonlinear effects' pass (RNEA at zero acceleration)
leaves (spatial motions of 6 doubles each: linear, then angular), or copies refreshed after
each pass.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from coopadapt.kernels.geometry import gather_placements

__all__ = ["FramePlacements", "JointKinematics"]

_SE3_DOUBLES = 12  # rotation (3x3, column-major) then translation (3)
_MOTION_DOUBLES = 6  # linear (3) then angular (3)


def _address(array: np.ndarray) -> int:
    return array.__array_interface__["data"][0]


# each element's arrays: (attribute, offset in doubles, strides in doubles)
_SE3_FIELDS = (("rotation", 0, (1, 3)), ("translation", 9, (1,)))
_MOTION_FIELDS = (("linear", 0, (1,)), ("angular", 3, (1,)))


def _vector_view(items, count: int, fields, doubles: int) -> np.ndarray | None:
    """A read-only (count, doubles) view of a Pinocchio vector, or None if not laid so.

    ``items``: a std::vector of SE3 or motions as eigenpy exposes it; ``fields``: where each
    element's arrays must lie (:data:`_SE3_FIELDS`, :data:`_MOTION_FIELDS`).
    """
    first = getattr(items[0], fields[0][0])
    size = first.itemsize
    start, step = _address(first), doubles * size
    for i in range(count):
        for name, offset, strides in fields:
            array = getattr(items[i], name)
            if _address(array) != start + i * step + offset * size or array.strides != tuple(
                size * s for s in strides
            ):
                return None
    view = np.lib.stride_tricks.as_strided(first, shape=(count, doubles), strides=(step, size))
    view.flags.writeable = False
    return view


class FramePlacements:
    """Writes the world placements of ``frame_ids`` (k, 4, 4) after a pass on ``data``.

    The joint placements must be current (a ``forwardKinematics``, ``crba`` or Jacobian
    pass at the configuration); :meth:`update` then updates the frames and writes them.
    Keeps ``data`` alive as long as the view into it.
    """

    def __init__(self, model: pin.Model, data: pin.Data, frame_ids: Sequence[int]):
        self._model, self._data = model, data
        self._frames = tuple(int(f) for f in frame_ids)
        self._ids = np.array(self._frames, dtype=np.int64)
        self._view = _vector_view(data.oMf, model.nframes, _SE3_FIELDS, _SE3_DOUBLES)

    def __reduce__(self):
        """Copies and pickles rebuild the view over the copy's own ``data``."""
        return (FramePlacements, (self._model, self._data, self._frames))

    @property
    def in_place(self) -> bool:
        """Whether the placements are read through the view (the fast path)."""
        return self._view is not None

    def update(self, out: np.ndarray) -> None:
        """Update the frames' placements in ``data`` and write them into ``out`` (k, 4, 4)."""
        model, data = self._model, self._data
        for frame in self._frames:
            pin.updateFramePlacement(model, data, frame)
        if self._view is not None:
            gather_placements(self._view, self._ids, out)
        else:
            for i, frame in enumerate(self._frames):
                out[i] = data.oMf[frame].homogeneous


class JointKinematics:
    """Every joint's world placement, spatial velocity and bias acceleration after a pass.

    ``placements`` (njoints, 12): ``data.oMi`` (rotation, column-major, then translation),
    which CRBA and the Jacobians' passes leave; ``velocities`` and ``bias_accelerations``
    (njoints, 6), ``[linear; angular]`` in each joint's own axes: ``data.v`` and
    ``data.a_gf`` after the nonlinear effects' pass, the latter the joint's acceleration at
    zero joint acceleration less gravity (RNEA starts from ``-g`` at the root). Views into
    ``data`` where its layout allows (:attr:`in_place`), else copies that :meth:`refresh`
    fills; call it after each pass either way.
    """

    def __init__(self, model: pin.Model, data: pin.Data):
        self._model, self._data = model, data
        count = model.njoints
        views = (
            _vector_view(data.oMi, count, _SE3_FIELDS, _SE3_DOUBLES),
            _vector_view(data.v, count, _MOTION_FIELDS, _MOTION_DOUBLES),
            _vector_view(data.a_gf, count, _MOTION_FIELDS, _MOTION_DOUBLES),
        )
        #: whether the arrays are views into ``data`` (the fast path)
        self.in_place = all(view is not None for view in views)
        if self.in_place:
            self.placements, self.velocities, self.bias_accelerations = views
        else:
            self.placements = np.zeros((count, _SE3_DOUBLES))
            self.velocities = np.zeros((count, _MOTION_DOUBLES))
            self.bias_accelerations = np.zeros((count, _MOTION_DOUBLES))

    def __reduce__(self):
        """Copies and pickles rebuild the views over the copy's own ``data``."""
        return (JointKinematics, (self._model, self._data))

    def refresh(self) -> None:
        """Copy the joints' terms out of ``data`` where they are not read in place."""
        if not self.in_place:
            data = self._data
            for i in range(self._model.njoints):
                placement = data.oMi[i]
                self.placements[i, :9] = placement.rotation.ravel(order="F")
                self.placements[i, 9:] = placement.translation
                self.velocities[i] = data.v[i].vector
                self.bias_accelerations[i] = data.a_gf[i].vector
