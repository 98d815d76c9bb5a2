"""URDF reading and the robot's dynamics: errors named by file:line, and the kinematics and
dynamics checked against pinocchio (the referee) and against identities."""

from __future__ import annotations

import numpy as np
import pytest

from blocks.urdf import (
    UrdfError,
    aba,
    coriolis_matrix,
    frame_pose,
    gravity_torque,
    jacobian,
    load_model,
    mass_matrix,
    rnea,
    rnea_reference,
)
from tests.blocks.urdf_cases import BROKEN, CASES, SHIPPED

GRAVITY = (0.3, -0.5, -9.81)  # off-axis, so every component is exercised


@pytest.mark.parametrize("name, text, pattern, line", BROKEN, ids=[b[0] for b in BROKEN])
def test_broken_urdf_is_refused_naming_file_line_and_element(tmp_path, name, text, pattern, line):
    path = tmp_path / f"{name}.urdf"
    path.write_text(text)
    with pytest.raises(UrdfError, match=pattern) as e:
        load_model(path)
    if line is not None:
        assert f"{path}:{line}:" in str(e.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(UrdfError, match=r"no such URDF file"):
        load_model(tmp_path / "absent.urdf")


def test_nearly_unit_axis_is_normalized(tmp_path):
    from tests.blocks.urdf_cases import GOOD

    p = tmp_path / "a.urdf"
    p.write_text(GOOD.replace('axis xyz="0 1 0"', 'axis xyz="0 0.6 0.8000001"'))
    ax = load_model(p).bodies[0].axis
    assert abs(np.linalg.norm(ax) - 1.0) < 1e-15


@pytest.fixture(scope="module")
def case_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("urdf")
    out = {p.stem: p for p in SHIPPED}
    for name, text in CASES.items():
        (d / f"{name}.urdf").write_text(text)
        out[name] = d / f"{name}.urdf"
    return out


ALL = [p.stem for p in SHIPPED] + list(CASES)


def states(n, k=3, seed=0):
    rng = np.random.default_rng(seed)
    return [tuple(list(rng.uniform(-1.5, 1.5, n)) for _ in range(4)) for _ in range(k)]


def test_cases_are_what_they_claim(case_files):
    m = load_model(case_files["branchy"])
    kinds = {b.kind for b in m.bodies} | {"continuous" for b in m.bodies if b.continuous}
    assert kinds == {"revolute", "prismatic", "continuous"}
    assert sorted(set(m.parents)) == [-1, 0, 1, 3]  # two branches from the base
    assert m.frames["tip"][0] == 2 and m.frames["tool"][0] == 2  # fixed links merged into a3
    assert load_model(case_files["arm_7dof"]).n == 7


@pytest.mark.parametrize("name", ALL)
def test_against_pinocchio(case_files, name):
    """M(q), RNEA, ABA, the Christoffel C, every link's pose and Jacobian at random states
    agree with pinocchio to 1e-10 (relative to the size of the quantity)."""
    pin = pytest.importorskip("pinocchio")
    path = str(case_files[name])
    m = load_model(path)
    pm = pin.buildModelFromUrdf(path)
    pm.gravity.linear = np.array(GRAVITY)
    d = pm.createData()
    assert sorted(pm.names[1:]) == sorted(m.joint_names)
    # pinocchio orders a branching tree's joints by name (urdfdom), this module by the file:
    # compare through the joint names
    iv = [pm.joints[pm.getJointId(nm)].idx_v for nm in m.joint_names]
    iq = [pm.joints[pm.getJointId(nm)].idx_q for nm in m.joint_names]

    def qpin(q):  # continuous joints: (cos, sin) in pinocchio
        out = np.zeros(pm.nq)
        for b, x, k in zip(m.bodies, q, iq):
            out[k : k + 2 if b.continuous else k + 1] = (
                [np.cos(x), np.sin(x)] if b.continuous else [x]
            )
        return out

    def vpin(v):
        out = np.zeros(pm.nv)
        out[iv] = v
        return out

    def ours(a):  # pinocchio's vector or matrix (columns by nv) in this module's order
        a = np.asarray(a)
        if a.ndim == 1:
            return a[iv]
        return a[np.ix_(iv, iv)] if a.shape[0] == pm.nv else a[:, iv]

    def close(a, b):
        a, b = np.asarray(a, float), np.asarray(b, float)
        assert np.abs(a - b).max() <= 1e-10 * max(1.0, np.abs(b).max()), (a, b)

    for q, qd, qdd, tau in states(m.n):
        qp = qpin(q)
        Mp = pin.crba(pm, d, qp)
        close(mass_matrix(m, q), ours(np.triu(Mp) + np.triu(Mp, 1).T))
        close(rnea(m, q, qd, qdd, GRAVITY), ours(pin.rnea(pm, d, qp, vpin(qd), vpin(qdd))))
        close(aba(m, q, qd, tau, GRAVITY), ours(pin.aba(pm, d, qp, vpin(qd), vpin(tau))))
        close(coriolis_matrix(m, q, qd), ours(pin.computeCoriolisMatrix(pm, d, qp, vpin(qd))))
        close(gravity_torque(m, q, GRAVITY), ours(pin.computeGeneralizedGravity(pm, d, qp)))
        pin.forwardKinematics(pm, d, qp)
        pin.updateFramePlacements(pm, d)
        for link in m.frames:
            fid = pm.getFrameId(link)
            R, p = frame_pose(m, q, link)
            close(R, d.oMf[fid].rotation)
            close(p, d.oMf[fid].translation)
            J = pin.computeFrameJacobian(pm, d, qp, fid, pin.LOCAL_WORLD_ALIGNED)
            close(jacobian(m, q, link), ours(J))


@pytest.mark.parametrize("name", ["branchy", "arm_7dof"])
def test_reference_form_and_skew_symmetry(case_files, name):
    """rnea_reference = M qdd_r + C(q, qd) qd_r + g (the Slotine-Li form), and Mdot - 2C is
    skew-symmetric (Mdot by central differences of M along qd): independent of pinocchio."""
    m = load_model(case_files[name])
    rng = np.random.default_rng(3)
    for q, qd, qd_r, qdd_r in states(m.n, 2, 7):
        M = np.array(mass_matrix(m, q))
        C = np.array(coriolis_matrix(m, q, qd))
        g = np.array(gravity_torque(m, q, GRAVITY))
        want = M @ qdd_r + C @ qd_r + g
        got = rnea_reference(m, q, qd, qd_r, qdd_r, GRAVITY)
        assert np.allclose(got, want, rtol=0, atol=1e-11 * max(1, abs(want).max()))
        assert np.allclose(rnea_reference(m, q, qd, qd, qdd_r, GRAVITY),
                           rnea(m, q, qd, qdd_r, GRAVITY), atol=1e-12)  # fmt: skip
        e = 1e-6
        qa, qb = np.array(q) + e * np.array(qd), np.array(q) - e * np.array(qd)
        Mdot = (np.array(mass_matrix(m, list(qa))) - np.array(mass_matrix(m, list(qb)))) / (2 * e)
        S = Mdot - 2 * C
        assert np.abs(S + S.T).max() < 1e-7 * max(1, np.abs(Mdot).max())
        x = rng.normal(size=m.n)
        assert abs(x @ S @ x) < 1e-7 * max(1, np.abs(Mdot).max()) * (x @ x)


def test_fixed_joint_merges_inertia(case_files):
    """The 3-DOF master's stylus (fixed joint) adds its 0.02 kg to the forearm."""
    m = load_model(case_files["haptic_3dof"])
    assert [b.link for b in m.bodies] == ["turret", "upper_arm", "forearm"]
    assert m.bodies[2].mass == pytest.approx(0.045 + 0.02, rel=1e-15)


def test_shipped_urdfs_are_what_make_robots_writes():
    """The shipped files are the generator's output (their inertias derived, not typed)."""
    import importlib.util

    from tests.blocks.urdf_cases import ROBOTS

    spec = importlib.util.spec_from_file_location("make_robots", ROBOTS / "make_robots.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    for name, fn in (("paper_2dof", mod.paper_2dof), ("haptic_3dof", mod.haptic_3dof),
                     ("arm_7dof", mod.arm_7dof)):  # fmt: skip
        assert (ROBOTS / f"{name}.urdf").read_text() == fn(), name


def test_only_the_models_own_zeros_are_dropped_so_every_engine_computes_the_same():
    """Run-time values are floats in the interpreter and symbols in the traced code: a
    run-time 0.0 must be computed, not dropped, or the two differ in a signed zero or a NaN
    the interpreter hides (0.0 * nan dropped to 0.0)."""
    import math

    from blocks.urdf.spatial import ZERO, StructuralZero, add, mul, neg, structural, sub

    assert math.isnan(mul(0.0, math.nan)) and math.isnan(mul(math.nan, -0.0))
    assert math.copysign(1.0, add(0.0, -0.0)) == 1.0  # 0.0 + -0.0 is +0.0, not the -0.0 term
    assert math.copysign(1.0, sub(-0.0, 0.0)) == -1.0 and math.copysign(1.0, neg(0.0)) == -1.0
    assert mul(ZERO, math.nan) is ZERO and add(ZERO, -0.0) == 0.0
    s = structural(((0.0, -0.0, 1.5), 2))
    assert s == ((0.0, 0.0, 1.5), 2) and all(type(e) is StructuralZero for e in s[0][:2])
