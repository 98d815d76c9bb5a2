"""Typed, array and output-derivative FMU ports in the C engine (cosim.compiled.fmu_types_code):
the test FMUs of data/fmi_types (types2, types3, arrays3, derivs2, derivs3) run by the
interpreter, the generated Python and C with the same bits, C actually used; a value a typed
input cannot take stops C with the Python message and the rows before it; a 64-bit output a
double cannot hold is refused alike. The interpreter's results are checked against fmpy's
simulate_fmu in test_fmi_types.py / test_fmi_arrays.py; here the equations are checked too."""

from __future__ import annotations

import copy
import re
import shutil

import numpy as np
import pytest

from cosim import api
from cosim.compiled import fmu_code
from cosim.engine.master import Master
from tests.cosim.fmi_test_fmus import build_test_fmu

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")

ENGINES = ("interpreted", "python", "compiled")
H = 0.125
# integer-valued sources at the communication points t = k/8 (8 t is exact there), in
# the functions the C translation takes (abs, no division): clamp(x, a, b) = 0.5 (|x-a| -
# |x-b| + a + b)
K = "8*t - 3"  # -3, -2, -1, ...
KU = "8*t"  # 0, 1, 2, ...
BOOL = "0.5*(abs(8*t - 4) - abs(8*t - 5) + 1)"  # 0 up to t = 0.5, then 1
ENUM = "0.5*(abs(8*t - 3) - abs(8*t - 5) + 4)"  # 1, 1, 1, 1, 2, 3, 3, ...
T3 = ["Float64", "Float32", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64"]
T3 += ["UInt64", "Boolean", "Enumeration"]
SOURCES2 = {"u_real": ["0.5*t - 0.3"], "u_int": [K], "u_bool": [BOOL], "u_enum": [ENUM]}
SOURCES3 = {
    f"u_{t}": [
        {
            "Float64": "0.5*t - 0.3",
            "Float32": "0.1*t - 0.05",
            "Boolean": BOOL,
            "Enumeration": ENUM,
        }.get(t, KU if t.startswith("U") else K)
    ]
    for t in T3
}
ARRAYS = {
    "A": ["0.5*t - 0.3", "t*t", "3", "-t", "0.1*t", "sin(t)"],
    "K": [K, f"2*({KU})", "-7"],
    "F": ["0.1*t - 0.05", "0.375 + t"],
    "fl": [BOOL, f"1 - {BOOL}"],
    "x": ["t", "1 - t", "0.25"],
}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("compiled_fmu_types")
    for name in ("types2", "types3", "arrays3", "derivs2", "derivs3"):
        build_test_fmu(d, name)
    return d


def text_of(fmu: str, sources: dict, params: str = "", stop: float = 2.0, alg: str = "") -> str:
    blocks = "".join(
        f"  s_{p}: {{type: expression, params: {{expr: [{', '.join(map(repr, e))}]}}}}\n"
        for p, e in sources.items()
    )
    conns = ", ".join(f"s_{p}.y -> plant.{p}" for p in sources)
    algorithm = f", algorithm: {alg}" if alg else ""
    return (
        f"blocks:\n{blocks}  plant: {{type: fmu, params: {{path: {fmu}{params}}}}}\n"
        f"connections: [{conns}]\nsolver: {{step: {H}, stop: {stop}{algorithm}}}\n"
    )


def run_engines(folder, text: str) -> dict:
    """{engine: (master, RunResult)} of the scenario ``text`` run fresh by each engine."""
    out = {}
    for engine in ENGINES:
        dg = api.validate(api.loads(text, base_dir=str(folder), filename="t.yaml"))
        dg.scenario.solver.engine = engine
        m = Master(dg)
        rr, _ = api.simulate(dg, master=m)
        out[engine] = (m, rr)
    return out


def assert_same_runs(runs) -> None:
    """The interpreter's status, error, steps and the bits of every sample in every engine;
    the compiled engine ran the FMU in C through its typed groups."""
    ri = runs["interpreted"][1]
    a = np.frombuffer(ri.data).view(np.int64)
    for engine in ("python", "compiled"):
        r = runs[engine][1]
        assert (r.status, r.error, r.steps) == (ri.status, ri.error, ri.steps), engine
        b = np.frombuffer(r.data).view(np.int64)
        assert a.shape == b.shape and np.array_equal(a, b), engine
    m = runs["compiled"][0]
    assert m.engine_used == "c", m.engine_note
    fmus = m.compiled.c.tr.fmus
    assert len(fmus) == 1 and fmus[0].typed
    assert "ct_set(FX" in m.compiled.c.tr.source and "ct_get(FX" in m.compiled.c.tr.source


def signals(rr, names: list[str]) -> dict:
    """{name: its columns} of a RunResult (a port's elements in order)."""
    rows = np.frombuffer(rr.data).reshape(-1, len(rr.columns))
    return {
        n: rows[:, [i for i, c in enumerate(rr.columns) if re.fullmatch(rf"{n}(\[\d+\])?", c)]]
        for n in names
    }


@pytest.mark.parametrize("alg", ["gauss-seidel", "jacobi"])
def test_fmi2_typed_ports_run_in_c_with_the_interpreters_bits(folder, alg):
    params = ", parameters: {k: 3, offset: 0.25, invert: false, level: 2, mode: sub}"
    record = [f"s_{p}.y" for p in SOURCES2]
    record += [f"plant.{n}" for n in ("y_real", "y_int", "y_bool", "y_enum", "steps")]
    text = text_of("types2.fmu", SOURCES2, params, alg=alg) + f"record: [{', '.join(record)}]\n"
    runs = run_engines(folder, text)
    assert_same_runs(runs)
    r = runs["compiled"][1]
    assert r.status == "complete", r.error
    s = signals(r, record)
    u = {p: s[f"s_{p}.y"][:, 0] for p in SOURCES2}
    assert set(u["u_bool"]) == {0.0, 1.0} and set(u["u_enum"]) == {1.0, 2.0, 3.0}
    assert np.array_equal(s["plant.y_real"][:, 0], u["u_real"] * 3 + 0.25)
    assert np.array_equal(s["plant.y_int"][:, 0], u["u_int"] - 1)  # mode "sub"
    assert np.array_equal(s["plant.y_bool"][:, 0], u["u_bool"])  # invert false
    assert np.array_equal(s["plant.y_enum"][:, 0], (u["u_enum"] + 1) % 3 + 1)  # level 2
    assert np.array_equal(s["plant.steps"][:, 0], np.arange(len(u["u_int"])))


def test_fmi3_every_numeric_type_runs_in_c_with_the_interpreters_bits(folder):
    record = [f"s_u_{t}.y" for t in T3] + [f"plant.y_{t}" for t in T3] + ["plant.arr"]
    runs = run_engines(folder, text_of("types3.fmu", SOURCES3) + f"record: [{', '.join(record)}]\n")
    assert_same_runs(runs)
    r = runs["compiled"][1]
    assert r.status == "complete", r.error
    s = signals(r, record)
    for t in T3:
        u, y = s[f"s_u_{t}.y"][:, 0], s[f"plant.y_{t}"][:, 0]
        if t == "Float32":  # rounded to float32 on the way in, widened exactly on the way out
            assert np.array_equal(y, (u.astype(np.float32) + np.float32(0.5)).astype(float))
            assert not np.array_equal(y, u + 0.5)
        elif t == "Boolean":
            assert np.array_equal(y, u) and set(u) == {0.0, 1.0}  # p_Boolean false
        elif t == "Enumeration":
            assert np.array_equal(y, u % 3 + 1)
        else:
            assert np.array_equal(y, u + (0.5 if t == "Float64" else 1)), t
    assert s["plant.arr"].shape[1] == 2  # an FMI 3 array output beside the scalars


def test_fmi3_arrays_run_in_c_one_call_per_type_with_the_interpreters_bits(folder):
    scale = [[1.5, -2.0, 3.0], [0.25, 5.0, 1.0 / 3.0]]
    w = [2.0, -1.0, 0.5]
    params = f", parameters: {{scale: {scale}, w: {w}}}"
    record = [f"s_{p}.y" for p in ARRAYS] + [f"plant.{p}" for p in ("B", "K2", "G", "nfl", "cx")]
    text = text_of("arrays3.fmu", ARRAYS, params) + f"record: [{', '.join(record)}]\n"
    runs = run_engines(folder, text)
    assert_same_runs(runs)
    r = runs["compiled"][1]
    assert r.status == "complete", r.error
    s = signals(r, record)
    u = {p: s[f"s_{p}.y"] for p in ARRAYS}
    assert np.array_equal(s["plant.B"], u["A"] * np.ravel(scale))  # row-major
    assert np.array_equal(s["plant.K2"], 2 * u["K"])
    g = u["F"].astype(np.float32) + np.float32(0.5)
    assert np.array_equal(s["plant.G"], g.astype(float))
    assert np.array_equal(s["plant.nfl"], 1.0 - u["fl"])
    assert np.array_equal(s["plant.cx"], np.cumsum(u["x"] * w, axis=1))


def test_arrays_a_structural_parameter_sizes_run_in_c_with_the_interpreters_bits(folder):
    w = [1.0, 2.0, 3.0, 4.0, 5.0]
    src = {**ARRAYS, "x": ["t", "1 - t", "0.25", "2*t", "-t"]}  # n: 5 elements
    text = text_of("arrays3.fmu", src, f", parameters: {{n: 5, w: {w}}}")
    runs = run_engines(folder, text + "record: [s_x.y, plant.cx]\n")
    assert_same_runs(runs)
    r = runs["compiled"][1]
    assert r.status == "complete", r.error
    s = signals(r, ["s_x.y", "plant.cx"])
    assert s["plant.cx"].shape[1] == 5
    assert np.array_equal(s["plant.cx"], np.cumsum(s["s_x.y"] * w, axis=1))


def analytic(t, tau, b):
    """x, v, dv/dt, d2v/dt2 of x' = v, v' = tau - b v from rest, tau constant."""
    e = np.exp(-b * t)
    v = tau / b * (1 - e)
    x = tau / b * t - tau / b**2 * (1 - e)
    return x, v, tau * e, -b * tau * e


@pytest.mark.parametrize("alg", ["gauss-seidel", "jacobi"])
def test_fmi2_output_derivatives_run_in_c_with_the_interpreters_bits(folder, alg):
    od = ", output_derivatives: {xd: x, vd: v, xdd: [x, 2], vdd: [v, 2]}"
    names = ["plant.x", "plant.v", "plant.xd", "plant.vd", "plant.xdd", "plant.vdd"]
    text = (
        text_of("derivs2.fmu", {"tau": ["1.5"]}, od, alg=alg).replace("step: 0.125", "step: 0.01")
        + f"record: [{', '.join(names)}, plant.steps]\n"
    )
    runs = run_engines(folder, text)
    assert_same_runs(runs)
    r = runs["compiled"][1]
    assert r.status == "complete", r.error
    s = {n.split(".")[1]: c[:, 0] for n, c in signals(r, names).items()}
    t = np.frombuffer(r.data).reshape(-1, len(r.columns))[:, 0]
    x, v, a, j = analytic(t, 1.5, 2.0)
    for name, want in (("x", x), ("v", v), ("xd", v), ("vd", a), ("xdd", a), ("vdd", j)):
        assert np.allclose(s[name], want, rtol=1e-12, atol=1e-14), name
    assert np.ptp(s["vd"]) > 1.0


def test_fmi3_array_output_derivatives_run_in_c_with_the_interpreters_bits(folder):
    od = ", output_derivatives: {xd: x, vd: v}"
    text = (
        text_of("derivs3.fmu", {"tau": ["1.5", "-0.5"]}, od).replace("step: 0.125", "step: 0.01")
        + "record: [plant.x, plant.v, plant.xd, plant.vd]\n"
    )
    runs = run_engines(folder, text)
    assert_same_runs(runs)
    r = runs["compiled"][1]
    assert r.status == "complete", r.error
    s = signals(r, ["plant.x", "plant.v", "plant.xd", "plant.vd"])
    t = np.frombuffer(r.data).reshape(-1, len(r.columns))[:, 0]
    for i, (tau, b) in enumerate(((1.5, 2.0), (-0.5, 0.5))):  # b's start "2 0.5"
        x, v, a, _ = analytic(t, tau, b)
        assert np.allclose(s["plant.x"][:, i], x, rtol=1e-12, atol=1e-14)
        assert np.allclose(s["plant.v"][:, i], v, rtol=1e-12, atol=1e-14)
        assert np.array_equal(s["plant.xd"][:, i], s["plant.v"][:, i])
        assert np.allclose(s["plant.vd"][:, i], a, rtol=1e-12, atol=1e-14)


# a value the input cannot take from t = 0.75 s on (k = 6): the rows before it are kept
LATE = "0.5*(abs(8*t - 5) - abs(8*t - 6) + 1)"  # 0 up to t = 0.625, then 1


@pytest.mark.parametrize(
    "fmu,port,expr,pattern",
    [
        (
            "types2",
            "u_int",
            f"{K} + 0.5*{LATE}",
            r"'u_int', Integer\) got 3\.5; it takes a 32",
        ),
        ("types2", "u_int", f"{K} + 3e9*{LATE}", r"got 3000000003\.0; it takes a 32-bit"),
        ("types2", "u_bool", f"2*{LATE}", r"'u_bool', Boolean\) got 2\.0; it takes 0 or 1"),
        ("types2", "u_enum", f"1 + 3*{LATE}", r"got 4\.0; it takes one of the enumeration"),
        ("types3", "u_Int8", f"200*{LATE}", r"got 200\.0; it takes a 8-bit integer in"),
        ("types3", "u_UInt8", f"-{LATE}", r"got -1\.0; it takes an unsigned 8-bit"),
        ("types3", "u_UInt64", f"2e19*{LATE}", r"an unsigned 64-bit integer in \[0, 18"),
        ("types3", "u_Int64", f"9.3e18*{LATE}", r"got 9\.3e\+18; it takes a 64-bit"),
        ("types3", "u_Int16", f"{K} + 0.5*{LATE}", r"'u_Int16', Int16\) got 3\.5; it takes a 16"),
        ("types3", "u_Enumeration", f"1 + 3*{LATE}", r"got 4\.0; it takes one of the enum"),
        ("types3", "u_Boolean", f"-{LATE}", r"got -1\.0; it takes 0 or 1"),
        ("types3", "u_Float32", f"1e39*{LATE}", r"'u_Float32', Float32\) got 1e\+39; it"),
    ],
)
@pytest.mark.parametrize("alg", ["gauss-seidel", "jacobi"])
def test_a_value_a_typed_input_cannot_take_stops_c_with_the_python_message(
    folder, fmu, port, expr, pattern, alg
):
    src = {p: e for p, e in (SOURCES2 if fmu == "types2" else SOURCES3).items() if p != port}
    # the refused port last: the typed groups of the ports before it were set
    text = text_of(f"{fmu}.fmu", {**src, port: [expr]}, alg=alg)
    runs = run_engines(folder, text)
    assert_same_runs(runs)  # the same message, the same rows
    r = runs["compiled"][1]
    assert r.status == "failed" and r.error_type == "FMUError"
    assert f"input port '{port}'" in r.error and "FMU block 'plant'" in r.error
    assert re.search(pattern, r.error), r.error
    rows = np.frombuffer(r.data).reshape(-1, len(r.columns))
    assert len(rows) >= 5 and rows[-1, 0] <= 0.75  # the rows up to the refused value


@pytest.mark.parametrize(
    "p_int64,error",
    [
        (2**62 + 1, "output port 'y_Int64' (variable 'y_Int64', Int64) is 4611686018427387905"),
        (2**60, None),  # beyond 2^53 but a double holds it exactly
    ],
)
def test_a_64_bit_output_beyond_2_53_is_refused_in_c_only_where_inexact(folder, p_int64, error):
    text = text_of("types3.fmu", {"u_Int64": ["0"]}, f", parameters: {{p_Int64: {p_int64}}}")
    runs = run_engines(folder, text.replace("stop: 2.0", "stop: 0.5"))
    assert_same_runs(runs)
    r = runs["compiled"][1]
    if error is None:
        assert r.status == "complete", r.error
        rows = signals(r, ["plant.y_Int64"])["plant.y_Int64"]
        assert (rows == 2.0**60).all()
    else:
        assert r.status == "failed" and error in r.error, r.error
        assert "which a float (the diagram's number) cannot hold exactly" in r.error


def test_a_uint64_output_of_2_64_minus_1_is_refused_in_c_as_in_python(folder):
    text = text_of("types3.fmu", {"u_UInt64": ["0"]}, ", parameters: {mode: sub}")
    runs = run_engines(folder, text.replace("stop: 2.0", "stop: 0.5"))
    assert_same_runs(runs)
    r = runs["compiled"][1]
    assert r.status == "failed"
    assert "output port 'y_UInt64' (variable 'y_UInt64', UInt64) is 18446744073709551615" in (
        r.error
    )


def test_only_fmus_of_numeric_ports_go_to_c(folder):
    dg = api.validate(
        api.loads(text_of("types3.fmu", SOURCES3), base_dir=str(folder), filename="t.yaml")
    )
    blk = dg.nodes["plant"].block
    assert fmu_code.c_capable(blk) and not fmu_code.plain(blk)
    port, vs = blk.info.inputs[0]
    other = copy.copy(vs[0])
    other.type = "String"  # no numeric type: the Python backend's
    blk.info.inputs[0] = (port, [other, *vs[1:]])
    assert not fmu_code.c_capable(blk)


@pytest.mark.parametrize(
    "group,vr,fname",
    [
        ("_in_typed", 0, "fmi2SetBoolean"),  # u_real's reference: the FMU refuses it
        ("_out_typed", 4, "fmi2GetInteger"),  # y_real's
        ("_derivs", None, "fmi2GetRealOutputDerivatives"),  # an order it does not offer
    ],
)
def test_a_typed_call_failing_stops_c_with_the_python_error(folder, monkeypatch, group, vr, fname):
    from cosim.fmi.handle import FMUHandle

    buffers = FMUHandle._buffers

    def spoiled(self, *a):  # the same references in the handle's and the C's calls
        buffers(self, *a)
        if group == "_derivs":
            self._derivs.order[0] = 3
        else:
            next(g for g in getattr(self, group) if g.fname == fname).vr[0] = vr

    monkeypatch.setattr(FMUHandle, "_buffers", spoiled)
    if group == "_derivs":
        text = text_of("derivs2.fmu", {"tau": ["1.5"]}, ", output_derivatives: {xd: x}")
    else:
        text = text_of("types2.fmu", SOURCES2)
    runs = run_engines(folder, text)
    assert_same_runs(runs)
    r = runs["compiled"][1]
    assert r.status == "failed" and r.error_type == "FMUError"
    assert f"failed: {fname} returned status 3 (Error)" in r.error, r.error
    if group == "_derivs":  # derivs2 logs its refusal (types2 logs nothing)
        assert "FMU log:" in r.error and "vr 1 order 3 not offered" in r.error
