"""The compiled engine's C reaches the delayed teleoperators: the packet channel (its shift
register, jitter and loss from the counter-based generator, interpolation), wave variables,
passivity controllers and TDPN give the interpreter's bits in C, under both master algorithms
and both couplings, at -O0 and -O2; where C cannot run a block, ``run.json`` says which block
and why in one sentence."""

from __future__ import annotations

from collections import OrderedDict
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.compiled import c_runner, reuse
from cosim.engine.block import Port, StaticBlock
from cosim.engine.master import Master
from cosim.engine.registry import register
from tests.cosim.conftest import scenario
from tests.cosim.test_codegen import run_both, same_bits

ROOT = Path(__file__).resolve().parents[2]
DELAYED = sorted(
    [
        *(ROOT / "scenarios" / "delay").glob("*.yaml"),
        *(ROOT / "scenarios/architectures").glob("*.yaml"),
    ]
)

#: channels with every kind of randomness and reading the compiled engine must give bit for bit
CHANNELS = {
    "uniform_jitter": "delay: 0.02, jitter: 0.05, seed: 5, buffer: 16",
    "half_normal_jitter": "delay: 0.02, jitter: 0.05, jitter_distribution: half_normal, "
    "seed: 7, buffer: 16",
    "bernoulli": "delay: 0.03, buffer: 8, loss_model: bernoulli, loss: 0.3, seed: 11",
    "gilbert_elliott": "delay: 0.01, buffer: 8, loss_model: gilbert_elliott, p_gb: 0.1, "
    "p_bg: 0.3, seed: 3",
    "jitter_and_loss": "delay: 0.02, jitter: 0.03, loss_model: bernoulli, loss: 0.2, "
    "seed: 999983, buffer: 16",
    "interpolate": "delay: 0.025, fractional: interpolate, buffer: 8",
    "hold_fraction": "delay: 0.025, buffer: 8",
    "delay_input": "delay_input: true, buffer: 16",
}


def channel_text(params: str, algorithm: str, coupling: str, stop: float = 2.0) -> str:
    """A source through a channel into an integrator (continuous: the monolithic RK4 holds
    it), the channel's output recorded; ``delay_input`` takes a delay stepping 20 -> 50 ms."""
    d = "delay_input" in params
    extra = "  d: {type: step, params: {time: 0.7, initial: 0.02, final: 0.05}}\n" if d else ""
    return f"""\
blocks:
  s: {{type: chirp, params: {{amplitude: 1.0, f0: 0.8, f1: 0.8}}}}
  ch: {{type: channel, params: {{{params}}}}}
  plant: {{type: integrator}}
{extra}connections: [s.y -> ch.u, ch.y -> plant.u{", d.y -> ch.d" if d else ""}]
solver: {{step: 0.01, stop: {stop}, algorithm: {algorithm}, coupling: {coupling}}}
"""


def assert_same_in_every_engine(sc) -> dict:
    runs = run_both(sc, ("interpreted", "python", "compiled"))
    ref = runs["interpreted"][1]
    assert ref.status == "complete"
    for engine in ("python", "compiled"):
        _, rr = runs[engine]
        assert rr.status == "complete", engine
        assert same_bits(np.frombuffer(ref.data), np.frombuffer(rr.data)), engine
    assert runs["compiled"][0].engine_used == "c", runs["compiled"][0].engine_note
    return runs


QUICK = {"jitter_and_loss", "gilbert_elliott", "interpolate"}


def _channel_cases() -> list:
    out = []
    for name in CHANNELS:
        for algorithm in ("gauss-seidel", "jacobi"):
            for coupling in ("cosimulation", "monolithic"):
                quick = name in QUICK and (algorithm, coupling) in {
                    ("gauss-seidel", "monolithic"),
                    ("jacobi", "cosimulation"),
                }
                marks = () if quick else (pytest.mark.slow,)
                out.append(
                    pytest.param(
                        name, algorithm, coupling, marks=marks, id=f"{name}-{algorithm}-{coupling}"
                    )
                )
    return out


@pytest.mark.parametrize(("name", "algorithm", "coupling"), _channel_cases())
def test_a_channel_gives_the_interpreters_bits_in_c(name, algorithm, coupling):
    runs = assert_same_in_every_engine(scenario(channel_text(CHANNELS[name], algorithm, coupling)))
    y = runs["interpreted"][1]
    assert y.status == "complete"


def test_the_draws_in_c_are_pythons_splitmix64():
    """Jitter of up to 30 steps from the uniform and half-normal streams: the packets arrive
    out of order, so each output is the packet the draws decided; C's 64-bit unsigned draws
    select the same ones."""
    for dist, seed in (("uniform", 12345), ("half_normal", 99)):
        params = f"delay: 0.01, jitter: 0.3, jitter_distribution: {dist}, seed: {seed}, buffer: 64"
        sc = scenario(channel_text(params, "gauss-seidel", "cosimulation", stop=3.0))
        runs = assert_same_in_every_engine(sc)
        y = np.frombuffer(runs["compiled"][1].data).reshape(-1, len(runs["compiled"][1].columns))
        assert len(np.unique(y[:, 1])) > 20  # the receiver did take many packets


def test_bits_at_o2(monkeypatch, tmp_path):
    """-O2 (a reused structure's build) keeps every rounding: -ffp-contract=off, no fast-math."""
    monkeypatch.setenv("TELEOP_COSIM_COPT", "-O2")
    monkeypatch.setenv("TELEOP_COSIM_CACHE", str(tmp_path))
    monkeypatch.setattr(reuse, "_KEPT", OrderedDict())  # no program kept from an -O0 run
    sc = scenario(channel_text(CHANNELS["jitter_and_loss"], "gauss-seidel", "monolithic"))
    assert_same_in_every_engine(sc)
    assert c_runner.cached(_source_of(sc), "-O2")


def _source_of(sc) -> str:
    m = Master(api.validate(sc))
    m._compile()
    return m.compiled.c.tr.source


def test_a_structure_reused_in_a_process_is_rebuilt_at_o2(monkeypatch, tmp_path):
    monkeypatch.delenv("TELEOP_COSIM_COPT", raising=False)
    monkeypatch.setenv("TELEOP_COSIM_CACHE", str(tmp_path))
    monkeypatch.setattr(c_runner, "O2_PAYBACK", 0.0)  # -O2 from the first reuse
    monkeypatch.setattr(reuse, "_KEPT", OrderedDict())
    text = channel_text(CHANNELS["bernoulli"], "jacobi", "cosimulation", stop=0.5)
    datas, opts = [], []
    for _ in range(4):
        m = Master(api.validate(scenario(text)))
        rr, _ = api.simulate(m.dg, master=m)
        datas.append(rr.data)
        opts.append(m.compiled.c.parts[-1]["opt"])
    assert opts == ["-O0", "-O2", "-O2", "-O2"]
    assert all(d == datas[0] for d in datas)  # the same bits at -O2
    src = m.compiled.c.tr.source
    assert c_runner.cached(src, "-O2") and c_runner.optimization_flag(100, src) == "-O2"


@register("test_power")
class Power(StaticBlock):
    """``y = u ** 2.5``: Python's float power, in C through ``py_pow``."""

    inputs = (Port("u", 1),)
    outputs = (Port("y", 1),)

    def output(self, t, x, u, p):
        return ((u[0][0] ** 2.5,),)


def test_a_power_in_c_gives_pythons_bits_and_errors():
    text = """\
blocks:
  s: {type: chirp, params: {amplitude: 3.0, f0: 0.3, f1: 0.3, offset: 3.5}}
  b: {type: test_power}
connections: [s.y -> b.u]
solver: {step: 0.01, stop: 1.0}
"""
    assert_same_in_every_engine(scenario(text))
    # 0 ** -1 raises in Python: C stops there and Python names the error
    bad = text.replace("offset: 3.5", "offset: 0.0").replace("test_power", "test_power_neg")
    res = api.run(scenario(bad))
    assert res.status == "failed" and "ZeroDivisionError" in res.run["error"], res.run["error"]
    assert res.run["engine"] == "c"


@register("test_power_neg")
class PowerNeg(StaticBlock):
    """``y = (u - 0.0) ** -1.0``: 0 ** -1 is Python's ZeroDivisionError at t = 0."""

    inputs = (Port("u", 1),)
    outputs = (Port("y", 1),)

    def output(self, t, x, u, p):
        return ((u[0][0] ** -1.0,),)


def test_a_block_c_cannot_run_is_named_in_one_sentence():
    """A channel with packets every 5 steps runs its own step (a varying number of samples per
    step is not traced): run.json says which block and why, no internals."""
    sc = scenario(
        channel_text("delay: 0.02, sample_time: 0.05, buffer: 8", "jacobi", "cosimulation")
    )
    m = Master(api.validate(sc))
    api.simulate(m.dg, master=m)
    note = m.engine_note
    assert m.engine_used == "python"
    assert note == (
        "python, not c: block 'ch' (channel): its step runs as a Python method, not traced: "
        "the number of samples per step varies"
    ), note


@pytest.mark.slow
@pytest.mark.parametrize("path", DELAYED, ids=lambda p: f"{p.parent.name}-{p.stem}")
def test_every_delayed_and_architecture_scenario_runs_in_c(path):
    sc = api.load(path, ["solver.stop=0.3"])
    m = Master(api.validate(sc))
    rr, _ = api.simulate(m.dg, master=m)
    assert rr.status == "complete"
    assert m.engine_used == "c", m.engine_note


def test_a_non_finite_packet_stops_the_run_where_the_interpreter_stops():
    """The state test after a step adds only the values the step computes (the register's
    moved slots were tested when made): an infinite input still stops every engine at the
    same step, with the same message, though no output is recorded but the integrator's."""
    text = """\
blocks:
  s: {type: chirp, params: {amplitude: 1.0e308, f0: 0.8, f1: 0.8, offset: 0.0}}
  g: {type: gain, params: {k: 10.0}}
  ch: {type: channel, params: {delay: 0.03, buffer: 8}}
  plant: {type: integrator}
connections: [s.y -> g.u, g.y -> ch.u, ch.y -> plant.u]
record: [plant.y]
solver: {step: 0.01, stop: 1.0}
"""
    errors = {}
    for engine in ("interpreted", "compiled"):
        dg = api.validate(scenario(text))
        dg.scenario.solver.engine = engine
        m = Master(dg)
        rr, _ = api.simulate(dg, master=m)
        errors[engine] = (rr.status, rr.error, len(rr.data))
        if engine == "compiled":
            assert m.engine_used == "c", m.engine_note
    assert errors["interpreted"] == errors["compiled"]
    assert errors["interpreted"][0] == "failed" and "ch" in errors["interpreted"][1]
