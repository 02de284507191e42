"""A controller-style linear move in Cartesian space, turned into a JointPath.

Geometry: straight lines between TCP waypoints; each interior corner is replaced by a
quintic Bezier whose first three and last three control points lie on the two lines, so
position, tangent and curvature (zero) are continuous: the path is G2.
Timing (the "original" motion): constant TCP speed along the arc length, with jerk-limited
(S-curve) acceleration and deceleration ramps, so the TCP acceleration is continuous and
the joint trajectory q_o(t) is C2. The tool orientation is fixed along the whole path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from math import comb

import numpy as np
import pinocchio as pin
from scipy.interpolate import PPoly, make_interp_spline

from ..models.errors import IKError, ProblemError
from ..models.robot import RobotModel
from .path import JointPath

#: A turn at a waypoint whose cosine is below this (sharper than about 177 degrees) reverses
#: the path: the blend's curve folds back onto itself, and the TCP would have to stop there.
REVERSAL_COSINE = -0.999

_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(8)


@dataclass(frozen=True)
class LinearMove:
    """A blended polyline TCP move: waypoints (m), fixed tool rotation, speed profile limits."""

    waypoints_m: np.ndarray          # (n_points, 3), tool-frame origin in the base frame
    tool_rotation: np.ndarray        # (3, 3), tool frame axes in the base frame
    speed_m_s: float                 # cruise TCP speed
    accel_m_s2: float                # peak TCP path acceleration of the ramps
    jerk_m_s3: float                 # TCP path jerk of the ramps
    blend_m: float = 0.1             # distance from a corner at which its blend starts


class BlendedPolyline:
    """TCP position as a function of arc length sigma in [0, length_m]."""

    def __init__(self, waypoints_m: np.ndarray, blend_m: float):
        p = np.asarray(waypoints_m, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3 or len(p) < 2:
            raise ProblemError(f"waypoints: need an (n >= 2, 3) array of positions in m, got {p.shape}")
        seg = np.diff(p, axis=0)
        seg_len = np.linalg.norm(seg, axis=1)
        if np.any(seg_len < 1e-9):
            i = int(np.flatnonzero(seg_len < 1e-9)[0])
            raise ProblemError(f"waypoints {i} and {i + 1} coincide; remove one of them")
        if not (math.isfinite(blend_m) and blend_m >= 0.0):
            raise ProblemError(f"blend_m must be a finite length >= 0 in m, got {blend_m!r}")
        unit = seg / seg_len[:, None]
        if len(p) > 2:
            turn = np.einsum("ij,ij->i", unit[:-1], unit[1:])   # cosine of the turn at each interior waypoint
            if blend_m == 0.0:
                i = int(np.argmin(turn)) + 1
                raise ProblemError(f"blend_m = 0: every interior waypoint needs a blend radius > 0 (m), a corner "
                                   f"without one stops the TCP (waypoint {i} turns the most; a waypoint on a "
                                   "straight line can be removed)")
            if np.any(turn < REVERSAL_COSINE):
                i = int(np.flatnonzero(turn < REVERSAL_COSINE)[0]) + 1
                raise ProblemError(f"the path turns back on itself at waypoint {i}, where no blend can turn it; "
                                   "make it two motions, one ending and one starting there at rest")
        if np.any(2 * blend_m > seg_len[1:-1]) or (len(p) > 2 and blend_m > min(seg_len[[0, -1]])):
            raise ProblemError(f"blend_m = {blend_m} m does not fit the segments (lengths "
                               f"{np.round(seg_len, 3).tolist()} m); use a smaller blend")
        self._pieces = []  # (sigma_start, sigma_end, kind, data)
        sigma = 0.0
        start = p[0]
        for i in range(1, len(p) - 1):
            a = p[i] - blend_m * unit[i - 1]
            sigma = self._add_line(sigma, start, a)
            ctrl = np.array([p[i] + f * blend_m * (unit[i] if f > 0 else unit[i - 1])
                             for f in (-1.0, -0.6, -0.2, 0.2, 0.6, 1.0)])
            sigma = self._add_bezier(sigma, ctrl)
            start = p[i] + blend_m * unit[i]
        self.length_m = self._add_line(sigma, start, p[-1])

    def _add_line(self, sigma: float, a: np.ndarray, b: np.ndarray) -> float:
        length = float(np.linalg.norm(b - a))
        if length > 0:
            self._pieces.append((sigma, sigma + length, "line", (a, (b - a) / length)))
        return sigma + length

    def _add_bezier(self, sigma: float, ctrl: np.ndarray) -> float:
        u = np.linspace(0.0, 1.0, 801)
        speed = lambda x: np.linalg.norm(_bezier(ctrl, x, 1), axis=1)  # noqa: E731
        lo, hi = u[:-1], u[1:]
        nodes = 0.5 * (hi - lo)[:, None] * _GAUSS_NODES + 0.5 * (hi + lo)[:, None]
        pieces = 0.5 * (hi - lo) * (speed(nodes.ravel()).reshape(nodes.shape) @ _GAUSS_WEIGHTS)
        arc = np.concatenate([[0.0], np.cumsum(pieces)])
        u_of_arc = make_interp_spline(arc, u, k=5)  # arc-length reparametrisation, C4
        self._pieces.append((sigma, sigma + arc[-1], "bezier", (ctrl, u_of_arc)))
        return sigma + float(arc[-1])

    def position(self, sigma) -> np.ndarray:
        """TCP position (m) at arc lengths sigma (clipped to the path)."""
        sigma = np.clip(np.atleast_1d(np.asarray(sigma, dtype=float)), 0.0, self.length_m)
        out = np.empty((sigma.size, 3))
        for k, (lo, hi, kind, data) in enumerate(self._pieces):
            last = k == len(self._pieces) - 1
            mask = (sigma >= lo) & ((sigma <= hi) if last else (sigma < hi))
            local = sigma[mask] - lo
            if kind == "line":
                out[mask] = data[0] + local[:, None] * data[1]
            else:
                out[mask] = _bezier(data[0], np.clip(data[1](local), 0.0, 1.0), 0)
        return out


def _bezier(ctrl: np.ndarray, u: np.ndarray, derivative: int) -> np.ndarray:
    """Bezier curve (or its derivative) of the control points ctrl (d+1, 3) at u."""
    pts = ctrl
    scale = 1.0
    for _ in range(derivative):
        scale *= len(pts) - 1
        pts = np.diff(pts, axis=0)
    deg = len(pts) - 1
    u = np.asarray(u)[:, None]
    basis = np.stack([comb(deg, i) * u[:, 0] ** i * (1 - u[:, 0]) ** (deg - i) for i in range(deg + 1)], axis=1)
    return scale * basis @ pts


def scurve(length_m: float, speed_m_s: float, accel_m_s2: float, jerk_m_s3: float) -> PPoly:
    """Arc length sigma(t) of a jerk-limited rest-to-rest move over length_m.

    Each ramp: jerk +J, (accel A), jerk -J up to the cruise speed V, then cruise, then the
    mirror image. If the path is too short to reach V, V is lowered until the two ramps
    just meet (no cruise). Returns a PPoly on [0, duration] (cubic pieces, C2).
    """
    for name, value in (("length_m", length_m), ("speed_m_s", speed_m_s),
                        ("accel_m_s2", accel_m_s2), ("jerk_m_s3", jerk_m_s3)):
        if not (np.isfinite(value) and value > 0):
            raise ProblemError(f"S-curve: {name} must be a positive number, got {value!r}")

    def ramp(v):  # (jerk phase, constant-accel phase, ramp distance) to reach speed v
        tj = min(accel_m_s2 / jerk_m_s3, np.sqrt(v / jerk_m_s3))
        ta = max(v / (jerk_m_s3 * tj) - tj, 0.0)
        return tj, ta, 0.5 * v * (2 * tj + ta)

    v = speed_m_s
    if 2 * ramp(v)[2] > length_m:
        lo, hi = 0.0, v
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if 2 * ramp(mid)[2] <= length_m else (lo, mid)
        v = lo
    tj, ta, d_ramp = ramp(v)
    tc = (length_m - 2 * d_ramp) / v
    durations = np.array([tj, ta, tj, tc, tj, ta, tj])
    jerks = jerk_m_s3 * np.array([1, 0, -1, 0, -1, 0, 1], dtype=float)
    keep = durations > 0
    breaks = np.concatenate([[0.0], np.cumsum(durations[keep])])
    jerk = PPoly(jerks[keep][None, :], breaks)
    return jerk.antiderivative(3)


def linear_move_path(robot: RobotModel, move: LinearMove, q_start, *, rate_hz: float = 1000.0) -> JointPath:
    """The JointPath of a LinearMove, sampled at rate_hz and mapped through IK.

    The IK starts from q_start at the first waypoint and is warm-started along the path.
    Raises ProblemError naming the first waypoint (or path stretch) that cannot be reached.
    """
    return JointPath.from_samples(*linear_move_samples(robot, move, q_start, rate_hz=rate_hz), ends="rest")


def linear_move_samples(robot: RobotModel, move: LinearMove, q_start, *,
                        rate_hz: float = 1000.0) -> tuple[np.ndarray, np.ndarray]:
    """(t [s], q [rad]) of a LinearMove at rate_hz: its S-curve timing mapped through IK."""
    rotation = np.asarray(move.tool_rotation, dtype=float)
    if rotation.shape != (3, 3) or not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-9):
        raise ProblemError("tool_rotation must be a 3x3 rotation matrix")
    waypoints = np.asarray(move.waypoints_m, dtype=float)
    _track(robot, rotation, waypoints, q_start,
           lambda i, point: f"waypoint {i} at {np.round(point, 4).tolist()} m is unreachable with the given tool "
                            f"orientation")
    geometry = BlendedPolyline(waypoints, move.blend_m)
    sigma_of_t = scurve(geometry.length_m, move.speed_m_s, move.accel_m_s2, move.jerk_m_s3)
    duration = sigma_of_t.x[-1]
    t = np.linspace(0.0, duration, int(np.ceil(duration * rate_hz)) + 1)
    qs = _track(robot, rotation, geometry.position(sigma_of_t(t)), q_start,
                lambda k, point: f"the path at {np.round(point, 4).tolist()} m (t = {t[k]:.3f} s) is unreachable")
    return t, qs


def motion_cycle_path(robot: RobotModel, moves: list[LinearMove], q_start, *, rate_hz: float = 1000.0) -> JointPath:
    """One JointPath through several rest-to-rest moves, each starting where the last ended (the
    paper's "set of continuous motions"): s runs over the whole cycle in the original timing,
    so a retiming under one cycle time may move time from one move to another. Between moves
    the robot stops (each S-curve ends and starts at rest)."""
    if not moves:
        raise ProblemError("a motion cycle needs at least one move")
    for i in range(1, len(moves)):
        start, end = np.asarray(moves[i].waypoints_m[0]), np.asarray(moves[i - 1].waypoints_m[-1])
        if np.linalg.norm(start - end) > 1e-9:
            raise ProblemError(f"move {i} starts at {np.round(start, 4).tolist()} m, not where move {i - 1} ends "
                               f"({np.round(end, 4).tolist()} m)")
    times, samples, t0, q = [], [], 0.0, np.asarray(q_start, dtype=float)
    for i, move in enumerate(moves):
        t, qs = linear_move_samples(robot, move, q, rate_hz=rate_hz)
        keep = slice(1, None) if i else slice(None)     # the shared rest sample once
        times.append(t[keep] + t0)
        samples.append(qs[keep])
        t0, q = t0 + t[-1], qs[-1]
    return JointPath.from_samples(np.concatenate(times), np.vstack(samples), ends="rest")


def _track(robot: RobotModel, rotation: np.ndarray, points: np.ndarray, q_start, where) -> np.ndarray:
    """IK of every point with the fixed tool rotation, each warm-started from the previous one;
    an unreachable point raises ProblemError with where(index, point) and the IK's reason."""
    qs = np.empty((len(points), robot.n_joints))
    q = np.asarray(q_start, dtype=float)
    for k, point in enumerate(points):
        try:
            q = robot.inverse_kinematics(pin.SE3(rotation, point), q)
        except IKError as exc:
            raise ProblemError(f"{where(k, point)}: {exc}") from None
        qs[k] = q
    return qs
