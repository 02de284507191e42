"""Robot data and dynamics: the RobotModel (URDF + TOML via pinocchio) and reducer life."""

from .errors import IKError, ModelError, PathlifeError, ProblemError
from .reducer import Reducer, life_h
from .robot import JointDrive, RobotModel

__all__ = ["IKError", "JointDrive", "ModelError", "PathlifeError", "ProblemError", "Reducer",
           "RobotModel", "life_h"]
