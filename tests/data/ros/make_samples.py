"""Writes the sample trajectories beside this file (run once; the YAMLs are committed).

The motion is the catalog's planar2-swing: q(t) = q0 + b(t / T) (q1 - q0), b(x) = 10 x^3 -
15 x^4 + 6 x^5, q0 = (-1.2, 1.6) rad, q1 = (0.5, -0.3) rad, T = 1.4 s, with its exact
velocities and accelerations.
- planar2_swing_echo.yaml: as `ros2 topic echo --once` prints it: 100 Hz, positions only,
  joint_names in the reverse of the URDF's order (matching is by name), a trailing `---`.
- planar2_moveit.yaml: a moveit_msgs/RobotTrajectory in ROS 1 spelling (secs, nsecs), 15
  unevenly spaced points with velocities and accelerations, as a planner's output is.
"""

from pathlib import Path

import numpy as np
import yaml

HERE = Path(__file__).parent
T_S, Q0, Q1 = 1.4, np.array([-1.2, 1.6]), np.array([0.5, -0.3])


def swing(t):
    x = t / T_S
    b, db, ddb = 10 * x**3 - 15 * x**4 + 6 * x**5, (30 * x**2 - 60 * x**3 + 30 * x**4) / T_S, \
        (60 * x - 180 * x**2 + 120 * x**3) / T_S**2
    d = Q1 - Q0
    return Q0 + np.outer(b, d), np.outer(db, d), np.outer(ddb, d)


def stamp(t, sec, nsec):
    whole, frac = divmod(round(t * 1e9), 1_000_000_000)
    return {sec: int(whole), nsec: int(frac)}


t = np.linspace(0.0, T_S, 141)
q, _, _ = swing(t)
echo = {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}, "joint_names": ["joint_2", "joint_1"],
        "points": [{"positions": [float(q[k, 1]), float(q[k, 0])], "velocities": [], "accelerations": [],
                    "effort": [], "time_from_start": stamp(tk, "sec", "nanosec")} for k, tk in enumerate(t)]}
(HERE / "planar2_swing_echo.yaml").write_text(yaml.safe_dump(echo, sort_keys=False) + "---\n")

t = T_S * (1 - np.cos(np.linspace(0.0, np.pi, 15))) / 2      # denser near the ends, as planners give
q, qd, qdd = swing(t)
moveit = {"joint_trajectory": {
    "header": {"seq": 0, "stamp": {"secs": 0, "nsecs": 0}, "frame_id": "world"}, "joint_names": ["joint_1", "joint_2"],
    "points": [{"positions": q[k].tolist(), "velocities": qd[k].tolist(), "accelerations": qdd[k].tolist(),
                "effort": [], "time_from_start": stamp(tk, "secs", "nsecs")} for k, tk in enumerate(t)]},
    "multi_dof_joint_trajectory": {"header": {"seq": 0, "stamp": {"secs": 0, "nsecs": 0}, "frame_id": ""},
                                   "joint_names": [], "points": []}}
(HERE / "planar2_moveit.yaml").write_text(yaml.safe_dump(moveit, sort_keys=False))
