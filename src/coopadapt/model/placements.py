"""The world placements of a few frames after a Pinocchio pass, read in place.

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
through ``homogeneous`` instead: the same numbers, more slowly.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from coopadapt.kernels.geometry import gather_placements

__all__ = ["FramePlacements"]

_SE3_DOUBLES = 12  # rotation (3x3, column-major) then translation (3)


def _address(array: np.ndarray) -> int:
    return array.__array_interface__["data"][0]


def _placements_view(model: pin.Model, data: pin.Data) -> np.ndarray | None:
    """A read-only (nframes, 12) view of ``data.oMf``, or None if its layout is not that."""
    first = data.oMf[0].rotation
    start, step = _address(first), _SE3_DOUBLES * first.itemsize
    for i in range(model.nframes):
        rotation, translation = data.oMf[i].rotation, data.oMf[i].translation
        if (
            _address(rotation) != start + i * step
            or _address(translation) != start + i * step + 9 * first.itemsize
            or rotation.strides != (first.itemsize, 3 * first.itemsize)
            or translation.strides != (first.itemsize,)
        ):
            return None
    view = np.lib.stride_tricks.as_strided(
        first, shape=(model.nframes, _SE3_DOUBLES), strides=(step, first.itemsize)
    )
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
        self._view = _placements_view(model, data)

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
