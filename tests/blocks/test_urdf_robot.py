"""The urdf_robot and urdf_gravity blocks in diagrams: the paper's arm against robot2dof,
damping, friction and joint limits against analytic or independent solutions, the compiled
engine's C against the interpreter, and the hidden check of issue 24 (slow) against
pinocchio's forward dynamics."""

from __future__ import annotations

import json

import numpy as np
import pytest

from blocks.robot import ALPHA_PAPER
from blocks.robot import coriolis_matrix as C_paper
from blocks.robot import mass_matrix as M_paper
from blocks.urdf import coriolis_matrix, load_model, mass_matrix
from blocks.urdf_robot import UrdfRobot
from cosim import api
from cosim.errors import ScenarioError
from cosim.testing import traced_block
from tests.blocks.urdf_cases import BRANCHY, ROBOTS, SHIPPED, slider

T_INV = np.array([[1.0, 0.0], [1.0, 1.0]])  # paper's absolute angles = T_INV q_urdf


def run(text: str, base_dir=".", **solver):
    over = [f"solver.{k}={v}" for k, v in solver.items()]
    return api.run(api.loads(text, base_dir=str(base_dir), filename="s.yaml", overrides=over))


def bits(a) -> np.ndarray:
    return np.asarray(a, dtype=float).view(np.int64)


def test_paper_arm_urdf_has_the_papers_M_and_C():
    """M and C of robots/paper_2dof.urdf in the paper's absolute angles q = T_INV q_urdf are
    Section 5's (derived C): M_abs = T^T M_urdf T with T = T_INV^-1."""
    m = load_model(ROBOTS / "paper_2dof.urdf")
    T = np.linalg.inv(T_INV)
    rng = np.random.default_rng(2)
    for _ in range(5):
        q, qd = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        qu, qdu = list(T @ q), list(T @ qd)
        M = T.T @ np.array(mass_matrix(m, qu)) @ T
        C = T.T @ np.array(coriolis_matrix(m, qu, qdu)) @ T
        assert np.allclose(M, M_paper(q, ALPHA_PAPER), rtol=0, atol=1e-16)
        assert np.allclose(C, C_paper(q, qd, ALPHA_PAPER, "derived"), rtol=0, atol=1e-16)


PAPER_PAIR = """\
blocks:
  tau: {type: expression, params: {expr: ["sin(3*t)", "0.5*cos(2*t)"]}}
  paper: {type: robot2dof, initial: {q: [0.5, 1.5], qd: [0.2, -0.1]}}
  to_urdf: {type: matrix_gain, params: {K: [[1, 1], [0, 1]]}}   # tau_urdf = T^-T tau
  arm:
    type: urdf_robot
    params: {urdf: robots/paper_2dof.urdf}
    initial: {q: [0.5, 1.0], qd: [0.2, -0.3]}                     # T q, T qd
  to_abs: {type: matrix_gain, params: {K: [[1, 0], [1, 1]]}}    # q = T^-1 q_urdf
connections:
  - tau.y -> paper.tau
  - tau.y -> to_urdf.u
  - to_urdf.y -> arm.tau
  - arm.q -> to_abs.u
solver: {step: 0.001, stop: 1.0}
"""


def test_paper_arm_follows_robot2dof():
    """The urdf_robot block on the paper's arm equals the robot block, to rounding (in C; the
    interpreter gives the same bits: the next test)."""
    res = run(PAPER_PAIR)
    assert res.run["engine"] == "c"
    for i in range(2):
        a, b = res[f"paper.q[{i}]"], res[f"to_abs.y[{i}]"]
        assert np.abs(a - b).max() < 1e-12
    assert np.ptp(res["paper.q[1]"]) > 0.01  # it moves


def test_compiled_c_equals_interpreter_bit_for_bit():
    a = run(PAPER_PAIR, engine="compiled", stop=0.1)
    b = run(PAPER_PAIR, engine="interpreted", stop=0.1)
    assert a.run["engine"] == "c"
    for k in ("arm.q[0]", "arm.q[1]", "arm.qdd[1]"):
        assert np.array_equal(bits(a[k]), bits(b[k])), k


def test_traced_code_is_the_methods_bits(tmp_path):
    """A tree with prismatic, continuous and fixed joints, friction, limits and an external
    torque: the traced output and step give the methods' floats exactly."""
    path = tmp_path / "branchy.urdf"
    text = BRANCHY.replace("</joint>", '<dynamics damping="0.3" friction="0.2"/></joint>', 2)
    path.write_text(text)
    blk = UrdfRobot()
    tb, p = traced_block(
        blk, urdf=str(path), joint_limits=True, external_torque=True, ext_sign=-1.0
    )
    assert tb.output is not None and tb.step is not None
    rng = np.random.default_rng(4)
    n = blk.model.n
    for _ in range(20):
        x = [float(v) for v in rng.uniform(-2.5, 2.5, 2 * n)]
        u = [tuple(float(v) for v in rng.uniform(-5, 5, n)) for _ in range(2)]
        want, got = blk.output(0.1, x, u, p), tb.output(0.1, x, u)
        assert all(np.array_equal(bits(w), bits(g)) for w, g in zip(want, got))
        assert np.array_equal(bits(blk.step(0.1, 1e-3, x, u, p)), bits(tb.step(0.1, 1e-3, x, u)))


SLIDER_RUN = """\
blocks:
  force: {type: constant, params: {value: FORCE}}
  cart:
    type: urdf_robot
    params: {urdf: slider.urdf, joint_limits: LIMITS}
    initial: {q: 0.0, qd: V0}
connections:
  - force.y -> cart.tau
solver: {step: 0.001, stop: STOP}
"""


def slider_run(tmp_path, *, damping=0.0, friction=0.0, force=0.0, v0=0.0, limits=False,
               stop=1.0, extra=""):  # fmt: skip
    (tmp_path / "slider.urdf").write_text(slider(damping, friction))
    text = (
        SLIDER_RUN.replace("FORCE", repr(force))
        .replace("LIMITS", "true" if limits else "false")
        .replace("V0", repr(v0))
        .replace("STOP", repr(stop))
    )
    if extra:
        text = text.replace("joint_limits:", extra + ", joint_limits:")
    return run(text, base_dir=tmp_path)


def test_viscous_damping_from_the_urdf(tmp_path):
    """m x'' = -b x' (m = 2 kg, b = 4 N s/m): x = v0 m / b (1 - exp(-b t / m))."""
    res = slider_run(tmp_path, damping=4.0, v0=1.0)
    t = res.time
    want = 0.5 * (1.0 - np.exp(-2.0 * t))
    assert np.abs(res["cart.q[0]"] - want).max() < 1e-10


def test_coulomb_friction_smoothed_by_tanh(tmp_path):
    """m v' = -F tanh(v / w), F = 3 N, w = 0.01 m/s, against scipy's DOP853 at rtol 1e-10;
    the cart stops near t = m v0 / F = 0.667 s."""
    from scipy.integrate import solve_ivp

    res = slider_run(tmp_path, friction=3.0, v0=1.0, extra="friction_width: 0.01")
    ref = solve_ivp(lambda t, y: [y[1], -1.5 * np.tanh(y[1] / 0.01)], (0, 1), [0.0, 1.0],
                    method="DOP853", rtol=1e-10, atol=1e-12, t_eval=res.time)  # fmt: skip
    assert np.abs(res["cart.q[0]"] - ref.y[0]).max() < 1e-6
    assert abs(res["cart.qd[0]"][-1]) < 1e-3  # stopped
    assert res["cart.q[0]"][-1] == pytest.approx(1.0 / 3.0, abs=0.01)  # v0^2 m / (2 F)


def test_joint_limit_spring_holds_a_pushed_joint(tmp_path):
    """10 N against the upper limit 0.1 m: rest at 0.1 + F / k (k = 1e4 N/m); without the
    option the cart accelerates freely, x = F t^2 / (2 m)."""
    res = slider_run(tmp_path, force=10.0, limits=True, stop=0.8)
    assert res["cart.q[0]"][-1] == pytest.approx(0.1 + 10.0 / 1e4, abs=1e-7)
    free = slider_run(tmp_path, force=10.0, limits=False, stop=1.0)
    assert np.abs(free["cart.q[0]"] - 2.5 * free.time**2).max() < 1e-12


def test_gravity_compensation_holds_the_arm_still():
    """tau = g(q) from urdf_gravity: the 3-DOF master does not move; with no torque it falls."""
    text = """\
blocks:
  g: {type: urdf_gravity, params: {urdf: robots/haptic_3dof.urdf}}
  arm: {type: urdf_robot, params: {urdf: robots/haptic_3dof.urdf}, initial: {q: [0.2, 0.5, -0.4]}}
connections:
  - arm.q -> g.q
  - g.tau -> arm.tau
solver: {step: 0.001, stop: 0.2}
"""
    res = run(text)
    assert res.run["engine"] == "c"
    assert np.abs(res["arm.q[1]"] - 0.5).max() < 1e-12
    doubled = text.replace(
        "{urdf: robots/haptic_3dof.urdf}}\n  arm",
        "{urdf: robots/haptic_3dof.urdf, gravity: [0, 0, -19.62]}}\n  arm",
    )
    assert doubled != text
    fall = run(doubled)
    assert np.abs(fall["arm.q[1]"] - 0.5).max() > 0.01  # twice g(q) applied: it moves


@pytest.mark.parametrize(
    "params, pattern",
    [
        ({"urdf": "nowhere.urdf"}, r"parameter 'urdf': .*nowhere.urdf: no such URDF file"),
        ({"urdf": "good.urdf", "joint_limits": True},
         r"joint_limits: true, but joint 'j'.*no <limit lower < upper>"),
        ({"urdf": "good.urdf", "gravity": [0, 1]}, r"parameter 'gravity': expected 3 numbers"),
    ],
)  # fmt: skip
def test_scenario_errors_name_the_block(tmp_path, params, pattern):
    from tests.blocks.urdf_cases import GOOD

    (tmp_path / "good.urdf").write_text(GOOD)
    p = ", ".join(f"{k}: {json.dumps(v)}" for k, v in params.items())
    text = (
        f"blocks:\n  arm: {{type: urdf_robot, params: {{{p}}}}}\n"
        "  z: {type: constant, params: {n: 1}}\nconnections: [z.y -> arm.tau]\n"
    )
    with pytest.raises(ScenarioError, match=pattern) as e:
        api.validate(api.loads(text, base_dir=str(tmp_path), filename="s.yaml"))
    assert "s.yaml:2" in str(e.value) and "block 'arm' (urdf_robot)" in str(e.value)


def test_external_torque_port_only_when_asked():
    text = """\
blocks:
  z: {type: constant, params: {n: 2}}
  arm: {type: urdf_robot}
connections: [z.y -> arm.tau, z.y -> arm.tau_ext]
solver: {step: 0.001, stop: 0.01}
"""
    with pytest.raises(ScenarioError, match=r"tau_ext"):
        api.validate(api.loads(text))
    with_ext = "{type: urdf_robot, params: {external_torque: true}}"
    api.validate(api.loads(text.replace("{type: urdf_robot}", with_ext)))


def test_sweep_key_holds_the_urdf_content(tmp_path):
    from cosim.sweep import _FileDigests, run_inputs

    (tmp_path / "slider.urdf").write_text(slider())
    text = SLIDER_RUN.replace("FORCE", "1.0").replace("LIMITS", "false").replace("V0", "0.0")
    text = text.replace("STOP", "0.01")
    sc = api.loads(text, base_dir=str(tmp_path), filename="s.yaml")
    a = run_inputs(sc, api.validate(sc), _FileDigests())
    (tmp_path / "slider.urdf").write_text(slider(damping=1.0))
    sc = api.loads(text, base_dir=str(tmp_path), filename="s.yaml")
    b = run_inputs(sc, api.validate(sc), _FileDigests())
    assert any("cart" in line for line in a) and a != b


# -- the hidden check of issue 24 (slow): released arms against pinocchio ----------------------
RELEASE = """\
blocks:
  zero: {{type: constant, params: {{n: {n}, value: 0.0}}}}
  arm: {{type: urdf_robot, params: {{urdf: {urdf}}}, initial: {{q: 0.3}}}}
connections:
  - zero.y -> arm.tau
solver: {{step: 0.001, stop: 0.5, engine: {engine}}}
"""


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["compiled", "interpreted"])
@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_released_arm_follows_pinocchio(path, engine):
    """q = 0.3 rad on every joint, zero torque, 0.5 s at 1 ms (RK4): within 1e-6 rad of
    pinocchio's ABA integrated by scipy's DOP853 at rtol 1e-12."""
    pin = pytest.importorskip("pinocchio")
    from scipy.integrate import solve_ivp

    m = load_model(path)
    pm = pin.buildModelFromUrdf(str(path))
    d = pm.createData()
    n = m.n
    assert [pm.joints[pm.getJointId(nm)].idx_v for nm in m.joint_names] == list(range(n))

    def qpin(q):
        out = []
        for b, x in zip(m.bodies, q):
            out += [np.cos(x), np.sin(x)] if b.continuous else [x]
        return np.array(out)

    def rhs(t, x):
        return np.concatenate([x[n:], pin.aba(pm, d, qpin(x[:n]), x[n:], np.zeros(n))])

    res = run(RELEASE.format(n=n, urdf=path, engine=engine))
    assert res.run["status"] == "complete"
    assert res.run["engine"] == ("c" if engine == "compiled" else "interpreted")
    ref = solve_ivp(rhs, (0.0, 0.5), np.r_[np.full(n, 0.3), np.zeros(n)], method="DOP853",
                    rtol=1e-12, atol=1e-12, t_eval=res.time)  # fmt: skip
    q = np.array([res[f"arm.q[{i}]"] for i in range(n)])
    assert np.abs(q - ref.y[:n]).max() < 1e-6
