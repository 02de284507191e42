"""Every back-end on robots as they ship (example-robot-data's UR10 and Panda, invented drive
data): a rest-to-rest move, a move through a via point and a segment with moving ends, each
solved through the command line. Every success must pass the evaluator and an independent
check: pinocchio RNEA on the full URDF (the Panda's fingers held at their locked positions,
the payload appended by hand) from the exported 1 kHz CSV alone, against the CSV's torques
and the verdict's torque ratios. A non-success must say so and keep the original timing.
"""

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest
from conftest import MOTION_KINDS
from independent_check import independent_torques

from pathlife.cli.entry import main
from pathlife.solvers import available_solvers

ARMS = ("ur10", "panda")
#: Grid size: coarse enough for the dense back-ends on 6-7 joints, fine enough for every
#: back-end to beat the original on these moves.
K = 20
#: A bound on each solve, so a back-end that stalls ends with TIME_LIMIT instead of the run.
TIME_LIMIT_S = 120
#: The back-ends that must succeed on every case here: the convex reference, the DP on the same
#: grid, the paper's SQP (issue: it must converge where the others do) and the IPOPT peer (it
#: ran out of iterations on the UR10 via move while the time grid's damage had a kink at joint
#: reversals, docs/sqp.md). The dense back-ends may stop at their limits, saying so.
MUST_SUCCEED = {"convex", "dp", "sqp-sparse", "ipopt"}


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
