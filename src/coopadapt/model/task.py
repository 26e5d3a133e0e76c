"""Task spaces: which rows of a spatial twist or wrench the problem lives in.

Spatial problems use the full twist ``[vx, vy, vz, wx, wy, wz]`` (task dimension 6). Planar
problems live in the world x-y plane, which is vertical (gravity along -y), and use the rows
``[vx, vy, wz]`` (3). The paper's Figure 1 robot (three prismatic joints) cannot rotate its
end effector, so its task is the planar translation ``[vx, vy]`` (2). Every quantity is
computed once in 6-D and then restricted to the task's rows, so all three share one code path.
The planar subspaces are invariant under the grasp transforms, which makes the restriction
exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coopadapt.errors import ParameterError

__all__ = ["TaskSpace", "SPATIAL", "PLANAR", "PLANAR_TRANSLATION", "task_space"]

STANDARD_GRAVITY = 9.81  # m/s^2


@dataclass(frozen=True)
class TaskSpace:
    """A selection of twist/wrench rows, and the world gravity that goes with it.

    Attributes
    ----------
    name : str
        ``"spatial"``, ``"planar"`` or ``"planar_translation"``.
    rows : tuple of int
        Indices into ``[vx, vy, vz, wx, wy, wz]``.
    default_gravity : tuple of float
        Gravity acceleration in world axes (m/s^2) for this kind of problem.
    """

    name: str
    rows: tuple[int, ...]
    default_gravity: tuple[float, float, float]

    @property
    def dim(self) -> int:
        """Task dimension m (6, 3 or 2)."""
        return len(self.rows)

    def __post_init__(self):
        object.__setattr__(self, "is_full", len(self.rows) == 6)
        #: whether the task contains angular rows
        object.__setattr__(self, "has_rotation", any(r >= 3 for r in self.rows))
        object.__setattr__(self, "_index", np.array(self.rows))
        object.__setattr__(self, "_square", np.ix_(self.rows, self.rows))

    def select(self, spatial: np.ndarray) -> np.ndarray:
        """Restrict a 6-vector, or the rows of a (6, n) matrix, to the task rows.

        A spatial task returns its argument itself, not a copy.
        """
        return spatial if self.is_full else spatial.take(self._index, axis=0)

    def select_square(self, spatial: np.ndarray) -> np.ndarray:
        """Restrict a (6, 6) matrix to the task rows and columns."""
        return spatial if self.is_full else spatial[self._square]

    def embed(self, task_vector: np.ndarray) -> np.ndarray:
        """Embed a task vector into a 6-vector, zeros elsewhere."""
        if self.is_full:
            return np.asarray(task_vector, dtype=float)
        out = np.zeros(6)
        out[self._index] = task_vector
        return out


SPATIAL = TaskSpace("spatial", (0, 1, 2, 3, 4, 5), (0.0, 0.0, -STANDARD_GRAVITY))
PLANAR = TaskSpace("planar", (0, 1, 5), (0.0, -STANDARD_GRAVITY, 0.0))
PLANAR_TRANSLATION = TaskSpace("planar_translation", (0, 1), (0.0, -STANDARD_GRAVITY, 0.0))

_BY_NAME = {t.name: t for t in (SPATIAL, PLANAR, PLANAR_TRANSLATION)}


def task_space(name: str | TaskSpace) -> TaskSpace:
    """Look up a task space by name (or pass one through)."""
    if isinstance(name, TaskSpace):
        return name
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ParameterError("task space", name, f"one of {sorted(_BY_NAME)}") from None
