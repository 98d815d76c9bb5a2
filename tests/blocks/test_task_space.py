"""Task-space blocks (blocks/task_space.py): forward kinematics and Jacobian against pinocchio,
the power balance of J^T f, the null-space torque's zero end-effector force, and the shipped
3-DOF -> 7-DOF scenario tracking the scaled master with an error that shrinks as the gains rise
(the same bits in every engine and master algorithm)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from blocks.task_space import JacobianTranspose, NullSpaceDamping, TaskKinematics, inverse3
from cosim import api
from cosim.errors import ScenarioError
from tests.blocks.urdf_arms import pin_config, tree_arm
from tests.cosim.conftest import scenario

ROOT = Path(__file__).resolve().parents[2]
ARM7 = ROOT / "scenarios" / "robots" / "arm_7dof.urdf"
TASK = ROOT / "scenarios" / "urdf" / "task_3dof_7dof.yaml"


def block(cls, params, base_dir="."):
    b = cls()
    p, problems = b.resolve_params(params)
    assert not problems, problems
    assert b.configure("b", p, base_dir) == []
    return b, p


@pytest.mark.parametrize("which", ["tree", "arm7"])
def test_forward_kinematics_and_jacobian_equal_pinocchios(which, tmp_path):
    pin = pytest.importorskip("pinocchio")
    path, link = (tree_arm(tmp_path), "tool") if which == "tree" else (ARM7, "tool")
    fk, p = block(TaskKinematics, {"urdf": str(path), "link": link, "q0": 0.1})
    n = fk.model.n
    pm = pin.buildModelFromUrdf(str(path))
    pd = pm.createData()
    fid = pm.getFrameId(link)
    rng = np.random.default_rng(2)
    for _ in range(3):
        q, qd = rng.normal(size=(2, n))
        x, dx, xd, R, J = (np.array(v) for v in fk.output(0.0, [], [q, qd], p))
        pin.framesForwardKinematics(pm, pd, pin_config(pm, q))
        oMf = pd.oMf[fid]
        Jp = pin.computeFrameJacobian(pm, pd, pin_config(pm, q), fid, pin.LOCAL_WORLD_ALIGNED)
        assert np.allclose(x, oMf.translation, atol=1e-13)
        assert np.allclose(R.reshape(3, 3), oMf.rotation, atol=1e-13)
        assert np.allclose(J.reshape(3, n), Jp[:3], atol=1e-13)
        assert np.allclose(xd, Jp[:3] @ qd, atol=1e-13)
        pin.framesForwardKinematics(pm, pd, pin_config(pm, np.full(n, 0.1)))
        assert np.allclose(dx, x - pd.oMf[fid].translation, atol=1e-13)


def test_mapped_torque_power_equals_force_times_velocity():
    n = 7
    jt, p = block(JacobianTranspose, {"n": n})
    rng = np.random.default_rng(4)
    for _ in range(5):
        J, f, qd = rng.normal(size=(3, n)), rng.normal(size=3), rng.normal(size=n)
        (tau,) = jt.output(0.0, [], [J.ravel(), f], p)
        assert np.isclose(np.dot(tau, qd), f @ (J @ qd), rtol=1e-13)  # J^T f . qd = f . J qd


def test_null_space_torque_exerts_no_end_effector_force():
    """The static projector: J tau_null = 0 (so J^+T tau_null = 0: no task force), while the
    unprojected torque does push the end-effector; for n = 3 the null space is empty."""
    rng = np.random.default_rng(6)
    for n in (7, 4):
        ns, p = block(NullSpaceDamping, {"n": n, "D": list(rng.uniform(0.5, 2.0, n)), "mu": 0.0})
        J, qd, tau0 = rng.normal(size=(3, n)), rng.normal(size=n), rng.normal(size=n)
        (tau,) = ns.output(0.0, [], [J.ravel(), qd, tau0], p)
        raw = tau0 - np.array(p.D) * qd
        assert np.abs(J @ tau).max() < 1e-12 * np.abs(raw).max()
        assert np.abs(J @ raw).max() > 0.1
        assert np.allclose(tau, raw - J.T @ np.linalg.solve(J @ J.T, J @ raw), atol=1e-13)
    ns, p = block(NullSpaceDamping, {"n": 3, "mu": 0.0})
    (tau,) = ns.output(0.0, [], [rng.normal(size=9), rng.normal(size=3), np.ones(3)], p)
    assert np.abs(tau).max() < 1e-12
    # damped least squares (the default mu): at a singular J still a projection, |tau| <= |raw|
    ns, p = block(NullSpaceDamping, {"n": 7})
    J = rng.normal(size=(3, 7))
    J[2] = J[1]  # rank 2
    raw = -np.array(p.D) * np.ones(7)
    (tau,) = ns.output(0.0, [], [J.ravel(), np.ones(7), np.zeros(7)], p)
    assert np.all(np.isfinite(tau))
    assert np.linalg.norm(tau) <= 1.01 * np.linalg.norm(raw)


def test_dynamically_consistent_null_space_torque_does_not_accelerate_the_end_effector():
    """consistency: dynamic: J M^-1 tau_null = 0 with pinocchio's M(q) (to first order the
    end-effector does not move); the static projector's torque does accelerate it."""
    pin = pytest.importorskip("pinocchio")
    pm = pin.buildModelFromUrdf(str(ARM7))
    pd = pm.createData()
    rng = np.random.default_rng(9)
    D = list(rng.uniform(0.5, 2.0, 7))
    dyn, pdyn = block(
        NullSpaceDamping, {"n": 7, "D": D, "consistency": "dynamic", "urdf": str(ARM7), "mu": 0.0}
    )
    sta, psta = block(NullSpaceDamping, {"n": 7, "D": D, "mu": 0.0})
    fk, pfk = block(TaskKinematics, {"urdf": str(ARM7), "link": "tool"})
    for _ in range(3):
        q, qd, tau0 = rng.normal(size=(3, 7))
        J = np.array(fk.output(0.0, [], [q, qd], pfk)[4])
        M = pin.crba(pm, pd, q)
        M = np.triu(M) + np.triu(M, 1).T
        Jm = J.reshape(3, 7)
        (td,) = dyn.output(0.0, [], [J, qd, tau0, q], pdyn)
        (ts,) = sta.output(0.0, [], [J, qd, tau0], psta)
        JMi = Jm @ np.linalg.inv(M)  # end-effector acceleration per joint torque
        scale = np.abs(JMi @ (tau0 - np.array(D) * qd)).max()
        assert np.abs(JMi @ np.array(td)).max() < 1e-10 * scale
        assert np.abs(JMi @ np.array(ts)).max() > 1e-3 * scale


def test_inverse3_is_the_inverse():
    A = np.random.default_rng(8).normal(size=(3, 3))
    assert np.allclose(np.array(inverse3(A.tolist())) @ A, np.eye(3), atol=1e-13)


def test_bad_link_is_named():
    text = f"""
    blocks:
      fk: {{type: task_kinematics, params: {{urdf: {ARM7}, link: hand}}}}
    solver: {{step: 0.001, stop: 0.01}}
    """
    with pytest.raises(ScenarioError, match=r"no link 'hand'.*links: base"):
        api.validate(scenario(text))


def tracking_error(K_p: float, stop: float = 2.0) -> float:
    sc = api.load(TASK, [f"solver.stop={stop}", f"coupling.K_p={K_p}",
                         f"coupling.K_d={0.05 * K_p}"])  # fmt: skip
    rr = api.simulate(api.validate(sc))[0]
    assert rr.status == "complete", rr.error
    cols = {c: i for i, c in enumerate(rr.columns)}
    d = np.frombuffer(rr.data).reshape(-1, len(cols))
    e = d[:, [cols[f"coupling.e[{k}]"] for k in range(3)]]
    moved = d[:, [cols[f"coupling.x_d[{k}]"] for k in range(3)]]
    assert np.abs(moved).max() > 0.05  # the master moved the target by centimetres
    return float(np.sqrt((e**2).sum(1).mean()))


@pytest.mark.slow
def test_task_space_scenario_tracks_and_the_error_shrinks_with_the_gains():
    low, high = tracking_error(500.0), tracking_error(2000.0)
    assert high < 5e-3  # m, on 5-15 cm of motion
    assert high < 0.5 * low


@pytest.mark.slow
@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("path", [TASK, TASK.with_name("task_3dof_7dof_dynamic.yaml")])
def test_task_space_scenario_in_every_engine(path, algorithm, coupling):
    from tests.cosim.test_codegen import run_both, same_bits

    sets = ["solver.stop=0.05", f"solver.algorithm={algorithm}", f"solver.coupling={coupling}"]
    sc = api.load(path, sets)
    runs = run_both(sc, ("interpreted", "python", "compiled"))
    ref = np.frombuffer(runs["interpreted"][1].data)
    for engine in ("python", "compiled"):
        _, rr = runs[engine]
        assert rr.status == "complete", (engine, rr.error)
        assert same_bits(ref, np.frombuffer(rr.data)), engine
    assert runs["compiled"][0].engine_used == "c"
