"""The solver interface shared by every back-end (docs/design.md, the solver interface).

A back-end is a class with a registry name, its default options, a constructor that does
the setup (timed apart: transcription, JIT warm-up, canonicalisation) and a `solve` that
returns a `RawResult`. `pathlife.solvers.solve` wraps it into a `Solution`.
Infeasible and not-converged are statuses, never exceptions; bad input raises. Every
back-end takes the option `time_limit_s` (COMMON_OPTIONS): its solve stops once that much wall
time has passed and returns TIME_LIMIT (`Deadline`).
"""

from __future__ import annotations

import enum
import math
import re
import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol

import numpy as np

from ..models.errors import PathlifeError, SolverOptionError
from ..problems.evaluate import Evaluation, evaluate
from ..problems.problem import Problem
from ..problems.retiming import Retiming


class Status(enum.Enum):
    """One status vocabulary for every back-end."""

    OPTIMAL = "optimal"
    OPTIMAL_INACCURATE = "optimal_inaccurate"  # converged to a looser tolerance than asked
    INFEASIBLE = "infeasible"                  # no timing meets the limits in the cycle time
    MAX_ITER = "max_iter"                      # stopped before convergence
    TIME_LIMIT = "time_limit"                  # stopped at the option time_limit_s, before convergence
    ERROR = "error"                            # the numerical method broke down

    @property
    def success(self) -> bool:
        return self in (Status.OPTIMAL, Status.OPTIMAL_INACCURATE)


class SolverNotFound(PathlifeError, KeyError):
    """No back-end of that name, or it is not installed."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


#: Keys of a nested option table (IPOPT's or Clarabel's own settings) that name a file or a
#: library to load: refused, since a back-end writes nothing outside the job's folder and
#: loads no code a job file names (IPOPT's output_file, option_file_name, hsllib, ...).
_FILE_KEY = re.compile(r"file|lib|path|dir", re.IGNORECASE)


@dataclass(frozen=True)
class Rule:
    """What values one back-end option accepts: its kind ("int", "float", "bool", "str" or
    "table", a dict of a library's own settings), an inclusive range [low, high] for numbers,
    the allowed words for text, `odd` for point counts that need a midpoint (0 too when low is
    0: the time grid's knot-only transcription), and `none` when
    None (the back-end's own choice) is allowed. Declared next to each back-end's defaults;
    solve() checks every option against it before setting a back-end up."""

    kind: str
    low: float | None = None
    high: float | None = None
    above: float | None = None        # an exclusive lower bound (a duration must be > 0)
    choices: tuple[str, ...] = ()
    odd: bool = False
    none: bool = False
    table_of: str = "settings"        # what a table holds, for the message

    def problem(self, value) -> str:
        """Why `value` is not acceptable ('' if it is)."""
        if value is None:
            return "" if self.none else f"needs a value, not None ({self.describe()})"
        if self.kind == "bool":
            return "" if isinstance(value, bool) else f"must be true or false, got {value!r}"
        if self.kind == "table":
            if not isinstance(value, dict):
                return f"must be a dict of {self.table_of}, got {value!r}"
            named = sorted(str(k) for k in value if _FILE_KEY.search(str(k)))
            return (f"may not set {named}: a setting that names a file or library is refused "
                    f"(pathlife writes only into the output folder)") if named else ""
        if self.kind == "str":
            if not isinstance(value, str) or (self.choices and value not in self.choices):
                return f"must be one of {list(self.choices)}, got {value!r}"
            return ""
        whole = isinstance(value, int) and not isinstance(value, bool)
        number = whole or (isinstance(value, float) and math.isfinite(value))
        if (self.kind == "int" and not whole) or not number:
            return f"must be {self.describe()}, got {value!r}"
        if (self.low is not None and value < self.low) or (self.high is not None and value > self.high) \
                or (self.above is not None and not value > self.above) \
                or (self.odd and value % 2 == 0 and not value == self.low == 0):
            return f"must be {self.describe()}, got {value!r}"
        return ""

    def describe(self) -> str:
        odd = ("0 or an odd integer" if self.low == 0 else "an odd integer") if self.odd else "an integer"
        noun = {"int": odd, "float": "a finite number"}.get(self.kind, self.kind)
        bounds = [f">= {self.low:g}" if self.low is not None else "",
                  f"> {self.above:g}" if self.above is not None else "",
                  f"<= {self.high:g}" if self.high is not None else ""]
        return " ".join([noun] + [b for b in bounds if b]) + (" or None" if self.none else "")


def option_problems(rules: dict[str, Rule], options: dict) -> list[str]:
    """One message per option in `options` that its rule refuses ("name: why")."""
    return [f"{name} {why}" for name, value in options.items()
            if name in rules and (why := rules[name].problem(value))]
class TimeLimitReached(Exception):
    """Raised inside a back-end's solve when its Deadline has passed; Backend.solve turns it into
    a TIME_LIMIT result (so every loop can stop where it is, e.g. from SLSQP's callback)."""


#: Seconds of solve between two progress reports (Deadline's `progress`).
PROGRESS_INTERVAL_S = 10.0

#: progress(elapsed solve seconds, iterations so far, what the loop is at) of a long solve.
Progress = Callable[[float, int, str], None]


class Deadline:
    """The wall-clock end of one solve under option time_limit_s (None: no limit), counted from
    the start of Backend.solve (setup is timed apart and not included). The back-end's loop
    `check`s it between its steps and `tick`s it after each iteration with a note of where it
    is: a TIME_LIMIT result says how many iterations ran and where the last one ended, which
    tells a stall (a breach that stays) from a solve still gaining, and `progress`, if given,
    hears the same at most every PROGRESS_INTERVAL_S (at a tick), so a long solve is not
    silent. A solve inside the solve (a time-grid back-end's start, convex's coarse grid)
    runs under a `child`: the same clock, its own count, its notes passed up labelled."""

    def __init__(self, time_limit_s: float | None, progress: Progress | None = None):
        self.time_limit_s = time_limit_s
        self._start = time.perf_counter()
        self.iterations, self.note = 0, ""
        self._progress, self._reported = progress, self._start
        self._parent: Deadline | None = None
        self._label = ""

    def child(self, label: str) -> Deadline:
        """The deadline of a solve run inside this one, named `label` in the notes."""
        inner = Deadline(self.time_limit_s)
        inner._start, inner._parent, inner._label = self._start, self, label
        return inner

    def remaining_s(self) -> float:
        """Seconds left (inf without a limit; 0 once passed)."""
        if self.time_limit_s is None:
            return math.inf
        return max(0.0, self.time_limit_s - (time.perf_counter() - self._start))

    def expired(self) -> bool:
        return self.remaining_s() <= 0.0

    def check(self) -> None:
        """Raise TimeLimitReached once the limit has passed; back-ends call this between steps."""
        if self.expired():
            raise TimeLimitReached

    def tick(self, note: str) -> None:
        """One iteration of the back-end's loop done, ending at `note` (its objective, breach)."""
        self.iterations += 1
        self._noted(note)

    def _noted(self, note: str) -> None:
        self.note = note
        if self._parent is not None:
            self._parent._noted(f"{self._label}: {note}")
            return
        now = time.perf_counter()
        if self._progress is not None and now - self._reported >= PROGRESS_INTERVAL_S:
            self._reported = now
            self._progress(now - self._start, self.iterations, note)

    def message(self) -> str:
        last = f"; the last ended at {self.note}" if self.note else ""
        return (f"stopped at the time limit time_limit_s = {self.time_limit_s:g} s after "
                f"{time.perf_counter() - self._start:.2f} s of solve and {self.iterations} "
                f"iteration{'' if self.iterations == 1 else 's'}{last}, "
                f"before convergence; the original timing is kept (raise time_limit_s if the iterations "
                f"were still gaining)")


#: Options every back-end takes, added to each one's default_options and option_rules:
#: time_limit_s, seconds of solve (setup not counted), None for no limit.
COMMON_OPTIONS: dict[str, Any] = {"time_limit_s": None}
COMMON_RULES: dict[str, Rule] = {"time_limit_s": Rule("float", above=0.0, none=True)}


@dataclass(frozen=True)
class IterationRecord:
    """One row of a solver's history: its own objective and its own max constraint violation."""

    objective: float
    max_violation: float


class InnerSolve(Protocol):
    """A back-end's last call of its inner solver, ready to be repeated alone: what its solve
    would cost with nothing around that call (the bench's floor_s, bench/runner.py)."""

    def time_alone_s(self) -> float:
        """Wall seconds of one repeat of that call, the inner solver's own set-up included."""


@dataclass(frozen=True)
class RawResult:
    """What a back-end's solve returns; `retiming` is None unless the status is a success.
    The typed fields after `history` are contracts other layers read; `extras` holds free
    diagnostics only (nothing outside the back-end relies on them)."""

    status: Status
    retiming: Retiming | None
    objective: float | None = None
    nit: int = 0
    message: str = ""
    history: tuple[IterationRecord, ...] = ()
    extras: dict[str, Any] = field(default_factory=dict)
    #: The NLP's final iterate (scaled variables x, time-grid back-ends): refinement goes on from it.
    x: np.ndarray | None = field(default=None, repr=False, compare=False)
    #: The timing of the last iterate when the status is no success (None if there is none).
    last_retiming: Retiming | None = field(default=None, repr=False, compare=False)
    #: Refinement rounds a refining back-end ran (after them its result passed the dense check,
    #: or at MAX_ITER still did not).
    refine_rounds: int | None = None
    #: Where a time-grid back-end started: "original", "dp" or "convex" (solvers/_start.py).
    start: str | None = None
    #: The last inner solve (convex: Clarabel on its final conic data), to be timed alone.
    floor_solve: InnerSolve | None = field(default=None, repr=False, compare=False)


@dataclass(frozen=True)
class Solution:
    """A back-end's answer. The retiming is the optimum on success, else the original timing
    (never a worse or infeasible one passed off as a result). `objective` is the solver's own
    number, a diagnostic only: judge the retiming with `evaluate()`. solve() judged it at 1 kHz
    before returning it, and keeps that judgement and the original timing's (`evaluate()` and
    `evaluate_original()` at 1 kHz return them instead of evaluating again)."""

    solver: str
    K: int                 # the grid size it was solved on
    status: Status
    retiming: Retiming
    objective: float | None
    nit: int
    setup_s: float
    solve_s: float
    solve_cpu_s: float
    message: str
    history: tuple[IterationRecord, ...]
    extras: dict[str, Any]
    problem: Problem = field(repr=False)
    evaluation: Evaluation | None = field(default=None, repr=False, compare=False)
    original_evaluation: Evaluation | None = field(default=None, repr=False, compare=False)
    #: As in RawResult: the last iterate's timing after a failure, the refinement rounds, the
    #: start, the last inner solve.
    last_retiming: Retiming | None = field(default=None, repr=False, compare=False)
    refine_rounds: int | None = None
    start: str | None = None
    floor_solve: InnerSolve | None = field(default=None, repr=False, compare=False)

    @property
    def success(self) -> bool:
        return self.status.success

    def evaluate(self, rate_hz: float = 1000.0) -> Evaluation:
        """The common evaluator on this retiming (the only judge)."""
        if self.evaluation is not None and rate_hz == self.evaluation.rate_hz:
            return self.evaluation
        return evaluate(self.problem, self.retiming, rate_hz=rate_hz)

    def evaluate_original(self, rate_hz: float = 1000.0) -> Evaluation:
        """The common evaluator on the problem's original timing."""
        if self.original_evaluation is not None and rate_hz == self.original_evaluation.rate_hz:
            return self.original_evaluation
        return evaluate(self.problem, self.problem.original_retiming(), rate_hz=rate_hz)

    def is_optimal(self, rate_hz: float = 1000.0) -> bool:
        """Success status and the retiming passes the evaluator's limit checks."""
        return self.success and self.evaluate(rate_hz).feasible


class Backend(ABC):
    """One back-end. Subclasses set the class attributes and implement __init__/solve."""

    name: ClassVar[str]
    description: ClassVar[str]
    transcription: ClassVar[str]          # "s grid" or "time grid"
    #: Whether the back-end can impose joint jerk limits (an s grid whose sdd is piecewise
    #: constant has an unbounded jerk at its nodes and cannot).
    imposes_jerk_limits: ClassVar[bool] = True
    #: Whether the back-end can impose drive-torque-rate limits (RobotModel.torque_rate_max_nm_s);
    #: solve() refuses such a robot for one that cannot rather than return a timing that breaks them.
    imposes_torque_rate_limits: ClassVar[bool] = False
    #: Why a back-end cannot impose jerk or torque-rate limits (one clause, for solve()'s refusal).
    rate_limit_refusal: ClassVar[str] = ""
    #: The problem objectives the back-end optimises (Problem.objective); solve() refuses others.
    objectives: ClassVar[tuple[str, ...]] = ("worst",)
    default_options: ClassVar[dict[str, Any]] = {}
    #: The rule of every option in default_options (what values it accepts).
    option_rules: ClassVar[dict[str, Rule]] = {}

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        cls.default_options = {**cls.default_options, **COMMON_OPTIONS}
        cls.option_rules = {**cls.option_rules, **COMMON_RULES}

    @classmethod
    def availability(cls) -> tuple[bool, str]:
        """(available, reason); override when a back-end needs an optional package."""
        return True, ""

    @classmethod
    def supports(cls, problem: Problem) -> str:
        """Why this back-end cannot solve `problem` as posed ('' if it can), from its capability
        attributes: the objective it optimises and the limits it can impose. solve() refuses such
        a problem before any set-up; the CLI lists what each back-end imposes from the same
        attributes."""
        if problem.objective not in cls.objectives:
            return f"optimises objective {' or '.join(repr(o) for o in cls.objectives)} only, not {problem.objective!r}"
        why = f" ({cls.rate_limit_refusal})" if cls.rate_limit_refusal else ""
        unmet = cls.unimposed_rate_limits(problem)
        if "jerk" in unmet:
            return f"cannot impose the robot's jerk limits{why or ' on its ' + cls.transcription}"
        if "torque-rate" in unmet:
            return f"cannot impose the robot's torque-rate limits (torque_rate_max_nm_s){why}"
        return ""

    @classmethod
    def unimposed_rate_limits(cls, problem: Problem) -> list[str]:
        """The kinds of rate limit ("jerk", "torque-rate") the problem's robot has and this
        back-end cannot impose (its capability attributes), in that order."""
        robot = problem.robot
        kinds = (("jerk", robot.has_jerk_limits, cls.imposes_jerk_limits),
                 ("torque-rate", robot.has_torque_rate_limits, cls.imposes_torque_rate_limits))
        return [kind for kind, has, imposed in kinds if has and not imposed]

    @classmethod
    def validate_options(cls, options: dict) -> None:
        """Raise SolverOptionError unless every option is one of default_options, with a value
        its rule accepts (option_rules). The one check of option names and values: the
        constructor runs it, and a batch runs it on its jobs before it sets any up."""
        unknown = sorted(set(options) - set(cls.default_options))
        if unknown:
            raise SolverOptionError(f"solver {cls.name!r} has no option(s) {unknown}; "
                                    f"its options: {sorted(cls.default_options) or 'none'}")
        refused = option_problems(cls.option_rules, options)
        if refused:
            raise SolverOptionError(f"solver {cls.name!r}: option {'; '.join(refused)}")

    def __init__(self, problem: Problem, K: int, **options):
        """options: any of default_options (the others take their defaults); validate_options
        refuses the rest."""
        self.validate_options(options)
        self.problem, self.K, self.options = problem, K, {**self.default_options, **options}
        self.deadline = Deadline(None)

    def solve(self, x0: Retiming | None = None, deadline: Deadline | None = None,
              progress: Progress | None = None) -> RawResult:
        """Solve from x0 (None: the back-end's default start). Each call starts from the set-up
        state (what a solve adds for itself, e.g. refinement points, it drops again): the same
        back-end solved twice gives the same result. Past time_limit_s the solve stops with
        TIME_LIMIT and no retiming (self.deadline, checked by the back-end's loops), its nit
        the iterations its loop ran; `deadline` instead is an outer solve's child (the
        time-grid back-ends' start). `progress` hears a long solve (Deadline; with `deadline`
        given, the outer solve's progress hears it)."""
        self.deadline = deadline or Deadline(self.options["time_limit_s"], progress)
        try:
            return self._solve(x0)
        except TimeLimitReached:
            return RawResult(Status.TIME_LIMIT, None, nit=self.deadline.iterations, message=self.deadline.message())

    @abstractmethod
    def _solve(self, x0: Retiming | None) -> RawResult:
        """The back-end's solve (see solve); it calls self.deadline.check() between iterations."""
