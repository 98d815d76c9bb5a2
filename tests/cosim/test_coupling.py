"""``solver.coupling``: the monolithic RK4 of native blocks against analytic solutions and
fine-step references (fourth order), the co-simulation coupling (first order), what does not
join (discrete blocks, FMUs), and the choice's errors and provenance."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm

from cosim import api
from cosim.errors import ScenarioError
from tests.cosim.conftest import scenario
from tests.cosim.test_codegen import run_both

ROOT = Path(__file__).resolve().parents[2]
ENGINES = ("interpreted", "python", "compiled")

# two mass-spring-dampers coupled through gains: a linear ODE of 4 states, x' = A x
CHAIN = """\
blocks:
  a: {type: mass_spring_damper, params: {m: 1.0, b: 0.4, k: 4.0}, initial: {q: 1.0}}
  b: {type: mass_spring_damper, params: {m: 0.5, b: 0.2, k: 2.0}}
  ka: {type: gain, params: {k: 3.0}}
  kb: {type: gain, params: {k: -1.5}}
connections: [a.q -> ka.u, ka.y -> b.f, b.q -> kb.u, kb.y -> a.f]
solver: {step: 0.1, stop: 2.0}
record: [a.q, b.q]
"""
A = np.array(
    [[0, 1, 0, 0], [-4.0, -0.4, -1.5, 0], [0, 0, 0, 1], [3.0 / 0.5, 0, -2.0 / 0.5, -0.2 / 0.5]]
)


def chain_error(h: float, coupling: str, engine: str = "compiled") -> float:
    res = api.run(
        scenario(
            CHAIN,
            overrides=[
                f"solver.step={h}",
                f"solver.coupling={coupling}",
                f"solver.engine={engine}",
            ],
        )
    )
    assert res.status == "complete" and res.run["coupling"] == coupling
    x = np.array([expm(A * t) @ [1.0, 0, 0, 0] for t in res.time])
    return float(np.max(np.abs(res["a.q[0]"] - x[:, 0]) + np.abs(res["b.q[0]"] - x[:, 2])))


def orders(errs: list[float]) -> list[float]:
    return [math.log2(errs[i] / errs[i + 1]) for i in range(len(errs) - 1)]


@pytest.mark.parametrize("engine", ENGINES)
def test_monolithic_is_fourth_order_on_a_linear_diagram(engine):
    """Against the matrix exponential: the error falls 16 times per halved step."""
    errs = [chain_error(h, "monolithic", engine) for h in (0.1, 0.05, 0.025, 0.0125)]
    assert all(3.8 < o < 4.2 for o in orders(errs)), (errs, orders(errs))
    assert errs[-1] < 1e-7


def test_cosimulation_is_first_order_on_the_same_diagram():
    errs = [chain_error(h, "cosimulation") for h in (0.05, 0.025, 0.0125, 0.00625)]
    assert all(0.8 < o < 1.2 for o in orders(errs)), (errs, orders(errs))
    # and far less accurate than the monolithic coupling at the same step
    assert errs[0] > 100 * chain_error(0.05, "monolithic")


ROBOT_PD = """\
blocks:
  ref: {type: expression, params: {expr: ["0.5 * sin(2 * t)", "0.3 * cos(3 * t)"]}}
  robot: {type: robot2dof, params: {b: [0.05, 0.05]}, initial: {q: [0.2, -0.1]}}
  err: {type: sum, params: {n: 2, signs: "+-"}}
  kp: {type: gain, params: {n: 2, k: 4.0}}
  kd: {type: gain, params: {n: 2, k: -0.6}}
  tau: {type: sum, params: {n: 2, signs: "++"}}
connections:
  - ref.y -> err.u0
  - robot.q -> err.u1
  - err.y -> kp.u
  - robot.qd -> kd.u
  - kp.y -> tau.u0
  - kd.y -> tau.u1
  - tau.y -> robot.tau
solver: {step: 0.02, stop: 3.0}
record: [robot.q]
"""


def robot_q(h: float, coupling: str) -> np.ndarray:
    res = api.run(
        scenario(
            ROBOT_PD,
            overrides=[f"solver.step={h}", f"solver.coupling={coupling}", "solver.record_every=1"],
        )
    )
    assert res.status == "complete"
    every = round(0.04 / h)  # compare at the points of the coarsest step
    return np.asarray(res.signal("robot.q"))[::every]


@pytest.mark.parametrize(
    ("coupling", "low", "high"), [("monolithic", 3.7, 4.3), ("cosimulation", 0.8, 1.2)]
)
def test_the_nonlinear_robot_under_pd_converges_at_the_couplings_order(coupling, low, high):
    """The 2-DOF robot (eqs 1-2, Coriolis and all) tracking a reference under PD: against a
    run at a step 16 times finer (monolithic: its error is 1e-5 of the coarsest run's)."""
    ref = robot_q(0.0025, "monolithic")
    errs = [float(np.max(np.abs(robot_q(h, coupling) - ref))) for h in (0.04, 0.02, 0.01)]
    assert all(low < o < high for o in orders(errs)), (errs, orders(errs))


def test_a_polynomial_is_integrated_exactly():
    """RK4 integrates t^2/2 exactly: a chain of integrators fed by a constant, at any step
    (cosimulation lags it by a step's worth: i2 sees i1 held)."""
    text = """\
blocks:
  c: {type: constant, params: {value: 1.0}}
  i1: {type: integrator}
  i2: {type: integrator}
  i3: {type: integrator}
connections: [c.y -> i1.u, i1.y -> i2.u, i2.y -> i3.u]
solver: {step: 0.25, stop: 2.0}
"""
    for engine in ENGINES:
        res = api.run(scenario(text, overrides=[f"solver.engine={engine}"]))
        t = res.time
        assert np.allclose(res["i2.y[0]"], t**2 / 2, rtol=1e-14, atol=1e-15), engine
        assert np.allclose(res["i3.y[0]"], t**3 / 6, rtol=1e-14, atol=1e-15), engine
    cosim = api.run(scenario(text, overrides=["solver.coupling=cosimulation"]))
    assert not np.allclose(cosim["i3.y[0]"], t**3 / 6, rtol=1e-3)


def test_substeps_are_the_finest_a_joined_block_asks_for():
    """substeps: 4 on one block: the whole diagram at h/4, the same as a run at h/4 up to
    the rounding of the stage times."""
    sub = api.run(scenario(CHAIN, overrides=["a.substeps=4"]))
    fine = api.run(scenario(CHAIN, overrides=["solver.step=0.025", "solver.record_every=4"]))
    assert np.allclose(sub["b.q[0]"], fine["b.q[0]"], rtol=0, atol=1e-14)
    plain = api.run(scenario(CHAIN))
    assert np.max(np.abs(plain["b.q[0]"] - fine["b.q[0]"])) > 1e-6


def test_a_unit_delay_holds_its_sample_over_the_step_and_is_one_sample_late():
    """The integrator of a delayed constant ramp: the delay's output over [t_k, t_k+1) is
    u(t_k-1), held, so the integral is exact for that staircase."""
    text = """\
blocks:
  r: {type: expression, params: {expr: "t"}}
  d: {type: unit_delay}
  i: {type: integrator}
connections: [r.y -> d.u, d.y -> i.u]
solver: {step: 0.5, stop: 3.0}
"""
    for engine in ENGINES:
        res = api.run(scenario(text, overrides=[f"solver.engine={engine}"]))
        t = res.time
        assert np.allclose(res["d.y[0]"], np.maximum(t - 0.5, 0.0)), engine
        stairs = np.concatenate([[0.0], np.cumsum(0.5 * np.maximum(t[:-1] - 0.5, 0.0))])
        assert np.allclose(res["i.y[0]"], stairs, rtol=0, atol=1e-15), engine


def test_noise_follows_its_input_along_the_step_with_its_sample_held():
    """y = u(t) + w: with sigma 0 the integral of y is the integral of u to RK4's accuracy,
    not of u held (the noise block's feedthrough is evaluated at every stage)."""
    text = """\
blocks:
  s: {type: expression, params: {expr: "sin(t)"}}
  n: {type: noise, params: {n: 1, sigma: 0.0}}
  i: {type: integrator}
connections: [s.y -> n.u, n.y -> i.u]
solver: {step: 0.1, stop: 3.0}
"""
    res = api.run(scenario(text))
    assert np.max(np.abs(res["i.y[0]"] - (1 - np.cos(res.time)))) < 1e-6


def _shipped_native() -> list:
    """Every shipped native scenario: four quick (a plant, an architecture, a delay, a block
    at its own rate), the rest slow."""
    paths = sorted((ROOT / "scenarios").rglob("*.yaml"))
    paths = [p for p in paths if "fragments" not in p.parts and not p.stem.endswith("_fmu")]
    assert len(paths) > 15
    quick = {"msd_pd", "peb", "dfr_20ms", "msd_pd_1khz"}
    return [
        pytest.param(p, id=p.stem, marks=() if p.stem in quick else pytest.mark.slow) for p in paths
    ]


@pytest.mark.parametrize("path", _shipped_native())
def test_every_shipped_native_scenario_is_bit_identical_under_cosimulation_too(path):
    """The three engines agree under the coupling that is not the default, on a short run of
    each shipped native scenario (the default's is test_codegen's)."""
    sc = api.load(path, ["solver.stop=0.2", "solver.coupling=cosimulation"])
    runs = run_both(sc, ENGINES)
    a = np.frombuffer(runs["interpreted"][1].data)
    for engine in ("python", "compiled"):
        rr = runs[engine][1]
        assert rr.coupling == "cosimulation"
        b = np.frombuffer(rr.data)
        assert a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64)), (
            path.stem,
            engine,
        )


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_an_fmu_makes_auto_cosimulation_and_cannot_be_held_in_a_loop():
    path = ROOT / "scenarios/paper/printed/proposed_fmu.yaml"
    res = api.run(api.load(path, ["solver.stop=0.01"]))
    assert res.run["coupling"] == "cosimulation"
    with pytest.raises(ScenarioError) as e:
        api.validate(api.load(path, ["solver.coupling=monolithic"]))
    msg = str(e.value)
    assert "solver.coupling" in msg and "'master'" in msg and "'slave'" in msg
    assert "algebraic loop" in msg and "cosimulation" in msg


def test_a_native_diagram_defaults_to_monolithic_and_run_json_says_so(tmp_path):
    import json

    res = api.run(scenario(CHAIN), out_dir=tmp_path, plots=False)
    assert json.loads((tmp_path / "run.json").read_text())["coupling"] == "monolithic"
    assert res.run["coupling"] == "monolithic"


def test_an_unknown_coupling_is_a_clear_error():
    with pytest.raises(ScenarioError, match=r"solver.coupling must be one of auto, monolithic, "):
        api.validate(scenario(CHAIN, overrides=["solver.coupling=implicit"]))


def test_substeps_are_a_loop_in_the_generated_code_and_keep_the_bits():
    """The substeps after the first are one loop, not unrolled: the code of 10 substeps is
    the code of 2, and all three engines give the same bits with a loop solved inside it."""
    from cosim.engine.master import Master

    sizes = []
    for n in (2, 10):
        m = Master(api.validate(scenario(CHAIN, overrides=[f"a.substeps={n}"])))
        m._compile()
        sizes.append(len(m.compiled.source.splitlines()))
    assert sizes[0] == sizes[1]
    path = ROOT / "scenarios/paper/printed/proposed.yaml"  # its loop, at every stage
    runs = run_both(api.load(path, ["solver.stop=0.2", "slave_ctrl.substeps=3"]), ENGINES)
    a = np.frombuffer(runs["interpreted"][1].data)
    for engine in ("python", "compiled"):
        b = np.frombuffer(runs[engine][1].data)
        assert np.array_equal(a.view(np.int64), b.view(np.int64)), engine
        assert runs[engine][1].loop_stats == runs["interpreted"][1].loop_stats
    assert runs["compiled"][0].engine_used == "c"
