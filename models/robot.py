"""RobotModel: a URDF (kinematics, inertials) plus a TOML (drives, reducers, limits), via pinocchio.

Two torques per joint, kept apart on purpose (docs/design.md, notation):
    tau_out = rnea(q, qd, qdd)                 reducer output torque, links + payload [N m]
    tau_drv = tau_out + N^2 J_rotor qdd + fc sign(qd) + fv qd      drive torque [N m]
Reducer life uses tau_out; the torque limit |tau_drv| <= torque_max_nm applies to tau_drv.
With zero rotor inertia and zero friction the two coincide (the paper's single u).
Speed limit: |qd| <= min(motor_max_rpm / gear_ratio, reducer_max_rpm), converted to rad/s.
Optional per joint: |qdd| <= accel_max_rad_s2, |dqdd/dt| <= jerk_max_rad_s3 and
|d tau_drv/dt| <= torque_rate_max_nm_s (what the drive and the reducer feel) (inf: none).
"""

from __future__ import annotations

import dataclasses
import math
import os
import string
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from . import schema
from .errors import IKError, ModelError
from .reducer import Reducer
from .sizes import checked_file
from .urdf import driven_model, frame_id, read_urdf

RPM_TO_RAD_S = 2.0 * math.pi / 60.0
#: Robots shipped with pathlife: the paper's FANUC M-16iB and a 2-link planar test arm.
EMBEDDED_ROBOTS = ("m16ib", "planar2")


@dataclass(frozen=True)
class JointDrive:
    """The drive train of one joint: motor, gear, reducer, friction (joint side)."""

    name: str
    torque_max_nm: float
    motor_max_rpm: float
    gear_ratio: float
    rotor_inertia_kgm2: float
    coulomb_friction_nm: float
    viscous_friction_nm_s_per_rad: float
    reducer_max_rpm: float | None = None
    reducer: Reducer | None = None
    accel_max_rad_s2: float | None = None
    jerk_max_rad_s3: float | None = None
    torque_rate_max_nm_s: float | None = None

    @property
    def speed_max_rad_s(self) -> float:
        rpm = self.motor_max_rpm / self.gear_ratio
        if self.reducer_max_rpm is not None:
            rpm = min(rpm, self.reducer_max_rpm)
        return rpm * RPM_TO_RAD_S

    @property
    def reflected_inertia_kgm2(self) -> float:
        """Rotor inertia seen at the joint: gear_ratio^2 * rotor_inertia."""
        return self.gear_ratio ** 2 * self.rotor_inertia_kgm2


def _number(table: dict, key: str, where: str, unit: str, *, positive: bool = True,
            required: bool = True, signed: bool = False) -> float | None:
    """table[key] as a float: finite, > 0 (positive), >= 0 (not positive) or any sign (signed)."""
    if key not in table:
        if required:
            raise ModelError(f"{where}: missing field '{key}' (a number in {unit})")
        return None
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ModelError(f"{where}: field '{key}' must be a finite number in {unit}, got {value!r}")
    if not signed and ((value <= 0) if positive else (value < 0)):
        raise ModelError(f"{where}: field '{key}' must be {'> 0' if positive else '>= 0'} ({unit}), got {value!r}")
    return float(value)


def _reducer_from_table(table: dict, where: str) -> Reducer:
    """A [joint.reducer]: life_lambda given, or computed from a datasheet rating (rated_torque_nm,
    rated_speed_rpm at the output, rated_life_h: lambda = life x speed (rad/s) x torque^c), not both."""
    rating_keys = ("rated_torque_nm", "rated_speed_rpm", "rated_life_h")
    given = [key for key in rating_keys if key in table]
    exponent = _number(table, "life_exponent", where, "1 (10/3 for RV reducers)")
    model = schema.text(table, "model", where, "free text", required=False) or ""
    if "life_lambda" in table and given:
        raise ModelError(f"{where}: give life_lambda or the rating ({', '.join(rating_keys)}), not both")
    if not given:
        return Reducer(_number(table, "life_lambda", where, "h*(rad/s)*(N m)^c"), exponent, model)
    missing = [key for key in rating_keys if key not in table]
    if missing:
        raise ModelError(f"{where}: a rating needs {', '.join(rating_keys)}; missing {', '.join(missing)} "
                         f"(or give life_lambda instead)")
    return Reducer.from_rating(_number(table, "rated_torque_nm", where, "N m at the output"),
                               _number(table, "rated_life_h", where, "h"),
                               _number(table, "rated_speed_rpm", where, "rpm at the output") * RPM_TO_RAD_S,
                               exponent, model)


def _drive_from_table(table, where: str) -> JointDrive:
    table = schema.table(table, where, "each [[joint]]")
    name = schema.text(table, "name", where, "the URDF joint name")
    where = f"{where} ('{name}')"
    schema.known_keys(table, schema.JOINT_KEYS, where)
    reducer = None
    if "reducer" in table:
        rt = schema.table(table["reducer"], where, "[joint.reducer]")
        where_reducer = where + " [joint.reducer]"
        schema.known_keys(rt, schema.REDUCER_KEYS, where_reducer)
        reducer = _reducer_from_table(rt, where_reducer)
    return JointDrive(
        name=name,
        torque_max_nm=_number(table, "torque_max_nm", where, "N m"),
        motor_max_rpm=_number(table, "motor_max_rpm", where, "rpm at the motor"),
        gear_ratio=_number(table, "gear_ratio", where, "motor turns per joint turn"),
        rotor_inertia_kgm2=_number(table, "rotor_inertia_kgm2", where, "kg m^2", positive=False),
        coulomb_friction_nm=_number(table, "coulomb_friction_nm", where, "N m", positive=False),
        viscous_friction_nm_s_per_rad=_number(table, "viscous_friction_nm_s_per_rad", where,
                                              "N m s/rad", positive=False),
        reducer_max_rpm=_number(table, "reducer_max_rpm", where, "rpm at the joint", required=False),
        reducer=reducer,
        accel_max_rad_s2=_number(table, "accel_max_rad_s2", where, "rad/s^2", required=False),
        jerk_max_rad_s3=_number(table, "jerk_max_rad_s3", where, "rad/s^3", required=False),
        torque_rate_max_nm_s=_number(table, "torque_rate_max_nm_s", where, "N m/s (drive torque)",
                                     required=False))


def _vector(table: dict, key: str, where: str, unit: str, size: int, default: list[float]) -> np.ndarray:
    value = table.get(key, default)
    if (not isinstance(value, list) or len(value) != size
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)):
        raise ModelError(f"{where}: field '{key}' must be a list of {size} finite numbers in {unit}, got {value!r}")
    return np.array(value, dtype=float)


def _attach_payload(model: pin.Model, table: dict, where: str, default_frame: str) -> None:
    """Add a [payload] (rigid body) to the link that carries its frame, in place:
    mass_kg, com_m (in the frame, default its origin), inertia_kgm2 = [ixx, iyy, izz, ixy, ixz, iyz]
    about the COM in frame axes (default 0: a point mass), frame (default the tool frame)."""
    table = schema.table(table, where, "[payload]")
    schema.known_keys(table, schema.PAYLOAD_KEYS, where)
    frame = schema.text(table, "frame", where, "a frame of the URDF", required=False) or default_frame
    if not model.existFrame(frame):
        raise ModelError(f"{where}: field 'frame' must name a frame of the URDF, got {frame!r}")
    mass = _number(table, "mass_kg", where, "kg")
    com = _vector(table, "com_m", where, "m (x, y, z in the payload frame)", 3, [0.0, 0.0, 0.0])
    ixx, iyy, izz, ixy, ixz, iyz = _vector(table, "inertia_kgm2", where,
                                           "kg m^2 (ixx, iyy, izz, ixy, ixz, iyz about the COM)", 6, [0.0] * 6)
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    if np.linalg.eigvalsh(inertia).min() < -1e-12:
        raise ModelError(f"{where}: field 'inertia_kgm2' is not positive semi-definite")
    placed = model.frames[frame_id(model, frame)]
    model.appendBodyToJoint(placed.parentJoint, pin.Inertia(mass, com, inertia), placed.placement)


def _urdf_path(toml_path: Path, urdf: str) -> Path:
    """The URDF a TOML names: $VAR / ${VAR} (environment variables, e.g. the folder of an
    installed robot-description package) and ~ expanded; a relative path is relative to the TOML."""
    try:
        expanded = string.Template(urdf).substitute(os.environ)
    except KeyError as exc:
        raise ModelError(f"{toml_path}: [robot] urdf = '{urdf}' uses the environment variable {exc.args[0]}, "
                         f"which is not set") from None
    except ValueError:
        raise ModelError(f"{toml_path}: [robot] urdf = '{urdf}': a '$' must start $NAME or ${{NAME}} "
                         f"(write $$ for a literal $)") from None
    urdf_path = toml_path.parent / Path(expanded).expanduser()
    if not urdf_path.exists():          # a folder or device: checked_file names it on load
        raise ModelError(f"{toml_path}: [robot] urdf = '{urdf}' not found at {urdf_path}")
    return urdf_path


def urdf_named_by(toml_path: Path) -> Path:
    """The URDF file a robot TOML's [robot] urdf names, resolved as on load (for those that
    fingerprint a robot's files: a batch job's key)."""
    robot = schema.read(toml_path).get("robot")
    if not isinstance(robot, dict) or not isinstance(robot.get("urdf"), str):
        raise ModelError(f"{toml_path}: [robot] urdf (a string) is missing")
    return _urdf_path(toml_path, robot["urdf"])


class RobotModel:
    """A serial robot: pinocchio model (no armature, no friction) plus per-joint drive data.

    Array arguments are (n_joints,) for one state or (n_samples, n_joints) for many.
    """

    def __init__(self, model: pin.Model, drives: list[JointDrive], tool_frame: str, name: str = "",
                 source: str = "", locked: dict[str, tuple[float, str]] | None = None):
        """`source` says where the robot came from (its TOML's path, or "embedded ..."): every
        verdict names it. `locked`: the URDF joints held still, {name: (position, unit)}."""
        where = source or name or "robot"   # errors name the file the user can fix
        if model.nq != model.nv:
            raise ModelError(f"{where}: the model has {model.nq} position coordinates for {model.nv} "
                             f"joint speeds (a continuous joint read by pinocchio as cos, sin?); load the URDF "
                             f"with RobotModel.from_toml, which reads continuous joints as one angle")
        if len(drives) != model.nq:
            raise ModelError(f"{where}: the model has {model.nq} joints but the drive data "
                             f"lists {len(drives)}; give one [[joint]] table per driven joint")
        urdf_names = [model.names[i] for i in range(1, model.njoints)]
        for drive, urdf_name in zip(drives, urdf_names, strict=True):
            if drive.name != urdf_name:
                raise ModelError(f"{where}: joint '{drive.name}' does not match the URDF's "
                                 f"joint '{urdf_name}' in that position (order must follow the URDF)")
        if not model.existFrame(tool_frame):
            raise ModelError(f"{where}: tool frame '{tool_frame}' is not a frame of the URDF")
        model.armature[:] = 0.0  # tau_out is link-side: reflected inertia is added in tau_drv only
        self.model = model
        self.data = model.createData()
        self.name = name
        self.source = source
        self.locked = dict(locked or {})
        self.drives = tuple(drives)
        self.tool_frame = tool_frame
        self.tool_frame_id = frame_id(model, tool_frame)
        self.joint_names = tuple(urdf_names)
        self.q_lower = np.array(model.lowerPositionLimit, dtype=float)
        self.q_upper = np.array(model.upperPositionLimit, dtype=float)
        self.torque_max_nm = np.array([d.torque_max_nm for d in drives])
        self.speed_max_rad_s = np.array([d.speed_max_rad_s for d in drives])
        # optional limits: inf where a joint has none
        self.accel_max_rad_s2 = np.array([d.accel_max_rad_s2 or np.inf for d in drives])
        self.jerk_max_rad_s3 = np.array([d.jerk_max_rad_s3 or np.inf for d in drives])
        self.torque_rate_max_nm_s = np.array([d.torque_rate_max_nm_s or np.inf for d in drives])
        self.reflected_inertia_kgm2 = np.array([d.reflected_inertia_kgm2 for d in drives])
        self.coulomb_friction_nm = np.array([d.coulomb_friction_nm for d in drives])
        self.viscous_friction_nm_s_per_rad = np.array([d.viscous_friction_nm_s_per_rad for d in drives])
        self.reducers = tuple(d.reducer for d in drives)
        self.life_joints = tuple(i for i, r in enumerate(self.reducers) if r is not None)

    # --- loading -------------------------------------------------------------------------
    @classmethod
    def from_toml(cls, toml_path: str | Path) -> RobotModel:
        """Load a robot from a TOML file that names its URDF (relative to the TOML, environment
        variables expanded) and the joints it drives; the URDF's other movable joints are locked
        (models/urdf.py). Every key is checked against the schema (models/schema.py,
        models/README.md)."""
        toml_path = Path(toml_path)
        spec = schema.read(toml_path)
        schema.refuse_placeholders(spec, str(toml_path))
        schema.known_keys(spec, schema.TOP_KEYS, f"{toml_path} (top level)")
        if "robot" not in spec:
            raise ModelError(f"{toml_path}: no [robot] table (urdf, tool_frame, name)")
        robot = schema.table(spec["robot"], str(toml_path), "[robot]")
        schema.known_keys(robot, schema.ROBOT_KEYS, f"{toml_path} [robot]")
        urdf = schema.text(robot, "urdf", f"{toml_path} [robot]", "the URDF's path")
        tool_frame = schema.text(robot, "tool_frame", f"{toml_path} [robot]", "a frame of the URDF, the TCP")
        name = schema.text(robot, "name", f"{toml_path} [robot]", "free text", required=False) or toml_path.stem
        model = read_urdf(checked_file(_urdf_path(toml_path, urdf), "URDF", "URDF"))
        joints = spec.get("joint")
        if not isinstance(joints, list) or not joints:
            got = f"; got joint = {joints!r} (write [[joint]], two brackets, once per joint)" if joints else ""
            raise ModelError(f"{toml_path}: no [[joint]] tables (one per driven URDF joint, in URDF order){got}")
        drives = [_drive_from_table(t, f"{toml_path} [[joint]] #{i + 1}") for i, t in enumerate(joints)]
        locked = schema.table(spec.get("locked", {}), str(toml_path), "[locked]")
        locked = {joint: _number(locked, joint, f"{toml_path} [locked]", "rad, or m for a prismatic joint",
                                 positive=False, signed=True) for joint in locked}
        model, locked = driven_model(model, [d.name for d in drives], locked, tool_frame, str(toml_path))
        if "payload" in spec:
            _attach_payload(model, spec["payload"], f"{toml_path} [payload]", tool_frame)
        return cls(model, drives, tool_frame, name, source=str(toml_path), locked=locked)

    @classmethod
    def embedded(cls, name: str) -> RobotModel:
        """A robot shipped in models/<name>/<name>.toml: "m16ib" or "planar2"."""
        if name not in EMBEDDED_ROBOTS:
            raise ModelError(f"no embedded robot {name!r}; embedded: {', '.join(EMBEDDED_ROBOTS)}")
        with resources.as_file(resources.files(__package__) / name / f"{name}.toml") as path:
            robot = cls.from_toml(path)
        robot.source = f"embedded {name}"
        return robot

    @classmethod
    def m16ib(cls) -> RobotModel:
        """The embedded FANUC M-16iB/20 (estimated inertials, see models/m16ib/README.md)."""
        return cls.embedded("m16ib")

    def without_drive_losses(self) -> RobotModel:
        """The same robot with zero rotor inertia and friction: tau_drv == tau_out (the paper's u)."""
        drives = [dataclasses.replace(d, rotor_inertia_kgm2=0.0, coulomb_friction_nm=0.0,
                                      viscous_friction_nm_s_per_rad=0.0) for d in self.drives]
        return RobotModel(self.model.copy(), drives, self.tool_frame, self.name + " (no drive losses)",
                          self.source, self.locked)

    @property
    def n_joints(self) -> int:
        return self.model.nq

    @property
    def has_accel_limits(self) -> bool:
        return bool(np.isfinite(self.accel_max_rad_s2).any())

    @property
    def has_jerk_limits(self) -> bool:
        return bool(np.isfinite(self.jerk_max_rad_s3).any())

    @property
    def has_torque_rate_limits(self) -> bool:
        return bool(np.isfinite(self.torque_rate_max_nm_s).any())

    def with_limits(self, accel_max_rad_s2=None, jerk_max_rad_s3=None, torque_rate_max_nm_s=None) -> RobotModel:
        """The same robot with these per-joint acceleration, jerk and drive-torque-rate limits
        (sequences of n numbers, None entries for no limit; None leaves that kind as it is)."""
        drives = list(self.drives)
        for field, values in (("accel_max_rad_s2", accel_max_rad_s2), ("jerk_max_rad_s3", jerk_max_rad_s3),
                              ("torque_rate_max_nm_s", torque_rate_max_nm_s)):
            if values is not None:
                if len(values) != self.n_joints:
                    raise ModelError(f"{field}: give {self.n_joints} values (one per joint), got {len(values)}")
                if any(v is not None and not v > 0 for v in values):
                    raise ModelError(f"{field}: every limit must be > 0 (None for no limit), got {list(values)}")
                drives = [dataclasses.replace(d, **{field: v}) for d, v in zip(drives, values, strict=True)]
        return RobotModel(self.model.copy(), drives, self.tool_frame, self.name, self.source, self.locked)

    # --- dynamics ------------------------------------------------------------------------
    def rnea(self, q, v, a) -> np.ndarray:
        """pinocchio RNEA row by row: M(q) a + C(q, v) v + g(q) [N m]; broadcast over samples."""
        q, v, a = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (q, v, a)))
        if q.ndim == 1:
            return np.array(pin.rnea(self.model, self.data, q, v, a))
        out = np.empty(q.shape)
        for k in range(q.shape[0]):
            out[k] = pin.rnea(self.model, self.data, q[k], v[k], a[k])
        return out

    def gravity_nm(self, q) -> np.ndarray:
        zero = np.zeros_like(np.asarray(q, dtype=float))
        return self.rnea(q, zero, zero)

    def tau_out(self, q, qd, qdd) -> np.ndarray:
        """Reducer output torque: link-side inverse dynamics, no armature, no friction [N m]."""
        return self.rnea(q, qd, qdd)

    def drive_losses_nm(self, qd, qdd) -> np.ndarray:
        """tau_drv - tau_out = N^2 J_rotor qdd + fc sign(qd) + fv qd [N m]."""
        qd, qdd = np.asarray(qd, dtype=float), np.asarray(qdd, dtype=float)
        return (self.reflected_inertia_kgm2 * qdd + self.coulomb_friction_nm * np.sign(qd)
                + self.viscous_friction_nm_s_per_rad * qd)

    def tau_drv(self, q, qd, qdd) -> np.ndarray:
        """Drive torque, the one the torque limit applies to [N m]."""
        return self.tau_out(q, qd, qdd) + self.drive_losses_nm(qd, qdd)

    # --- kinematics ----------------------------------------------------------------------
    def tool_pose(self, q) -> pin.SE3:
        """Pose of the tool frame in the base frame (positions in m)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return pin.SE3(self.data.oMf[self.tool_frame_id])

    def inverse_kinematics(self, target: pin.SE3, q_init, *, tol: float = 1e-10,
                           max_iter: int = 500, damping: float = 1e-6) -> np.ndarray:
        """Damped least squares on the 6-D pose error log6(oMtool^-1 target), LOCAL frame.

        Converged when the error norm is below tol (m and rad). Raises IKError if it does not
        converge (unreachable pose) or if the solution leaves the URDF's joint limits.
        """
        q = np.array(q_init, dtype=float)
        err_norm = math.inf
        for _ in range(max_iter):
            pose = self.tool_pose(q)
            err = pin.log6(pose.actInv(target)).vector
            err_norm = float(np.linalg.norm(err))
            if err_norm < tol:
                break
            jac = pin.computeFrameJacobian(self.model, self.data, q, self.tool_frame_id, pin.LOCAL)
            step = jac.T @ np.linalg.solve(jac @ jac.T + damping * np.eye(6), err)
            step_norm = np.linalg.norm(step)
            if step_norm > 0.5:
                step *= 0.5 / step_norm
            q = pin.integrate(self.model, q, step)
        else:
            raise IKError(f"inverse kinematics did not converge (pose error {err_norm:.2e} after "
                          f"{max_iter} iterations): the pose is probably out of reach")
        outside = np.flatnonzero((q < self.q_lower - 1e-9) | (q > self.q_upper + 1e-9))
        if outside.size:
            names = ", ".join(f"{self.joint_names[i]}={q[i]:.3f} rad" for i in outside)
            raise IKError(f"inverse kinematics solution is outside the joint limits ({names})")
        return q
