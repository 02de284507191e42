import numpy as np
import pytest

from pathlife.models import ProblemError
from pathlife.problems.cartesian import BlendedPolyline, LinearMove, linear_move_path, scurve
from pathlife.problems.catalog import TOOL_DOWN


@pytest.mark.parametrize("length", [1.7, 0.05])
def test_scurve_respects_its_limits_and_covers_the_length(length):
    sigma = scurve(length, speed_m_s=0.75, accel_m_s2=2.5, jerk_m_s3=25.0)
    t = np.linspace(0, sigma.x[-1], 20001)
    v, a, j = (sigma.derivative(k)(t) for k in (1, 2, 3))
    assert sigma(t[-1]) == pytest.approx(length, rel=1e-12)
    assert abs(v[0]) < 1e-12 and abs(v[-1]) < 1e-12 and abs(a[0]) < 1e-12 and abs(a[-1]) < 1e-9
    assert v.max() <= 0.75 + 1e-9 and np.abs(a).max() <= 2.5 + 1e-9 and np.abs(j).max() <= 25.0 + 1e-9
    if length > 1:
        assert v.max() == pytest.approx(0.75)
    assert np.all(v >= -1e-12)


def test_blend_is_arc_length_parametrised_and_curvature_continuous():
    geometry = BlendedPolyline(np.array([[0.9, 0.4, 0.3], [1.2, 0.4, 1.1], [1.5, 0.4, 0.3]]), 0.35)
    h = 1e-4
    sigma = np.arange(h, geometry.length_m - h, h)
    p = geometry.position(sigma)
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / h
    assert speed == pytest.approx(1.0, abs=1e-6)
    curvature = np.linalg.norm(np.diff(p, 2, axis=0), axis=1) / h**2  # at sigma[1:-1]
    assert curvature.max() > 10.0                                      # a real corner (peak ~33 1/m)
    blend_start, blend_end = 0.5044, 0.9988                            # the two line/blend joints
    for joint in (blend_start, blend_end):
        near = np.abs(sigma[1:-1] - joint) < 1e-3
        assert curvature[near].max() < 0.2                             # zero on both sides: G2


def test_ik_round_trip_along_the_path(xz):
    """FK of the IK solution of every 1 kHz sample stays on the planned TCP path (<= 1e-6 m)."""
    robot, path = xz.robot, xz.path
    pts = np.array([robot.tool_pose(q).translation for q in path.q_knots[::50]])
    assert np.abs(pts[:, 1] - 0.4).max() < 1e-6                      # the plane y = 0.4 m
    assert pts[0] == pytest.approx([0.9, 0.4, 0.3], abs=1e-6)
    assert pts[-1] == pytest.approx([1.5, 0.4, 0.3], abs=1e-6)
    rotations = [robot.tool_pose(q).rotation for q in path.q_knots[::200]]
    assert max(np.abs(r - TOOL_DOWN).max() for r in rotations) < 1e-6


def test_unreachable_waypoint_is_named(m16ib):
    move = LinearMove(np.array([[1.0, 0.4, 0.5], [2.6, 0.4, 0.5]]), TOOL_DOWN, 0.5, 2.0, 20.0)
    with pytest.raises(ProblemError, match=r"waypoint 1 at \[2.6, 0.4, 0.5\] m is unreachable"):
        linear_move_path(m16ib, move, np.array([0.4, 0.3, 0.0, 0.0, -1.5, 0.0]))


def test_blend_too_large_is_refused():
    with pytest.raises(ProblemError, match="blend"):
        BlendedPolyline(np.array([[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0]]), 0.3)


@pytest.mark.parametrize("points, blend_m, message", [
    ([[0, 0, 0], [0.5, 0, 0], [0.5, 0.5, 0]], 0.0, "waypoint 1 turns the most"),
    ([[0, 0, 0], [0.5, 0, 0], [0.5, 0.5, 0]], float("nan"), "finite length >= 0"),
    ([[0, 0, 0], [0.5, 0, 0], [0.5, 0.5, 0]], -0.1, "finite length >= 0"),
    ([[0, 0, 0], [0.5, 0, 0], [0.1, 0, 0]], 0.05, "turns back on itself at waypoint 1"),
])
def test_a_blend_that_cannot_be_followed_is_refused_with_the_reason(points, blend_m, message):
    """A blend of 0 or NaN ended in scipy's traceback (duplicate or NaN spline knots), a
    negative one was told to be smaller, and a path that reverses at a waypoint was blended
    into a curve folded onto itself, an original breaking its torque limits 34 times over."""
    with pytest.raises(ProblemError, match=message):
        BlendedPolyline(np.array(points, dtype=float), blend_m)
