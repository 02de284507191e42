"""The errors pathlife raises for bad input. Each message says what to change.

They live at the bottom layer so that every layer (models, problems, solvers, bench)
can raise them without importing upwards.
"""


class PathlifeError(ValueError):
    """Base class of every error pathlife raises on purpose (bad input, never a bug)."""


class ModelError(PathlifeError):
    """A robot file (URDF or TOML) is missing, malformed, or inconsistent."""


class IKError(ModelError):
    """Inverse kinematics did not reach a pose (unreachable, or outside the joint limits)."""


class ProblemError(PathlifeError):
    """A path, motion, cycle time or objective does not make a well-posed problem."""


class SolverOptionError(PathlifeError):
    """An unknown option, or an option value a back-end cannot use."""
