"""A block at its own ``sample_time`` with a zero-order hold (cosim.engine.rates): the
staircase, the sampled-data loop against its exact discretization, a continuous block at
``Ts`` against its own RK4, ``Ts = h`` bit for bit as without the key, every block family
under both algorithms, couplings and every engine, and the errors."""

from __future__ import annotations

import math
import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import cont2discrete

from cosim import api
from cosim.engine.master import Master
from cosim.engine.rates import sampled
from cosim.errors import ScenarioError

ROOT = Path(__file__).resolve().parents[2]
ALGORITHMS = ("jacobi", "gauss-seidel")
COUPLINGS = ("monolithic", "cosimulation")


def load(text: str, *sets: str, base_dir: str | None = None):
    kw = {"base_dir": base_dir} if base_dir else {}
    return api.loads(textwrap.dedent(text), filename="test.yaml", overrides=list(sets), **kw)


def run(sc, engine: str = "interpreted") -> tuple[Master, dict[str, np.ndarray]]:
    dg = api.validate(sc)
    dg.scenario.solver.engine = engine
    m = Master(dg)
    rr, _ = api.simulate(dg, master=m)
    assert rr.status == "complete", rr.error
    data = np.frombuffer(rr.data).reshape(-1, len(rr.columns))
    return m, {c: data[:, i] for i, c in enumerate(rr.columns)}


def same_bits(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        np.array_equal(a[k].view(np.int64), b[k].view(np.int64)) for k in a
    )


STAIRS = """\
blocks:
  src: {type: expression, params: {expr: "sin(7*t) + 0.3*cos(31*t)"}}
  g: {type: gain, params: {k: 2.5}, sample_time: 0.01}
  d: {type: unit_delay, sample_time: 0.01}
connections:
  - src.y -> g.u
  - g.y -> d.u
solver: {step: 0.001, stop: 0.2}
"""


@pytest.mark.parametrize("coupling", COUPLINGS)
@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_a_sampled_gain_is_the_staircase_of_its_input_and_a_delay_one_sample_late(
    algorithm, coupling
):
    sc = load(STAIRS, f"solver.algorithm={algorithm}", f"solver.coupling={coupling}")
    _, r = run(sc)
    t, N = r["time"], 10
    j = np.arange(len(t))
    tk = (j - j % N) * 1e-3  # the sample instant t_k <= t of each communication point
    u_k = np.sin(7 * tk) + 0.3 * np.cos(31 * tk)
    # y(t) = k u(t_k) on [t_k, t_k + Ts): the input of the sample instant itself (feedthrough)
    assert np.max(np.abs(r["g.y[0]"] - 2.5 * u_k)) < 1e-14
    assert np.array_equal(r["g.y[0]"], 2.5 * r["src.y[0]"][j - j % N])  # the engine's own u
    assert len(set(r["g.y[0]"][:N])) == 1 and r["g.y[0]"][N] != r["g.y[0]"][N - 1]
    # a unit delay at the same rate: the gain's previous sample, one sample (Ts) late
    prev = np.where(j >= N, r["g.y[0]"][np.maximum(j - j % N - N, 0)], 0.0)
    assert np.array_equal(r["d.y[0]"], prev)


PD = """\
blocks:
  plant: {type: mass_spring_damper, params: {m: 1.0, b: 4.0, k: 400.0}, initial: {q: 0.2}}
  ctrl: {type: matrix_gain, params: {K: [[-100.0, -12.0]]}, sample_time: 0.02}
connections:
  - plant.q -> ctrl.u[0]
  - plant.qd -> ctrl.u[1]
  - ctrl.y -> plant.f
solver: {step: 0.005, stop: 2.0}
"""


def exact_sampled_pd(Ts: float, n: int) -> np.ndarray:
    """q (m), qd (m/s) at the samples of ``q'' + 4 q' + 400 q = f`` under the PD
    ``f[k] = -K x[k]`` held over each sample: the plant's exact ZOH discretization over
    ``Ts`` (scipy), closed at the samples, ``x[k+1] = (Ad - Bd K) x[k]``."""
    A, B = np.array([[0.0, 1.0], [-400.0, -4.0]]), np.array([[0.0], [1.0]])
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), Ts, method="zoh")
    K = np.array([[100.0, 12.0]])
    x, out = np.array([0.2, 0.0]), []
    for _ in range(n):
        out.append(x)
        x = (Ad - Bd @ K) @ x
    return np.array(out)


@pytest.mark.parametrize("coupling", COUPLINGS)
def test_a_sampled_pd_converges_to_the_exact_sampled_data_loop_at_order_4(coupling):
    # the plant at h, the PD at Ts = N h: the engine's RK4 at the samples against the
    # exact discretization of the sampled-data loop, as h shrinks
    Ts = 0.02
    ref = exact_sampled_pd(Ts, 101)
    errors = []
    for N in (4, 8, 16):
        sc = load(PD, f"solver.step={Ts / N!r}", f"solver.coupling={coupling}")
        _, r = run(sc)
        got = np.column_stack([r["plant.q[0]"][::N], r["plant.qd[0]"][::N]])
        assert got.shape == ref.shape
        errors.append(np.max(np.abs(got - ref)))
        # the force at a sample is -K x(t_k) of that very instant (feedthrough), then held
        f, q, qd = r["ctrl.y[0]"], r["plant.q[0]"], r["plant.qd[0]"]
        assert np.array_equal(f[::N], -100.0 * q[::N] + -12.0 * qd[::N])
        assert np.array_equal(f[1:N], np.full(N - 1, f[0]))
    assert errors[0] < 1e-5 and np.ptp(ref[:, 0]) > 0.2
    orders = [math.log2(a / b) for a, b in zip(errors, errors[1:])]
    assert all(3.8 < p < 4.2 for p in orders), (errors, orders)


FIRST_ORDER = """\
blocks:
  src: {type: expression, params: {expr: "1 + sin(5*t)"}}
  lag: {type: first_order, params: {T: 0.02}, sample_time: 0.01}
connections:
  - src.y -> lag.u
solver: {step: 0.001, stop: 0.5, coupling: COUPLING}
"""


@pytest.mark.parametrize("coupling", COUPLINGS)
def test_a_sampled_continuous_block_is_its_own_rk4_with_step_ts(coupling):
    Ts, T = 0.01, 0.02
    _, r = run(load(FIRST_ORDER.replace("COUPLING", coupling)))
    # RK4 on T x' = u - x with u held: x[k+1] = R x[k] + (1 - R) u[k], R = the RK4
    # polynomial of z = -Ts/T
    z = -Ts / T
    R = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    t = np.arange(0.0, 0.5 + 1e-12, Ts)
    x = [0.0]
    for tk in t[:-1]:
        x.append(R * x[-1] + (1 - R) * (1 + math.sin(5 * tk)))
    assert np.max(np.abs(r["lag.y[0]"][::10] - x)) < 1e-14
    # the same as the block alone with the communication step Ts (with the inputs of t_k:
    # jacobi), bit for bit
    coarse = load(
        FIRST_ORDER.replace("COUPLING", "cosimulation"),
        "solver.step=0.01",
        "solver.algorithm=jacobi",
    )
    coarse.blocks["lag"].sample_time = None
    _, rc = run(coarse)
    assert np.array_equal(r["lag.y[0]"][::10], rc["lag.y[0]"])
    # between samples the output holds
    assert np.array_equal(r["lag.y[0]"][11:20], np.full(9, r["lag.y[0]"][10]))


@pytest.mark.parametrize("coupling", COUPLINGS)
def test_a_sample_time_equal_to_the_step_gives_todays_bits(coupling):
    path = ROOT / "scenarios" / "demo" / "msd_pd.yaml"
    sets = ["solver.stop=0.5", f"solver.coupling={coupling}"]
    _, a = run(api.load(path, sets))
    keyed = api.load(path, sets)
    for bs in keyed.blocks.values():  # the block-level key, as the loader stores it
        bs.sample_time = 0.001 * (1 + 1e-12)  # h, to rounding
    m, b = run(keyed)
    assert not sampled(m.dg) and same_bits(a, b)


FAMILIES = """\
blocks:
  src: {type: expression, params: {expr: "sin(3*t)"}}
  gain: {type: gain, params: {k: 2.0}, sample_time: 0.004}
  lag: {type: first_order, params: {T: 0.05}, sample_time: 0.006}
  noise: {type: noise, params: {n: 1, sigma: 0.1, seed: 3}, sample_time: 0.004}
  delay: {type: unit_delay, sample_time: 0.004}
  plant: {type: mass_spring_damper, params: {m: 1.0, b: 2.0, k: 10.0}}
connections:
  - src.y -> gain.u
  - gain.y -> noise.u
  - noise.y -> lag.u
  - lag.y -> delay.u
  - delay.y -> plant.f
solver: {step: 0.002, stop: 0.3}
"""


@pytest.mark.parametrize("coupling", COUPLINGS)
@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_every_native_family_sampled_gives_the_interpreters_bits_in_python_and_c(
    algorithm, coupling
):
    sets = (f"solver.algorithm={algorithm}", f"solver.coupling={coupling}")
    _, ri = run(load(FAMILIES, *sets))
    for engine in ("python", "compiled"):
        m, rc = run(load(FAMILIES, *sets), engine)
        assert same_bits(ri, rc), engine
        assert m.engine_used == ("c" if engine == "compiled" else "python"), m.engine_note
        assert not m.compiled.called  # every sampled block inlined
    assert set(sampled(m.dg)) == {"gain", "lag", "noise", "delay"}
    # each holds between its samples (the lag at 3 steps, the others at 2)
    for name, n in (("gain", 2), ("noise", 2), ("lag", 3), ("delay", 2)):
        y = ri[f"{name}.y[0]"]
        assert all(np.all(y[k : k + n] == y[k]) for k in range(0, len(y) - n, n)), name
    assert np.ptp(ri["plant.q[0]"]) > 0.0


def test_gauss_seidel_samples_the_inputs_of_t_k_not_those_of_the_sweep():
    # a continuous block at Ts after a faster continuous block in the sweep: it integrates the
    # input of the sample instant (as under jacobi), not the one its producer moved on to
    text = """\
    blocks:
      src: {type: constant, params: {value: 1.0}}
      a: {type: integrator}
      b: {type: integrator, sample_time: 0.02}
    connections: [src.y -> a.u, a.y -> b.u]
    solver: {step: 0.01, stop: 0.1, algorithm: ALG, coupling: cosimulation}
    """
    runs = [run(load(text.replace("ALG", alg)))[1] for alg in ALGORITHMS]
    assert same_bits(runs[0], runs[1])
    t, y = runs[0]["time"], runs[0]["b.y[0]"]
    # b[k+1] = b[k] + Ts a(t_k) with a(t) = t: b at t_k = Ts^2 (0 + 1 + ... + (k-1))
    k = np.arange(len(t)) // 2  # the sample each row holds
    assert np.allclose(y, 0.02 * 0.02 * k * (k - 1) / 2, rtol=0, atol=1e-15)


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_a_sampled_fmu_steps_by_ts_as_its_python_twin(algorithm, tmp_path):
    text = """\
    blocks:
      tau: {type: expression, params: {expr: ["0.2*sin(3*t)", "-0.3*cos(2*t)"]}}
      ext: {type: constant, params: {n: 2, value: [0.01, 0.005]}}
      py: {type: robot2dof, params: {ext_sign: -1.0, substeps: 3}, initial: {q: [1.0, 0.2]},
           sample_time: 0.01}
      fmu: {type: fmu, params: {plant: robot2dof, fmi_version: 2,
            parameters: {ext_sign: -1.0, substeps: 3}}, initial: {q: [1.0, 0.2]},
            sample_time: 0.01}
    connections: [tau.y -> py.tau, ext.y -> py.tau_ext, tau.y -> fmu.tau, ext.y -> fmu.tau_ext]
    solver: {step: 0.002, stop: 0.4, algorithm: ALG}
    """.replace("ALG", algorithm)
    _, ri = run(load(text, base_dir=str(tmp_path)))
    for port in ("q[0]", "q[1]", "qd[0]", "qdd[1]"):
        a, b = ri[f"fmu.{port}"], ri[f"py.{port}"]
        assert np.max(np.abs(a - b)) <= 1e-12 * max(1.0, np.max(np.abs(b))), port
        assert np.all(a[1:5] == a[0]) and a[5] != a[4]  # held over the 5 steps of a sample
    m, rc = run(load(text, base_dir=str(tmp_path)), "compiled")
    assert same_bits(ri, rc)
    # C does not drive an FMU at its own rate: the generated Python runs, and says why
    assert m.engine_used == "python"
    assert "block 'fmu' runs at its own sample_time of 0.01 s" in m.engine_note


@pytest.mark.parametrize(
    ("key", "pattern"),
    [
        (
            "sample_time: 0.0025",
            r"test.yaml:4: .*block 'g' \(gain\): sample_time 0.0025 s is not a whole multiple "
            r"of the communication step solver.step = 0.001 s; the nearest multiples are "
            r"0.002 s \(2 steps\) and 0.003 s \(3 steps\)",
        ),
        ("sample_time: 0.0004", r"test.yaml:4: .*nearest multiples are 0.001 s \(1 step\)"),
        ("sample_time: -1", r"test.yaml:4: .*'sample_time' must be a positive number of seconds"),
        ("sample_time: fast", r"'sample_time' must be a positive number of seconds, got 'fast'"),
    ],
)
def test_a_sample_time_off_the_grid_is_refused_with_the_nearest_multiples(key, pattern):
    text = f"""\
    blocks:
      src: {{type: constant, params: {{value: 1.0}}}}
      g: {{type: gain,
           {key}}}
    connections: [src.y -> g.u]
    solver: {{step: 0.001, stop: 0.01}}
    """
    with pytest.raises(ScenarioError, match=pattern):
        api.validate(load(text))


def test_a_discrete_blocks_own_sample_time_must_agree_with_the_key():
    text = """\
    blocks:
      src: {type: constant, params: {value: 1.0}}
      d: {type: unit_delay, params: {sample_time: 0.003}, sample_time: 0.002}
    connections: [src.y -> d.u]
    solver: {step: 0.001, stop: 0.01}
    """
    with pytest.raises(ScenarioError, match=r"sample_time 0.002 s contradicts its parameter"):
        api.validate(load(text))
    api.validate(load(text.replace("0.003", "0.002")))  # the same period twice: fine


LOOP = """\
blocks:
  a: {type: gain, params: {k: 0.5}, sample_time: 0.002}
  b: {type: sum, params: {signs: "++"}}
  one: {type: expression, params: {expr: "1 + t"}}
connections: [one.y -> b.u0, a.y -> b.u1, b.y -> a.u]
solver: {step: 0.001, stop: 0.01, loops: {mode: iterate}}
"""


@pytest.mark.parametrize("coupling", ["monolithic", "auto", "cosimulation"])
def test_a_sampled_block_inside_an_algebraic_loop_runs_under_every_coupling(coupling):
    """y = 0.5 (1 + t_k + y) solved at each sample instant t_k = 2 k ms, y = 1 + t_k, and
    held between: the zero-order hold breaks the loop over the RK4 stages, so monolithic
    (asked for, or chosen by auto: no FMU) runs it, with cosimulation's numbers."""
    m, r = run(load(LOOP, f"solver.coupling={coupling}"))
    t = r["time"]
    tk = np.floor(t / 0.002 + 1e-9) * 0.002  # the last sample instant
    assert np.allclose(r["a.y[0]"], 1.0 + tk, atol=1e-9, rtol=0)
    assert m.coupling == ("cosimulation" if coupling == "cosimulation" else
                                        "monolithic")  # fmt: skip


def test_a_bad_sample_time_is_the_only_problem_reported():
    """A bad sample_time is one problem: the block's connections (to a block that exists)
    are not also reported as to 'no block'."""
    text = STAIRS.replace("sample_time: 0.01}\n  d", "sample_time: fast}\n  d")
    with pytest.raises(ScenarioError) as e:
        api.validate(load(text))
    assert len(e.value.problems) == 1, e.value.problems
    assert "'sample_time' must be a positive number of seconds, got 'fast'" in str(e.value)


def test_a_sample_time_longer_than_the_run_is_noted_and_samples_once():
    text = STAIRS.replace("g: {type: gain, params: {k: 2.5}, sample_time: 0.01}",
                          "g: {type: gain, params: {k: 2.5}, sample_time: 1.0e+9}")  # fmt: skip
    sc = load(text)
    assert any("block 'g': sample_time 1e+09 s is longer than the run" in n and
               "samples once, at t = 0 s" in n for n in sc.notes)  # fmt: skip
    _, r = run(sc)
    assert np.all(r["g.y[0]"] == r["g.y[0]"][0]) and r["g.y[0]"][0] == 2.5 * r["src.y[0]"][0]
    assert not any("longer than the run" in n for n in load(STAIRS).notes)


def test_set_sample_time_sets_the_block_key_or_a_discrete_blocks_parameter():
    """--set g.sample_time=0.005 gives the gain (no such parameter) the block-level key: the
    same bits as the key in the file; for unit_delay, whose type has the parameter, --set sets
    the parameter (it wins), which then must agree with the key."""
    in_file = STAIRS.replace("sample_time: 0.01}\n  d", "sample_time: 0.005}\n  d")
    sc = load(STAIRS, "g.sample_time=0.005")
    assert sc.blocks["g"].sample_time == 0.005 and "sample_time" not in sc.blocks["g"].params
    assert same_bits(run(sc)[1], run(load(in_file))[1])
    sc = load(STAIRS, "d.sample_time=0.01")
    assert sc.blocks["d"].params["sample_time"] == 0.01 and sc.blocks["d"].sample_time == 0.01
    with pytest.raises(ScenarioError, match=r"contradicts its parameter sample_time = 0.02"):
        api.validate(load(STAIRS, "d.sample_time=0.02"))
    with pytest.raises(ScenarioError, match=r"<command line>.*'sample_time' must be a positive"):
        load(STAIRS, "g.sample_time=-1")


def test_the_shipped_1khz_demo_runs_its_controller_at_10_plant_steps_in_c():
    sc = api.load(ROOT / "scenarios" / "demo" / "msd_pd_1khz.yaml", ["solver.stop=0.05"])
    m, r = run(sc, "compiled")
    assert m.engine_used == "c" and sampled(m.dg) == {"ctrl": (10, 0.001)}
    f = r["ctrl.f[0]"]  # recorded every 10 steps: one row per sample, each a new value
    assert len(set(f[:5])) == 5


def test_the_analysis_refuses_a_block_at_its_own_rate_naming_it_and_the_hold():
    """A zero-order hold has no continuous-time linear model; the analysis says so, naming
    the block, its sample time and what to do, instead of treating it as continuous."""
    from cosim.analysis.linearize import LinearizationError, linearize

    path = ROOT / "scenarios" / "demo" / "msd_pd_1khz.yaml"
    dg = api.validate(api.load(path))
    sampled = next(n for n, b in dg.scenario.blocks.items() if b.sample_time)
    with pytest.raises(LinearizationError) as e:
        linearize(dg, ["ref.y"], ["plant.q"])
    msg = str(e.value)
    assert f"block '{sampled}'" in msg and "own sample_time" in msg and "zero-order hold" in msg
