"""An independent check of an exported trajectory, written once for every test that needs it
(pathlife's own model is not used): pinocchio RNEA on the robot's full URDF, from the exported
1 kHz CSV and the robot TOML alone."""

import os
import tomllib
from pathlib import Path

import numpy as np
import pinocchio as pin

#: A joint moving at under this share of its peak speed is at a reversal or a rest, where
#: Coulomb friction is set-valued.
STILL_SHARE = 1e-4


def full_model(toml_path: Path) -> tuple[pin.Model, dict]:
    """The URDF's full pinocchio model with the TOML's payload appended at its frame, and the
    TOML itself (parsed here, not by pathlife)."""
    spec = tomllib.loads(toml_path.read_text())
    urdf = Path(os.path.expandvars(spec["robot"]["urdf"]))
    model = pin.buildModelFromUrdf(str(urdf if urdf.is_absolute() else toml_path.parent / urdf))
    payload = spec.get("payload")
    if payload:
        frame = model.frames[model.getFrameId(payload.get("frame", spec["robot"]["tool_frame"]))]
        ixx, iyy, izz, ixy, ixz, iyz = payload.get("inertia_kgm2", [0.0] * 6)
        inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        model.appendBodyToJoint(frame.parentJoint, pin.Inertia(payload["mass_kg"],
                                                               np.array(payload.get("com_m", [0.0] * 3)),
                                                               inertia), frame.placement)
    return model, spec


def independent_torques(toml_path: Path, names: list[str], csv: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(tau_out, tau_drv without Coulomb, fc, moving) of the driven joints along the CSV: RNEA
    [N m] on the full model with every other joint held at its [locked] position (0 clamped
    into its limits otherwise), reflected rotor inertia N^2 J qdd and viscous fv qd from the
    TOML; fc, the Coulomb friction [N m]; moving, where a joint moves at more than STILL_SHARE
    of its peak speed (there Coulomb is fc sign(qd); elsewhere, at a reversal or a rest, it is
    anything in [-fc, fc])."""
    model, spec = full_model(toml_path)
    data = model.createData()
    driven = [joint["name"] for joint in spec["joint"]]
    locked = spec.get("locked", {})
    q0 = np.zeros(model.nq)
    for jid in range(1, model.njoints):
        name, idx = model.names[jid], model.joints[jid].idx_q
        value = locked.get(name, 0.0)
        q0[idx] = np.clip(value, model.lowerPositionLimit[idx], model.upperPositionLimit[idx])
    cols = {name: i for i, name in enumerate(names)}
    ids = [model.getJointId(name) for name in driven]
    q_idx = [model.joints[j].idx_q for j in ids]
    v_idx = [model.joints[j].idx_v for j in ids]
    assert all(model.joints[j].nq == 1 for j in ids), "the check handles one-angle joints only"
    series = {kind: csv[:, [cols[f"{kind}{i + 1}_{unit}"] for i in range(len(driven))]]
              for kind, unit in (("q", "rad"), ("qd", "rad_s"), ("qdd", "rad_s2"))}
    tau_out = np.empty_like(series["q"])
    for k in range(csv.shape[0]):
        q, v, a = q0.copy(), np.zeros(model.nv), np.zeros(model.nv)
        q[q_idx], v[v_idx], a[v_idx] = series["q"][k], series["qd"][k], series["qdd"][k]
        tau_out[k] = pin.rnea(model, data, q, v, a)[v_idx]
    reflected = np.array([j["gear_ratio"] ** 2 * j["rotor_inertia_kgm2"] for j in spec["joint"]])
    fc = np.array([j["coulomb_friction_nm"] for j in spec["joint"]])
    fv = np.array([j["viscous_friction_nm_s_per_rad"] for j in spec["joint"]])
    qd, qdd = series["qd"], series["qdd"]
    moving = np.abs(qd) > STILL_SHARE * np.abs(qd).max(axis=0)
    return tau_out, tau_out + reflected * qdd + fv * qd, fc, moving
