"""Every back-end on robots as they ship (example-robot-data's UR10 and Panda, invented drive
data): a rest-to-rest move, a move through a via point and a segment with moving ends, each
solved through the command line. Every success must pass the evaluator and an independent
check: pinocchio RNEA on the full URDF (the Panda's fingers held at their locked positions,
the payload appended by hand) from the exported 1 kHz CSV alone, against the CSV's torques
and the verdict's torque ratios. A non-success must say so and keep the original timing.
"""

import json
import os
import tomllib
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import MOTION_KINDS

from pathlife.bench.cli import main
from pathlife.solvers import available_solvers

ARMS = ("ur10", "panda")
#: Grid size: coarse enough for the dense back-ends on 6-7 joints, fine enough for every
#: back-end to beat the original on these moves.
K = 20
#: A bound on each solve, so a back-end that stalls ends with TIME_LIMIT instead of the run.
TIME_LIMIT_S = 120
#: The back-ends that must succeed on every case here: the convex reference, the DP on the same
#: grid, and the paper's SQP (issue: it must converge where the others do). The others (the dense
#: back-ends and IPOPT from the original timing) may stop at their limits, saying so.
MUST_SUCCEED = {"convex", "dp", "sqp-sparse"}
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


CASES = [pytest.param(arm, kind, solver, id=f"{arm}-{kind}-{solver}")
         for arm in ARMS for kind in MOTION_KINDS for solver in available_solvers()]


@pytest.mark.slow
@pytest.mark.parametrize("arm, kind, solver", CASES)
def test_every_back_end_on_the_real_arms(arm, kind, solver, real_arm_motions, example_robot_data, tmp_path,
                                         capsys):
    toml_path = Path(__file__).parent / "data" / arm / f"{arm}.toml"
    out = tmp_path / "out"
    code = main(["solve", "--robot", str(toml_path), "--motion", str(real_arm_motions[arm][kind]),
                 "--solver", solver, "--K", str(K), "--option", f"time_limit_s={TIME_LIMIT_S}",
                 "--json", "--out", str(out)])
    record = json.loads(capsys.readouterr().out)
    if code != 0:   # a non-success says so and keeps the original timing
        assert code == 1 and record["status"] != "optimal", record["message"]
        assert record["optimized"]["worst_life_kh"] == pytest.approx(record["original"]["worst_life_kh"])
        if solver in MUST_SUCCEED:
            pytest.fail(f"{solver} did not succeed on {arm} {kind}: {record['status']}: {record['message']}")
        pytest.xfail(f"{solver} on {arm} {kind}: {record['status']}: {record['message']}")
    verdict = record["optimized"]
    assert verdict["feasible"], verdict["violations"]
    assert verdict["worst_life_kh"] >= record["original"]["worst_life_kh"] * (1 - 1e-6)
    lines = (out / "trajectory_1khz.csv").read_text().splitlines()
    names = lines[0].split(",")
    csv = np.loadtxt(lines[1:], delimiter=",")
    tau_out, tau_no_coulomb, fc, moving = independent_torques(toml_path, names, csv)
    spec = tomllib.loads(toml_path.read_text())
    limits = np.array([j["torque_max_nm"] for j in spec["joint"]])
    qd = csv[:, [names.index(f"qd{j + 1}_rad_s") for j in range(limits.size)]]
    tau_drv_csv = csv[:, [names.index(f"tau_drv{j + 1}_nm") for j in range(limits.size)]]
    for j in range(limits.size):
        assert np.abs(tau_out[:, j] - csv[:, names.index(f"tau_out{j + 1}_nm")]).max() <= 1e-3 * limits[j], j
        coulomb = tau_drv_csv[:, j] - tau_no_coulomb[:, j]
        on, off = moving[:, j], ~moving[:, j]
        assert np.abs(coulomb[on] - fc[j] * np.sign(qd[on, j])).max(initial=0.0) <= 1e-3 * limits[j], j
        assert np.all(np.abs(coulomb[off]) <= fc[j] + 1e-3 * limits[j]), j
    assert np.abs(np.abs(tau_drv_csv).max(axis=0) / limits - verdict["max_torque_ratio"]).max() <= 1e-3
