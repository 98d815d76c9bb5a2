"""The master algorithm against exact solutions: order of convergence, loops, delays, NaN.

Every test runs three times: compiled to C (the default), as generated Python, interpreted."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy.linalg import expm

from cosim import api
from cosim.engine.block import SUBSTEPS, ContinuousBlock, Port, State, StaticBlock
from cosim.engine.master import Master
from cosim.engine.registry import register
from tests.cosim.conftest import scenario


@register("test_buggy")
class Buggy(StaticBlock):
    inputs = (Port("u", 1),)
    outputs = (Port("y", 1),)

    def output(self, t, x, u, p):
        if t > 0.25:
            raise RuntimeError("boom")
        return (u[0],)


@register("test_buggy_step")
class BuggyStep(ContinuousBlock):
    params = (SUBSTEPS,)
    inputs = (Port("u", 1),)
    outputs = (Port("y", 1, feedthrough=()),)
    states = (State("x", 1),)

    def output(self, t, x, u, p):
        return (x,)

    def derivative(self, t, x, u, p):
        return [1.0 / (0.45 - u[0][0])]  # divides by zero when u = 0.45


@pytest.fixture(autouse=True, params=["compiled", "python", "interpreted"])
def engine(request, monkeypatch):
    """Every test under each engine: compiled (to C here), generated Python, interpreter."""
    init = Master.__init__

    def with_engine(self, dg):
        init(self, dg)
        self.engine = request.param

    monkeypatch.setattr(Master, "__init__", with_engine)
    return {"compiled": "c", "python": "python", "interpreted": "interpreted"}[request.param]


M, B, K = 1.0, 0.4, 2.0  # plant
KP, KD, TF = 6.0, 1.5, 0.05  # PD with filtered derivative

MSD_PD = f"""\
blocks:
  plant: {{type: mass_spring_damper, params: {{m: {M}, b: {B}, k: {K}}}, initial: {{q: 1.0}}}}
  pd: {{type: pd_controller, params: {{Kp: {KP}, Kd: {KD}, Tf: {TF}}}}}
connections: [plant.q -> pd.q, pd.f -> plant.f]
solver: {{step: 0.01, stop: 2.0}}
record: [plant.q, plant.qd, pd.f]
"""


def exact_msd_pd(t: np.ndarray) -> np.ndarray:
    """Closed loop x = [q, qd, z] with r = 0: e = -q, f = Kp e + Kd (e - z)/Tf,
    Tf z' = e - z, m q'' = f - b qd - k q. Returns q(t)."""
    A = np.array(
        [
            [0.0, 1.0, 0.0],
            [(-KP - KD / TF - K) / M, -B / M, -KD / TF / M],
            [-1.0 / TF, 0.0, -1.0 / TF],
        ]
    )
    x0 = np.array([1.0, 0.0, 0.0])
    return np.array([(expm(A * ti) @ x0)[0] for ti in t])


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_linear_loop_converges_at_first_order(algorithm):
    errs = []
    hs = [0.004, 0.002, 0.001]
    for h in hs:
        res = api.run(
            scenario(
                MSD_PD,
                overrides=[
                    f"solver.step={h}",
                    f"solver.algorithm={algorithm}",
                    "solver.coupling=cosimulation",
                ],
            )
        )
        assert res.status == "complete"
        q = res["plant.q[0]"]
        errs.append(np.max(np.abs(q - exact_msd_pd(res.time))))
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(len(errs) - 1)]
    # zero-order-hold coupling of the inputs over a step: first order
    assert all(0.85 < o < 1.15 for o in orders), (errs, orders)
    assert errs[-1] < 2e-2


def test_gauss_seidel_and_jacobi_differ_but_agree_in_the_limit():
    cosim = "solver.coupling=cosimulation"
    a = api.run(scenario(MSD_PD, overrides=["solver.algorithm=gauss-seidel", cosim]))
    b = api.run(scenario(MSD_PD, overrides=["solver.algorithm=jacobi", cosim]))
    d = np.max(np.abs(a["plant.q[0]"] - b["plant.q[0]"]))
    assert d > 1e-6  # they really are different schemes
    fine = [cosim, "solver.step=0.001"]
    a2 = api.run(scenario(MSD_PD, overrides=["solver.algorithm=gauss-seidel", *fine]))
    b2 = api.run(scenario(MSD_PD, overrides=["solver.algorithm=jacobi", *fine]))
    d2 = np.max(np.abs(a2["plant.q[0]"] - b2["plant.q[0]"]))
    assert d2 < d / 5


STATIC_LOOP = """\
blocks:
  c: {type: constant, params: {value: 3.0}}
  s: {type: sum, params: {signs: "++"}}
  g: {type: gain, params: {k: K}}
connections: [c.y -> s.u0, s.y -> g.u, g.y -> s.u1]
solver: {step: 0.1, stop: 0.5, loops: {mode: iterate, method: METHOD}}
"""


@pytest.mark.parametrize("k", [0.5, 2.0, -4.0])
def test_static_loop_newton_equals_analytic(k):
    # y = c + k y  =>  y = c / (1 - k)
    res = api.run(scenario(STATIC_LOOP.replace("K}", f"{k}}}").replace("METHOD", "newton")))
    assert res.status == "complete"
    assert np.allclose(res["s.y[0]"], 3.0 / (1.0 - k), rtol=1e-12, atol=1e-12)


def test_static_loop_fixed_point_converges_when_contractive():
    res = api.run(scenario(STATIC_LOOP.replace("K}", "0.5}").replace("METHOD", "fixed_point")))
    assert np.allclose(res["s.y[0]"], 6.0, rtol=1e-9)


def test_static_loop_fixed_point_diverges_with_clear_error():
    res = api.run(scenario(STATIC_LOOP.replace("K}", "2.0}").replace("METHOD", "fixed_point")))
    assert res.status == "failed"
    assert "did not converge at t=0" in res.run["error"]
    assert "max_iterations" in res.run["error"]


def test_a_singular_loop_jacobian_is_a_clear_error():
    """y = y + 1 has no solution: the residual does not depend on the unknown."""
    res = api.run(
        scenario("""\
blocks:
  c: {type: constant, params: {value: 1.0}}
  s: {type: sum, params: {signs: "++"}}
connections: [s.y -> s.u0, c.y -> s.u1]
solver: {step: 0.1, stop: 0.5, loops: {mode: iterate}}
""")
    )
    assert res.status == "failed"
    assert "Jacobian is singular" in res.run["error"] and "at t=0" in res.run["error"]
    assert res.run["algebraic_loops"][0]["jacobians"] == 1  # the failed one counts


@register("test_unused_division")
class UnusedDivision(StaticBlock):
    inputs = (Port("u", 1),)
    outputs = (Port("y", 1), Port("inv", 1))

    def output(self, t, x, u, p):
        return (u[0], (1.0 / u[0][0],))  # inv raises for u = 0 even if nothing reads it


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        (  # two operations that can fail in one expression: the first one is reported
            "blocks: {c: {type: chirp, params: {f0: 1.0e308, f1: 1.0e308, duration: 10.0}}}\n"
            "solver: {step: 1.0, stop: 3.0, coupling: cosimulation}\n",
            "block 'c' failed in output at t=1 s: ValueError: math domain error",
        ),
        (  # ... in an RK stage of a monolithic step: named with its phase and the step
            "blocks: {c: {type: chirp, params: {f0: 1.0e308, f1: 1.0e308, duration: 10.0}}}\n"
            "solver: {step: 1.0, stop: 3.0, coupling: monolithic}\n",
            "block 'c' failed in step at t=0 s: ValueError: math domain error",
        ),
        (  # an expression that fails names itself, also when compiled
            "blocks: {c: {type: expression, params: {expr: 'sin(1e308*10 + t)'}}}\n"
            "solver: {step: 1.0, stop: 3.0}\n",
            "expression(s) ['sin(1e308*10 + t)'] failed at t=0 s: math domain error",
        ),
        (  # an unused value's error is raised as the interpreter raises it
            "blocks: {c: {type: constant, params: {value: 0.0}}, b: {type: test_unused_division}}\n"
            "connections: [c.y -> b.u]\nrecord: [c.y]\nsolver: {step: 1.0, stop: 3.0}\n",
            "block 'b' failed in output at t=0 s: ZeroDivisionError: float division by zero",
        ),
    ],
)
def test_arithmetic_errors_are_the_interpreters(text, pattern):
    res = api.run(scenario(text))
    assert res.status == "failed"
    assert pattern in res.run["error"], res.run["error"]


def test_delayed_connection_is_exactly_one_step_late():
    res = api.run(
        scenario("""\
blocks:
  s: {type: expression, params: {expr: "sin(3*t) + t*t"}}
  g: {type: gain, params: {k: 1.0}}
  g2: {type: gain, params: {k: 1.0}}
connections:
  - {from: s.y, to: g.u, delayed: true, initial: [7.5]}
  - s.y -> g2.u
solver: {step: 0.01, stop: 1.0}
""")
    )
    y, d = res["g2.y[0]"], res["g.y[0]"]
    assert d[0] == 7.5
    assert np.array_equal(d[1:], y[:-1])


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize(
    "source",
    [
        "s: {type: expression, params: {expr: 'sin(3*t) + t*t'}}",  # a source swept at t + h
        "s: {type: integrator, initial: {x: 0.25}}",  # a continuous block stepping first
    ],
)
def test_unit_delay_is_one_sample_late_under_both_algorithms(algorithm, source):
    """A discrete block samples its input at t_k: y[k] = u[k-1] whatever steps before it (a
    Gauss-Seidel sweep used to hand it the fresh u[k+1] of a block that stepped first), and a
    chain of two delays is two samples late."""
    feed = "one.y -> s.u, " if "integrator" in source else ""
    res = api.run(
        scenario(f"""\
blocks:
  {source}
  one: {{type: constant, params: {{value: 1.5}}}}
  d1: {{type: unit_delay, params: {{initial: [7.5]}}}}
  d2: {{type: unit_delay, params: {{initial: [-2.0]}}}}
  mon: {{type: gain, params: {{k: 1.0}}}}
  plant: {{type: integrator}}
connections: [{feed}s.y -> d1.u, d1.y -> d2.u, s.y -> mon.u, d2.y -> plant.u]
solver: {{step: 0.01, stop: 0.5, algorithm: {algorithm}}}
""")
    )
    u, y1, y2 = res["mon.y[0]"], res["d1.y[0]"], res["d2.y[0]"]
    assert y1[0] == 7.5 and y2[0] == -2.0 and y2[1] == 7.5
    assert np.array_equal(y1[1:], u[:-1])
    assert np.array_equal(y2[2:], u[:-2])


def test_delayed_connection_breaks_a_loop():
    res = api.run(
        scenario("""\
blocks:
  c: {type: constant, params: {value: 1.0}}
  s: {type: sum, params: {signs: "++"}}
  g: {type: gain, params: {k: 0.5}}
connections: [c.y -> s.u0, s.y -> g.u, {from: g.y, to: s.u1, delayed: true}]
solver: {step: 1.0, stop: 5.0}
""")
    )
    # y_k = 1 + 0.5 y_{k-1}, y_0 = 1 + 0.5 * 0
    expect = [1.0]
    for _ in range(5):
        expect.append(1 + 0.5 * expect[-1])
    assert np.allclose(res["s.y[0]"], expect, rtol=0, atol=1e-15)


def test_element_selection_and_assembled_ports():
    res = api.run(
        scenario("""\
blocks:
  a: {type: constant, params: {n: 3, value: [1, 2, 3]}}
  b: {type: expression, params: {expr: ["t", "10*t"]}}
  g: {type: gain, params: {n: 2, k: [1, 1]}}
connections:
  - a.y[2] -> g.u[0]
  - b.y[1] -> g.u[1]
solver: {step: 0.5, stop: 1.0}
""")
    )
    assert np.allclose(res["g.y[0]"], 3.0)
    assert np.allclose(res["g.y[1]"], 10 * res.time)


def test_nonfinite_stops_the_run_naming_block_and_keeping_results(tmp_path):
    text = """\
blocks:
  i: {type: integrator, initial: {x: 1.0}}
  g: {type: gain, params: {k: 1.0e5}}
connections: [i.y -> g.u, g.y -> i.u]
solver: {step: 0.01, stop: 10.0, coupling: cosimulation}
"""
    res = api.run(scenario(text), out_dir=tmp_path)
    assert res.status == "failed"
    err = res.run["error"]
    assert re.search(
        r"non-finite value -?(inf|nan) in block '(g', output y|i', state x)\[0\]", err
    ), err
    rows = (tmp_path / "signals.csv").read_text().strip().splitlines()
    assert rows[0].startswith("time,")
    assert len(rows) - 1 == len(res.time) > 3
    assert np.all(np.isfinite(res.data))
    import json

    run = json.loads((tmp_path / "run.json").read_text())
    assert run["status"] == "failed" and run["t_end"] == pytest.approx(run["steps"] * 0.01)
    # g's output overflows in the output pass at t_end: its row is not recorded
    assert res.time[-1] == pytest.approx(run["t_end"] - 0.01)
    assert f"at t={run['t_end']:.6g} s" in err
    assert 0 < run["t_end"] < 10


def test_record_every_keeps_every_kth_point_and_the_last():
    res = api.run(scenario(MSD_PD, overrides=["solver.step=0.01", "solver.record_every=7"]))
    assert np.allclose(np.diff(res.time)[:-1], 0.07)
    assert res.time[-1] == pytest.approx(2.0)


def test_metrics_rmse_per_element():
    res = api.run(
        scenario("""\
blocks:
  a: {type: expression, params: {expr: ["sin(t)", "1"]}}
  b: {type: constant, params: {n: 2, value: 0}}
solver: {step: 0.001, stop: 6.283}
metrics:
  e: {rmse: [a.y, b.y]}
  e0: {rmse: ["a.y[0]", "b.y[0]"]}
""")
    )
    assert res.metrics["e[1]"] == pytest.approx(1.0)
    assert res.metrics["e0"] == pytest.approx(math.sqrt(0.5), rel=1e-3)


def test_a_bug_in_a_block_fails_the_run_naming_the_block(tmp_path):
    res = api.run(
        scenario("""\
blocks:
  s: {type: expression, params: {expr: "t"}}
  b: {type: test_buggy}
connections: [s.y -> b.u]
solver: {step: 0.1, stop: 1.0, coupling: cosimulation}
"""),
        out_dir=tmp_path,
    )
    assert res.status == "failed"
    assert "block 'b' failed in output at t=0.3 s: RuntimeError: boom" in res.run["error"]
    assert len(res.time) == 3


def test_a_bug_in_a_step_fails_the_run_naming_the_block_and_phase(tmp_path, engine):
    res = api.run(
        scenario("""\
blocks:
  s: {type: expression, params: {expr: "t + 0.05"}}
  b: {type: test_buggy_step}
connections: [s.y -> b.u]
solver: {step: 0.1, stop: 1.0}
"""),
        out_dir=tmp_path,
    )
    assert res.run["engine"] == engine
    assert res.status == "failed"
    assert "block 'b' failed in step at t=0.3 s: ZeroDivisionError" in res.run["error"]
    assert len(res.time) == 4  # the sweep steps b from 0.3 s with u(0.4 s) = 0.45


def test_finite_values_whose_sum_overflows_are_not_a_nonfinite_stop(tmp_path):
    import json

    res = api.run(
        scenario("""\
blocks:
  big: {type: constant, params: {n: 2, value: [1.0e308, 1.0e308]}}
  neg: {type: constant, params: {n: 2, value: [-1.0e308, -1.0e308]}}
solver: {step: 0.5, stop: 1.0}
metrics:
  d: {max_abs: [big.y, neg.y]}
"""),
        out_dir=tmp_path,
        plots=False,
    )
    assert res.status == "complete"
    metrics = json.loads((tmp_path / "metrics.json").read_text())  # strict JSON: inf -> null
    assert metrics == {"d[0]": None, "d[1]": None}


CHAIN = {
    "c": "  c: {type: constant, params: {value: 1.0}}",
    "i1": "  i1: {type: integrator}",
    "i2": "  i2: {type: integrator}",
}


@pytest.mark.parametrize("order", [("c", "i1", "i2"), ("i2", "i1", "c"), ("i1", "c", "i2")])
def test_gauss_seidel_does_not_depend_on_the_order_blocks_are_listed(order):
    text = "\n".join(
        [
            "blocks:",
            *(CHAIN[b] for b in order),
            "connections: [c.y -> i1.u, i1.y -> i2.u]",
            "solver: {step: 0.1, stop: 0.3, coupling: cosimulation}",
            "",
        ]
    )
    res = api.run(scenario(text))
    # producers step first: i2 sees i1's value at t + h over each step
    assert np.allclose(res["i2.y[0]"], [0.0, 0.01, 0.03, 0.06], atol=1e-15)


def test_gauss_seidel_sweep_passes_on_no_unsolved_loop_values():
    """i1 -> [s = i1 + 0.5 s] -> i2: s is a loop member; the sweep does not re-evaluate it
    with a half-updated loop (which would give i1(t+h) + 0.5 s(t)); i2 steps with the loop's
    solution at t_k, s = 2 i1(t_k)."""
    res = api.run(
        scenario("""\
blocks:
  c: {type: constant, params: {value: 1.0}}
  i1: {type: integrator}
  s: {type: sum, params: {signs: "++"}}
  g: {type: gain, params: {k: 0.5}}
  i2: {type: integrator}
connections: [c.y -> i1.u, i1.y -> s.u0, s.y -> g.u, g.y -> s.u1, s.y -> i2.u]
solver: {step: 0.1, stop: 0.5, loops: {mode: iterate}, coupling: cosimulation}
""")
    )
    assert np.allclose(res["s.y[0]"], 2 * res["i1.y[0]"], rtol=1e-9, atol=1e-12)
    assert np.allclose(res["i2.y[0]"], [0.0, 0.0, 0.02, 0.06, 0.12, 0.20], atol=1e-12)


@register("test_complex")
class ComplexOutput(StaticBlock):
    """Returns a complex number from t > 0.2 s: a value no block raises for."""

    inputs = (Port("u", 1),)
    outputs = (Port("y", 1),)

    def output(self, t, x, u, p):
        return ((u[0][0] * (1 + 1j) if t > 0.2 else u[0][0],),)


def test_a_value_that_is_not_a_real_number_names_its_block_and_port():
    res = api.run(
        scenario("""\
blocks:
  s: {type: expression, params: {expr: "t"}}
  odd: {type: test_complex}
  p: {type: integrator}
connections: [s.y -> odd.u, odd.y -> p.u]
solver: {step: 0.05, stop: 1.0, algorithm: jacobi, coupling: cosimulation}
""")
    )
    assert res.status == "failed"
    err = res.run["error"]
    assert re.search(r"block 'odd'.* output y\[0\] is \(0\.25\+0\.25j\), not a real", err), err


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_noise_adds_the_sample_of_the_previous_instant_under_both_algorithms(algorithm):
    """y[k] = u[k] + w(k - 1): the noise seen at t_k was drawn at t_(k-1), whatever steps
    before the noise block (here a plant that advances first in the sweep)."""
    from blocks.discrete import noise_values, splitmix64

    res = api.run(
        scenario(f"""\
blocks:
  c: {{type: constant, params: {{value: 2.0}}}}
  plant: {{type: integrator}}
  n: {{type: noise, params: {{n: 1, sigma: [0.5], seed: 7}}}}
  mon: {{type: gain, params: {{k: 1.0}}}}
connections: [c.y -> plant.u, plant.y -> n.u, plant.y -> mon.u]
solver: {{step: 0.01, stop: 0.3, algorithm: {algorithm}}}
""")
    )
    w = res["n.y[0]"] - res["mon.y[0]"]
    expect = [noise_values(splitmix64(7), k - 1, [0.0], [0.5])[0] for k in range(len(w))]
    assert np.allclose(w, expect, rtol=0, atol=1e-12)
    assert np.allclose(res["mon.y[0]"], 2.0 * res.time, rtol=0, atol=1e-12)


def test_metrics_of_one_signal_min_max_final_and_max_abs():
    res = api.run(
        scenario("""\
blocks:
  s: {type: expression, params: {expr: ["sin(2*pi*t)", "t - 0.3"]}}
  z: {type: constant, params: {n: 2, value: 0.0}}
metrics:
  lo: {min: s.y}
  hi: {max: "s.y[1]"}
  end: {final: s.y}
  peak: {max_abs: s.y}
  gap: {max_abs: [s.y, z.y]}
solver: {step: 0.01, stop: 1.0}
""")
    )
    y = res.signal("s.y")
    m = res.metrics
    assert m["lo[0]"] == y[:, 0].min() and m["lo[1]"] == pytest.approx(-0.3)
    assert m["hi"] == pytest.approx(0.7) and m["end[1]"] == pytest.approx(0.7)
    assert m["peak[0]"] == np.abs(y[:, 0]).max() == m["gap[0]"]


@pytest.mark.parametrize(
    "spec, pattern",
    [("{min: [a.y, b.y]}", "min takes one signal"), ("{rmse: a.y}", "rmse takes a list of two")],
)
def test_metric_arity_errors(spec, pattern):
    from cosim.errors import ScenarioError

    with pytest.raises(ScenarioError, match=pattern):
        scenario(f"""\
blocks:
  a: {{type: constant}}
  b: {{type: constant}}
metrics:
  m: {spec}
solver: {{step: 0.1, stop: 1.0}}
""")
