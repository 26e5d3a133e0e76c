"""What the world is: robots, the load, grasp geometry and task spaces (immutable models)."""

from coopadapt.model.grasp import (
    grasp_matrix,
    grasp_matrix_pinv,
    grasp_transform,
    internal_force_projector,
)
from coopadapt.model.inspect import inspect_robot
from coopadapt.model.library import (
    BUILTIN_ROBOTS,
    load_robot,
    planar_robot,
    ppp_robot,
    robot_data_path,
)
from coopadapt.model.load import RigidLoad
from coopadapt.model.robot import Robot, UrdfSource
from coopadapt.model.start import find_start
from coopadapt.model.task import PLANAR, PLANAR_TRANSLATION, SPATIAL, TaskSpace, task_space

__all__ = [
    "BUILTIN_ROBOTS",
    "PLANAR",
    "PLANAR_TRANSLATION",
    "SPATIAL",
    "RigidLoad",
    "Robot",
    "UrdfSource",
    "TaskSpace",
    "grasp_matrix",
    "grasp_matrix_pinv",
    "grasp_transform",
    "internal_force_projector",
    "find_start",
    "inspect_robot",
    "load_robot",
    "planar_robot",
    "ppp_robot",
    "robot_data_path",
    "task_space",
]
