"""The shared problem definition: path, problem, projected dynamics, retiming, the evaluator."""

from .catalog import CATALOG, available_problems, load_problem
from .evaluate import Evaluation, evaluate
from .path import JointPath
from .problem import OBJECTIVES, PathCoefficients, Problem, ProjectedDynamics
from .retiming import Retiming

__all__ = ["CATALOG", "OBJECTIVES", "Evaluation", "JointPath", "PathCoefficients", "Problem",
           "ProjectedDynamics", "Retiming", "available_problems", "evaluate", "load_problem"]
