"""The compiled engine (cosim.compiled.generator) gives the interpreter's floats, bit for bit."""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cosim import api
from cosim.compiled.program import Program
from cosim.compiled.trace import trace_block
from cosim.engine.block import SUBSTEPS, ContinuousBlock, Param, Port, State, StaticBlock
from cosim.engine.master import Master
from cosim.engine.registry import block_types, register
from cosim.engine.symbolic import Sym, apply
from cosim.testing import make_params, traced_block
from tests.cosim.conftest import scenario

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = sorted(p for p in (ROOT / "scenarios").rglob("*.yaml") if "fragments" not in p.parts)


def bits(v: float) -> int:
    """The float's bit pattern; every NaN counts as one value (payloads may differ)."""
    return -1 if v != v else struct.unpack("<q", struct.pack("<d", v))[0]


def same_bits(a, b) -> bool:
    a, b = np.asarray(a, dtype=float).ravel(), np.asarray(b, dtype=float).ravel()
    return a.shape == b.shape and all(bits(x) == bits(y) for x, y in zip(a, b))


def run_both(sc, engines=("interpreted", "compiled")):
    out = {}
    for engine in engines:
        dg = api.validate(sc)
        dg.scenario.solver.engine = engine
        m = Master(dg)
        rr, _ = api.simulate(dg, master=m)
        out[engine] = (m, rr)
    return out


#: one scenario of each kind, their first 1.5 s, in the quick suite; every shipped scenario,
#: long ones whole, under the ``slow`` marker (CI runs both: .ci/run)
QUICK = ("demo/msd_pd.yaml", "architectures/peb.yaml", "delay/dfr_20ms.yaml", "paper/proposed.yaml")


def _scenario_params() -> list:
    quick = [pytest.param(ROOT / "scenarios" / q, True, id=f"quick-{Path(q).stem}") for q in QUICK]
    every = [pytest.param(p, False, id=p.stem, marks=pytest.mark.slow) for p in SCENARIOS]
    return quick + every


@pytest.mark.parametrize(("path", "quick"), _scenario_params())
def test_every_shipped_scenario_compiles_to_the_interpreters_bits(path, quick):
    # long runs (and the quick suite's): their first 1.5 s; the URDF arms, whose interpreter
    # takes some 25 ms a step for a 7-DOF arm: their first 0.3 s
    short = quick or "paper" in path.parts or "delay" in path.parts
    stop = "0.3" if "urdf" in path.parts else "1.5" if short else None
    sc = api.load(path, [f"solver.stop={stop}"] if stop else None)
    runs = run_both(sc, ("interpreted", "python", "compiled"))
    _, ri = runs["interpreted"]
    for engine in ("python", "compiled"):
        mc, rc = runs[engine]
        assert ri.status == rc.status == "complete"
        assert ri.columns == rc.columns
        a, b = np.frombuffer(ri.data), np.frombuffer(rc.data)
        assert a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64)), engine
        assert ri.loop_stats == rc.loop_stats
    # every block is inlined except the FMUs, which are called; C makes the FMUs' calls
    # itself (cosim.compiled.fmu_code); the packet channels are traced (their shift register)
    called = {n for n, nd in mc.dg.nodes.items() if nd.block.type_name == "fmu"}
    assert {c.split(".")[0] for c in mc.compiled.called} == called
    assert runs["python"][0].engine_used == "python"
    assert mc.engine_used == "c", mc.engine_note


def test_the_loops_invariant_work_is_hoisted_out_of_the_iteration():
    """The robots' and controllers' sin/cos depend on the states only: none is left inside
    the Newton iteration of the paper's loop, which holds only what depends on its unknowns."""
    dg = api.validate(api.load(ROOT / "scenarios/paper/printed/proposed_noise.yaml"))
    m = Master(dg)
    m._compile()
    lines = m.compiled.source.splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.strip().startswith("for k in range"))
    w = next(i for i in range(k, len(lines)) if lines[i].strip() == "while True:")
    indent = len(lines[w]) - len(lines[w].lstrip())
    body = []
    for ln in lines[w + 1 :]:
        if ln.strip() and len(ln) - len(ln.lstrip()) <= indent:
            break
        body.append(ln)
    text = "\n".join(body)
    assert "L0_z0" in text  # the loop's pass is inlined here
    assert "sin(" not in text and "cos(" not in text
    assert "noise_values" not in text  # the sensors' noise is drawn once per step


# -- the tracer on its own ---------------------------------------------------------------------

SPECIAL = [0.0, -0.0, 1.0, -1.0, 2.0, 0.5, 1e308, -1e-310, math.inf, -math.inf, math.nan]
leaf = st.one_of(st.sampled_from(["x", "y", "z"]), st.sampled_from(SPECIAL), st.floats())
OPS = ["+", "-", "*", "/", "neg", "sin", "abs", "sel"]


def tree(depth):
    if depth == 0:
        return leaf
    sub = tree(depth - 1)
    return st.one_of(leaf, st.tuples(st.sampled_from(OPS), sub, sub))


def evaluate(node, env, sin):
    from cosim.engine.symbolic import select

    if isinstance(node, str):
        return env[node]
    if isinstance(node, float):
        return node
    op, a, b = node
    a, b = evaluate(a, env, sin), evaluate(b, env, sin)
    if op == "+":
        return a + b
    if op == "-":
        return a - b
    if op == "*":
        return a * b
    if op == "/":
        return a / b if (b.__class__ is Sym or b != 0.0) else a
    if op == "neg":
        return -a
    if op == "sin":
        return sin(a) if (a.__class__ is Sym or math.isfinite(a)) else a
    if op == "abs":
        return abs(a)
    return (
        select(a > b, a, b) if (a.__class__ is Sym or b.__class__ is Sym) else (a if a > b else b)
    )


@settings(max_examples=300, deadline=None)
@given(tree(4), st.lists(st.sampled_from(SPECIAL) | st.floats(), min_size=3, max_size=3))
def test_traced_arithmetic_gives_the_same_bits_as_floats(node, vals):
    """Random expressions over special values (signed zeros, 1, -1, inf, NaN): the generated
    code, with its shared subexpressions and rewritten identities, gives Python's floats."""
    from cosim.engine import symbolic

    P = Program()
    env = {v: Sym(v, P) for v in "xyz"}
    try:
        sym = evaluate(node, env, symbolic.sin)
    except ZeroDivisionError:
        return
    result = P.fmt(sym)
    P.items[0:0] = [(1, "x, y, z = args")]
    P.line(f"return {result}")
    P.optimize()
    src, _ = P.render("def f(args):")
    ns: dict = {}
    exec(compile(src, "<test>", "exec"), {k: v for k, v in P.glb.items() if v is not None}, ns)
    fenv = dict(zip("xyz", vals))
    try:
        want = evaluate(node, fenv, math.sin)
    except (ZeroDivisionError, ValueError, OverflowError):
        return  # symbolic guards differ from the float ones only where floats raise
    try:
        got = ns["f"](vals)
    except (ZeroDivisionError, ValueError, OverflowError):
        return  # where the float evaluation's guards (b != 0, finite sin) stepped in
    assert bits(got) == bits(want), src


def test_an_untraceable_branch_is_called_not_traced():
    """A block that branches on a value is called as a method; its result is the same."""
    res_i = api.run(scenario(STEP_SOURCE, overrides=["solver.engine=interpreted"]))
    res_c = api.run(scenario(STEP_SOURCE))
    assert same_bits(res_i.data, res_c.data)
    for coupling, method in (("monolithic", "i.derivative"), ("cosimulation", "i.step")):
        dg = api.validate(scenario(STEP_SOURCE, overrides=[f"solver.coupling={coupling}"]))
        m = Master(dg)
        m._compile()
        assert "s.output" in m.compiled.called and method in m.compiled.traced


STEP_SOURCE = """\
blocks:
  s: {type: expression, params: {expr: "log(t + 1)"}}
  i: {type: integrator}
connections: [s.y -> i.u]
solver: {step: 0.1, stop: 1.0}
"""


# -- every block type, traced against its own methods ------------------------------------------

MUST_TRACE = {
    "chirp",
    "saturation",
    "step",
    "adaptive_master_controller",
    "adaptive_slave_controller",
    "conventional_slave_controller",
    "constant",
    "contact",
    "deadzone",
    "environment_impedance",
    "first_order",
    "force_channel",
    "gain",
    "impedance",
    "integrator",
    "local_force_feedback",
    "mass_spring_damper",
    "matrix_gain",
    "noise",
    "operator_impedance",
    "passivity_controller",
    "passivity_observer",
    "pd_controller",
    "tdpn_controller",
    "pid",
    "robot2dof",
    "state_space",
    "sum",
    "transfer_function",
    "unit_delay",
    "wave_master",
    "wave_slave",
}


def _values(rng, n):
    """Inputs near the blocks' branch points (dead band +-15, boundary layer +-0.1) and
    elsewhere."""
    pool = np.array([0.0, -0.0, 15.0, -15.0, 0.1, -0.1, 1.0, -1.0])
    v = rng.uniform(-20.0, 20.0, n)
    pick = rng.random(n) < 0.3
    v[pick] = rng.choice(pool, pick.sum())
    return [float(e) for e in v]


LIBRARY = sorted(
    n for n, cls in block_types().items() if cls.__module__.startswith("blocks.")
)  # the block library (not the test blocks registered by other test modules)


@pytest.mark.parametrize("name", LIBRARY)
def test_each_block_type_traces_to_its_own_floats(name):
    cls = block_types()[name]
    blk = cls()
    tb, p = traced_block(blk, h=1e-3)
    if name in MUST_TRACE:
        assert tb.output is not None and (tb.step is not None or not blk.has_state), name
    rng = np.random.default_rng(abs(hash(name)) % 2**32)
    sizes = [blk.port_size(port, p) for port in blk.inputs]
    x0 = blk.initial_state(p, {}) if blk.has_state else []
    for _ in range(200):
        t = float(rng.uniform(0.0, 5.0))
        u = [tuple(_values(rng, n)) for n in sizes]
        x = [float(v) for v in (np.asarray(x0) + rng.normal(0.0, 0.3, len(x0)))]
        if name == "noise":
            x[-1] = float(rng.integers(-1, 100))
        if tb.output is not None:
            want = blk.output(t, list(x), u, p)
            got = tb.output(t, list(x), u)
            assert all(same_bits(a, b) for a, b in zip(want, got)), (name, t, x, u)
        if tb.step is not None:
            t = round(t, 3)  # a communication point: one noise sample per step
            want = blk.step(t, 1e-3, list(x), u, p)
            got = tb.step(t, 1e-3, list(x), u)
            assert same_bits(want, got), (name, t, x, u)


def test_paper_blocks_with_their_alternatives_trace_too():
    """The parameters that switch a decision of the paper (docs/paper-notes.md) keep the block
    compiled."""
    cases = [
        ("robot2dof", {"coriolis": "printed", "substeps": 3, "b": [0.1, 0.2]}),
        ("adaptive_master_controller", {"adaptation_regressor": "Y_m"}),
        ("adaptive_slave_controller", {"E_s_term": "regressor", "theta_s0_mode": "as_printed"}),
        ("impedance", {"mass_term": "none", "role": "environment"}),
        ("conventional_slave_controller", {"variant": "slotine_li"}),
    ]
    rng = np.random.default_rng(5)
    for name, params in cases:
        blk = block_types()[name]()
        p = make_params(blk, **params)
        blk.configure("b", p, ".")
        sizes = [blk.port_size(port, p) for port in blk.inputs]
        x0 = blk.initial_state(p, {})
        tb = trace_block(blk, p, sizes, len(x0), 1e-3)
        assert tb.output is not None and tb.step is not None, name
        for _ in range(50):
            u = [tuple(_values(rng, n)) for n in sizes]
            x = list(x0)
            assert all(
                same_bits(a, b) for a, b in zip(blk.output(0.2, x, u, p), tb.output(0.2, x, u))
            ), name
            assert same_bits(blk.step(0.2, 1e-3, x, u, p), tb.step(0.2, 1e-3, x, u)), name


def test_engine_is_a_solver_choice_and_reported(tmp_path):
    import json

    res = api.run(scenario(STEP_SOURCE, overrides=["solver.engine=interpreted"]), out_dir=tmp_path)
    assert json.loads((tmp_path / "run.json").read_text())["engine"] == "interpreted"
    assert res.run["engine"] == "interpreted"
    assert api.run(scenario(STEP_SOURCE)).run["engine"] == "python"  # log can fail: called
    sin_source = scenario(STEP_SOURCE.replace("log(t + 1)", "sin(t + 1)"))
    assert api.run(sin_source).run["engine"] == "c"


# -- the C backend -------------------------------------------------------------------------------

NOISE = """\
blocks:
  c: {type: expression, params: {expr: ["sin(t)", "cos(3*t)"]}}
  a: {type: noise, params: {seed: SEED_A, sigma: [0.5, 2.0], mean: [0.1, -1.0],
                            sample_time: 0.01}}
  b: {type: noise, params: {seed: SEED_B, sigma: 1.0}}
  i: {type: integrator, params: {n: 2}}
connections: [c.y -> a.u, a.y -> b.u, b.y -> i.u]
solver: {step: 0.01, stop: 0.5}
"""


@pytest.mark.parametrize("seeds", [(0, 1), (7, 999_999), (-3, 123_456)])
def test_c_noise_draws_the_interpreters_numbers(seeds, tmp_path, monkeypatch):
    """The C splitmix64 / Box-Muller, with a sample per step (sample_time = h) and per
    communication step (sample_time 0, counting from the held index)."""
    monkeypatch.setenv("TELEOP_COSIM_CACHE", str(tmp_path))
    text = NOISE.replace("SEED_A", str(seeds[0])).replace("SEED_B", str(seeds[1]))
    runs = run_both(scenario(text), ("interpreted", "compiled"))
    (_, ri), (mc, rc) = runs["interpreted"], runs["compiled"]
    assert mc.engine_used == "c", mc.engine_note
    assert same_bits(np.frombuffer(ri.data), np.frombuffer(rc.data))


def test_c_library_is_cached_and_rebuilt_when_the_code_changes(tmp_path, monkeypatch):
    from cosim.compiled import reuse

    monkeypatch.setenv("TELEOP_COSIM_CACHE", str(tmp_path))
    monkeypatch.setattr(reuse, "_KEPT", type(reuse._KEPT)())  # the disk cache, not memory
    for _ in range(2):
        assert (
            api.run(scenario(NOISE.replace("SEED_A", "1").replace("SEED_B", "2"))).run["engine"]
            == "c"
        )
    assert len(list((tmp_path / "codegen").glob("*.so"))) == 1
    # another seed is a run-time constant: the same library
    api.run(scenario(NOISE.replace("SEED_A", "1").replace("SEED_B", "3")))
    assert len(list((tmp_path / "codegen").glob("*.so"))) == 1
    # other code (every second point recorded): another library
    text = NOISE.replace("SEED_A", "1").replace("SEED_B", "3")
    api.run(scenario(text, overrides=["solver.record_every=2"]))
    assert len(list((tmp_path / "codegen").glob("*.so"))) == 2


def test_without_a_c_compiler_the_generated_python_runs(monkeypatch):
    import fmus.build
    from cosim.compiled import reuse
    from fmus.build import CompilerNotFoundError

    monkeypatch.setattr(reuse, "_KEPT", type(reuse._KEPT)())  # no C program kept in memory

    def none():
        raise CompilerNotFoundError("no C compiler here")

    monkeypatch.setattr(fmus.build, "find_compiler", none)
    res = api.run(scenario(NOISE.replace("SEED_A", "1").replace("SEED_B", "5")))
    assert res.status == "complete"
    assert res.run["engine"] == "python" and "no C compiler" in res.run["engine_note"]


def test_a_diagram_without_states_or_loops_compiles():
    res = api.run(
        scenario("""\
blocks:
  c: {type: constant, params: {value: 2.0}}
  g: {type: gain, params: {k: -1.5}}
connections: [c.y -> g.u]
solver: {step: 0.5, stop: 1.0}
""")
    )
    assert res.run["engine"] == "c", res.run.get("engine_note")
    assert list(res["g.y[0]"]) == [-3.0, -3.0, -3.0]


def test_noise_of_one_element_compiles():
    text = """\
blocks:
  c: {type: constant, params: {value: 1.0}}
  nz: {type: noise, params: {n: 1, seed: 4}}
connections: [c.y -> nz.u]
solver: {step: 0.1, stop: 0.5}
"""
    runs = run_both(scenario(text), ("interpreted", "python", "compiled"))
    ref = np.frombuffer(runs["interpreted"][1].data)
    for engine in ("python", "compiled"):
        m, rr = runs[engine]
        assert rr.status == "complete" and m.engine_used == {"python": "python"}.get(engine, "c")
        assert same_bits(ref, np.frombuffer(rr.data))


def _my_tanh(x):
    return x / (1.0 + abs(x))


@register("test_own_tanh")
class OwnTanh(StaticBlock):
    """Calls a helper named like a math function: C must not take it for math.tanh."""

    inputs = (Port("u", 1),)
    outputs = (Port("y", 1),)

    def output(self, t, x, u, p):
        return ((apply(_my_tanh, u[0][0]),),)


_my_tanh.__name__ = "tanh"


def test_a_helper_named_like_a_math_function_is_not_taken_for_it():
    text = """\
blocks:
  s: {type: expression, params: {expr: "3*sin(t)"}}
  b: {type: test_own_tanh}
connections: [s.y -> b.u]
solver: {step: 0.1, stop: 1.0}
"""
    runs = run_both(scenario(text), ("interpreted", "compiled"))
    assert same_bits(
        np.frombuffer(runs["interpreted"][1].data), np.frombuffer(runs["compiled"][1].data)
    )


@register("test_no_states")
class NoStates(ContinuousBlock):
    """A continuous block whose state has size 0 for these parameters."""

    params = (Param("n", 0, "states", "int"), SUBSTEPS)
    inputs = (Port("u", 1),)
    outputs = (Port("y", 1),)
    states = (State("x", "n", 0.0),)

    def output(self, t, x, u, p):
        return ([2.0 * u[0][0]],)

    def derivative(self, t, x, u, p):
        return []


def test_a_block_whose_state_is_empty_compiles_to_c():
    sc = scenario("""\
blocks:
  s: {type: expression, params: {expr: "sin(t)"}}
  z: {type: test_no_states}
  i: {type: integrator}
connections: [s.y -> z.u, z.y -> i.u]
solver: {step: 0.01, stop: 0.5}
""")
    runs = run_both(sc, ("interpreted", "compiled"))
    m, rc = runs["compiled"]
    assert m.engine_used == "c", m.engine_note  # the C was '!isfinite(0.0) && !()' before
    assert same_bits(np.frombuffer(runs["interpreted"][1].data), np.frombuffer(rc.data))


def test_numbers_are_run_time_constants_so_a_structure_builds_once(tmp_path, monkeypatch):
    """Seeds, gains, initial states, the step and the loop tolerance changed: the C source
    holds none of them (KD/KU arrays passed at run time), so one gcc build serves every run,
    each still the interpreter's bit for bit."""
    from cosim.compiled import c_runner, reuse

    monkeypatch.setenv("TELEOP_COSIM_CACHE", str(tmp_path))
    monkeypatch.setattr(reuse, "_KEPT", type(reuse._KEPT)())
    path = ROOT / "scenarios/paper/proposed_noise.yaml"
    changes = [
        [],
        ["tau_h_sensor.seed=7", "tau_e_sensor.seed=123456"],
        ["slave_ctrl.K_s=12.5", "master_ctrl.Gamma_m=0.3"],
        ["master.initial.q=[0.4, 1.4]", "deadzone.b_r=9.0"],
        ["solver.loops.tolerance=1e-9", "tau_h_sensor.sigma=[0.2, 0.05]"],
    ]
    before = c_runner.BUILDS[0]
    for change in changes:
        sc = api.load(path, ["solver.stop=0.3", *change])
        runs = run_both(sc, ("interpreted", "compiled"))
        (mc, rc), (_, ri) = runs["compiled"], runs["interpreted"]
        assert mc.engine_used == "c", (change, mc.engine_note)
        assert same_bits(ri.data, rc.data), change
    assert c_runner.BUILDS[0] - before == 1
    assert len(list((tmp_path / "codegen").glob("run_*.so"))) == 1
    # a structural change (recording every second point) is another program
    api.run(api.load(path, ["solver.stop=0.3", "solver.record_every=2"]))
    assert c_runner.BUILDS[0] - before == 2


@register("test_branch_on_gain")
class BranchOnGain(StaticBlock):
    """Branches on a parameter's value: traced with its values (structure), not symbols."""

    params = (Param("gain", 0.5, "a gain (1)"),)
    inputs = (Port("u", 1),)
    outputs = (Port("y", 1, feedthrough=("u",)),)

    def output(self, t, x, u, p):
        return ((u[0][0] * 2.0,) if p.gain > 1.0 else (u[0][0] * 3.0,),)


def test_a_process_keeps_one_program_per_structure(monkeypatch):
    """A run of a structure already generated reuses its program with the run's numbers: no
    tracing again, the interpreter's bits; a structural change, or a change of a value a
    block's trace branches on, generates anew."""
    from cosim.compiled import generator, reuse

    made = []
    generate = generator.Generator.generate
    monkeypatch.setattr(generator.Generator, "generate", lambda g: made.append(1) or generate(g))
    monkeypatch.setattr(reuse, "_KEPT", type(reuse._KEPT)())
    path = ROOT / "scenarios/paper/proposed_noise.yaml"
    changes = [
        [],
        ["tau_h_sensor.seed=7", "tau_e_sensor.seed=123456"],
        ["slave_ctrl.K_s=12.5", "master_ctrl.Gamma_m=0.3", "master.initial.q=[0.4, 1.4]"],
        ["tau_h_sensor.sigma=[0.2, 0.05]", "deadzone.b_r=9.0", "operator.k=[800, 900]"],
    ]
    for change in changes:
        runs = run_both(api.load(path, ["solver.stop=0.2", *change]), ("interpreted", "compiled"))
        assert runs["compiled"][0].engine_used == "c"
        assert same_bits(runs["interpreted"][1].data, runs["compiled"][1].data), change
    assert len(made) == 1
    api.run(api.load(path, ["solver.stop=0.2", "solver.record_every=2"]))
    assert len(made) == 2
    text = """\
blocks:
  s: {type: expression, params: {expr: "t"}}
  b: {type: test_branch_on_gain, params: {gain: GAIN}}
connections: [s.y -> b.u]
solver: {step: 0.1, stop: 0.5}
"""
    ys = {}
    for gain in ("0.5", "2.0", "0.7"):
        res = api.run(scenario(text.replace("GAIN", gain)))
        ref = api.run(scenario(text.replace("GAIN", gain), overrides=["solver.engine=interpreted"]))
        assert same_bits(res.data, ref.data)
        ys[gain] = res["b.y[0]"][-1]
    assert ys["0.5"] == ys["0.7"] == pytest.approx(1.5) and ys["2.0"] == pytest.approx(1.0)
    assert len(made) == 5  # the gain is this block's structure: each value generates


@pytest.mark.parametrize(
    ("expr", "in_c"),
    [
        ("(sin(t) + 1)/2", True),  # a division by a non-zero number cannot raise: traced
        ("t/-4 + 1/2", True),
        ("1e308*(t + 2)/1e-300", True),  # overflows to inf, in Python as in C
        ("t/(1 - 1)", False),  # a divisor that is not a number: may raise, called as a method
        ("1/t", False),
    ],
)
def test_an_expression_divided_by_a_number_is_traced_to_c(expr, in_c):
    """Dividing by a finite, non-zero number never raises (a float division overflows to
    inf), so such an expression is traced and runs in C, with the interpreter's bits; a
    divisor that can be zero keeps the method call (and its ExpressionError naming the
    expression)."""
    text = f"""\
blocks:
  s: {{type: expression, params: {{expr: "{expr}"}}}}
  i: {{type: integrator}}
connections: [s.y -> i.u]
solver: {{step: 0.1, stop: 1.0, start: 0.1}}
record: [s.y, i.y]
"""
    res_i = api.run(scenario(text, overrides=["solver.engine=interpreted"]))
    dg = api.validate(scenario(text))
    m = Master(dg)
    res_c, _ = api.simulate(dg, master=m)
    assert res_i.status == res_c.status
    assert same_bits(res_i.data, res_c.data)
    assert (m.engine_used == "c") == in_c, m.engine_note
