"""Every numeric FMI 2 and FMI 3 scalar type as the ``fmu`` block's ports and parameters
(String and Binary as parameters only), with two small C test FMUs (data/fmi_types): typed
ports wired to float sources, results equal to ``fmpy.simulate_fmu`` to the last bit, the
conversion errors (non-integer, out of range, not an enumeration item, float32 overflow),
start values of every type set, bad ones refused at validation, String ports refused.
FMI 3 arrays: tests/cosim/test_fmi_arrays.py."""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest

from cosim import api
from cosim.errors import ScenarioError
from cosim.fmi.model import read_fmu

DATA = Path(__file__).parent / "data" / "fmi_types"
pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")

T3 = [
    "Float64",
    "Float32",
    "Int8",
    "UInt8",
    "Int16",
    "UInt16",
    "Int32",
    "UInt32",
    "Int64",
    "UInt64",
    "Boolean",
    "Enumeration",
]
K = "floor(8*t)"  # 0, 1, 2, ... at the communication points t = k/8
BOOL = f"{K} - 2*floor(4*t)"  # 0, 1, 0, 1, ...
ENUM = f"{K} - 3*floor(8*t/3) + 1"  # 1, 2, 3, 1, ...
SOURCES2 = {"u_real": "0.5*t - 0.3", "u_int": f"{K} - 3", "u_bool": BOOL, "u_enum": ENUM}
SOURCES3 = {
    f"u_{t}": {
        "Float64": "0.5*t - 0.3",
        "Float32": "0.1*t - 0.05",
        "Boolean": BOOL,
        "Enumeration": ENUM,
    }.get(t, K if t.startswith("U") else f"{K} - 3")
    for t in T3
}


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    """types2.fmu (FMI 2) and types3.fmu (FMI 3), built with gcc from data/fmi_types."""
    d = tmp_path_factory.mktemp("fmi_types")
    inc = Path(fmpy.__file__).parent / "c-code"
    for name, plat in (("types2", fmpy.platform), ("types3", fmpy.platform_tuple)):
        so = d / f"{name}.so"
        cmd = ["gcc", "-shared", "-fPIC", "-O2", f"-I{inc}", str(DATA / f"{name}.c")]
        subprocess.run([*cmd, "-o", str(so)], check=True)
        with zipfile.ZipFile(d / f"{name}.fmu", "w") as z:
            z.writestr("modelDescription.xml", (DATA / f"{name}.xml").read_text())
            z.write(so, f"binaries/{plat}/{name}.so")
    return d


def scenario(sources: dict[str, str], fmu: str, params: str = "", stop: float = 2.0) -> str:
    blocks = "".join(
        f'  s_{port}: {{type: expression, params: {{expr: ["{e}"]}}}}\n'
        for port, e in sources.items()
    )
    conns = ", ".join(f"s_{port}.y -> plant.{port}" for port in sources)
    return (
        f"blocks:\n{blocks}  plant: {{type: fmu, params: {{path: {fmu}{params}}}}}\n"
        f"connections: [{conns}]\nsolver: {{step: 0.125, stop: {stop}}}\n"
    )


def run(folder: Path, text: str):
    return api.run(api.loads(text, base_dir=str(folder), filename="t.yaml"))


def problems(folder: Path, text: str) -> str:
    with pytest.raises(ScenarioError) as ei:
        api.validate(api.loads(text, base_dir=str(folder), filename="t.yaml"))
    return "\n".join(p.message for p in ei.value.problems)


def test_ports_of_every_type_strings_left_out_arrays_are_ports(fmus):
    i2 = read_fmu(fmus / "types2.fmu")
    assert [n for n, _ in i2.inputs] == ["u_real", "u_int", "u_bool", "u_enum"]
    assert [n for n, _ in i2.outputs] == ["y_real", "y_int", "y_bool", "y_enum", "steps"]
    i3 = read_fmu(fmus / "types3.fmu")  # label (String) is not a port, arr (array) is
    assert [n for n, _ in i3.inputs] == [f"u_{t}" for t in T3]
    assert [n for n, _ in i3.outputs] == [f"y_{t}" for t in T3] + ["arr"]
    assert i3.port_size(dict(i3.outputs)["arr"]) == 2


def fmpy_reference(fmu: Path, res, sources: dict, dtypes: dict, start_values: dict) -> dict:
    """fmpy.simulate_fmu with the inputs the block got: over [t_k, t_k+1] the plant holds
    the source's value at t_k+1 (Gauss-Seidel), which fmpy applies from row k."""
    t = res.time
    cols = [("time", float)]
    held = {}
    for port in sources:
        u = res.signal(f"s_{port}.y")[:, 0]
        held[port] = np.concatenate([u[1:], u[-1:]])
        cols.append((port, dtypes.get(port, float)))
    signal = np.array([(t[k], *(held[p][k] for p in sources)) for k in range(len(t))], cols)
    return fmpy.simulate_fmu(
        str(fmu),
        stop_time=float(t[-1]),
        step_size=0.125,
        output_interval=0.125,
        input=signal,
        start_values=start_values,
    )


@pytest.mark.parametrize("engine", ["interpreted", "compiled"])
def test_fmi2_typed_ports_equal_fmpy_to_the_last_bit(fmus, engine):
    params = ", parameters: {k: 3, offset: 0.25, invert: false, level: 2, mode: sub}"
    text = scenario(SOURCES2, "types2.fmu", params).replace(
        "stop: 2.0", "stop: 2.0, engine: " + engine
    )
    res = run(fmus, text)
    assert res.status == "complete", res.run["error"]
    u = {p: res.signal(f"s_{p}.y")[:, 0] for p in SOURCES2}
    y = {n: res.signal(f"plant.{n}")[:, 0] for n in ("y_real", "y_int", "y_bool", "y_enum")}
    assert set(u["u_bool"]) == {0.0, 1.0} and set(u["u_enum"]) == {1.0, 2.0, 3.0}
    assert np.array_equal(y["y_real"], u["u_real"] * 3 + 0.25)
    assert np.array_equal(y["y_int"], u["u_int"] - 1)  # mode "sub" (the String parameter)
    assert np.array_equal(y["y_bool"], u["u_bool"])  # invert false
    assert np.array_equal(y["y_enum"], (u["u_enum"] + 1) % 3 + 1)  # level 2
    assert all(isinstance(v, float) for v in res.signal("plant.y_int")[:, 0].tolist())
    dtypes = {"u_int": np.int32, "u_bool": np.bool_, "u_enum": np.int32}
    starts = {"k": 3, "offset": 0.25, "invert": False, "level": 2, "mode": "sub"}
    ref = fmpy_reference(fmus / "types2.fmu", res, SOURCES2, dtypes, starts)
    assert np.array_equal(ref["time"], res.time)
    for n in y:  # row 0 is taken with the source at t_0 here, the held value in fmpy
        assert np.array_equal(y[n][1:], ref[n][1:].astype(float)), n
    assert np.array_equal(res.signal("plant.steps")[:, 0], ref["steps"].astype(float))


def test_fmi3_every_numeric_type_equals_fmpy_to_the_last_bit(fmus):
    res = run(fmus, scenario(SOURCES3, "types3.fmu"))
    assert res.status == "complete", res.run["error"]
    dtypes = {f"u_{t}": np.dtype(t.lower()) for t in T3[1:10]}
    dtypes |= {"u_Boolean": np.bool_, "u_Enumeration": np.int64}
    ref = fmpy_reference(fmus / "types3.fmu", res, SOURCES3, dtypes, {})
    for t in T3:
        u = res.signal(f"s_u_{t}.y")[:, 0]
        y = res.signal(f"plant.y_{t}")[:, 0]
        assert np.array_equal(y[1:], ref[f"y_{t}"][1:].astype(float)), t
        if t == "Float32":  # rounded to float32 on the way in, widened exactly on the way out
            assert np.array_equal(y, (u.astype(np.float32) + np.float32(0.5)).astype(float))
            assert not np.array_equal(y, u + 0.5)
        elif t == "Boolean":
            assert np.array_equal(y, u)  # p_Boolean false
        elif t == "Enumeration":
            assert np.array_equal(y, u % 3 + 1)
        else:
            assert np.array_equal(y, u + (0.5 if t == "Float64" else 1)), t


@pytest.mark.parametrize(
    "fmu,port,expr,pattern",
    [
        ("types2", "u_int", "2.5", r"input port 'u_int' \(variable 'u_int', Integer\) got 2\.5; "),
        ("types2", "u_int", "3e9", r"got 3000000000\.0; it takes a 32-bit integer in "),
        ("types2", "u_bool", "2", r"'u_bool', Boolean\) got 2\.0; it takes 0 or 1"),
        ("types2", "u_enum", "4", r"got 4\.0; it takes one of the enumeration's values 1 \(a\), "),
        ("types3", "u_Int8", "200", r"got 200\.0; it takes a 8-bit integer in \[-128, 127\]"),
        ("types3", "u_UInt8", "-1", r"got -1\.0; it takes an unsigned 8-bit integer in \[0, 255\]"),
        (
            "types3",
            "u_UInt64",
            "2e19",
            r"an unsigned 64-bit integer in \[0, 18446744073709551615\]",
        ),
        ("types3", "u_Int16", "t + 0.0625", r"'u_Int16', Int16\) got 0\.0625; it takes a 16"),
        ("types3", "u_Float32", "1e39", r"'u_Float32', Float32\) got 1e\+39; it takes a number "),
    ],
)
def test_a_value_a_typed_input_cannot_take_is_an_error_never_a_wrap(fmus, fmu, port, expr, pattern):
    res = run(fmus, scenario({port: expr}, f"{fmu}.fmu"))
    assert res.status != "complete"
    msg = str(res.run["error"])
    assert "FMU block 'plant'" in msg, msg
    assert pytest.importorskip("re").search(pattern, msg), msg


def test_start_values_of_every_fmi3_type_are_set(fmus):
    starts = {f"p_{t}": 2 for t in T3[2:10]}
    starts |= {"p_Float64": 0.25, "p_Float32": 0.1, "p_Boolean": True, "p_Enumeration": "c"}
    params = ", parameters: {" + ", ".join(f"{k}: {v}" for k, v in starts.items())
    params += ", mode: sub, blob: '010203'}"  # String and Binary
    sources = {f"u_{t}": "5" for t in T3[2:10]}
    res = run(fmus, scenario(sources, "types3.fmu", params, stop=0.25))
    assert res.status == "complete", res.run["error"]
    last = {t: res.signal(f"plant.y_{t}")[-1, 0] for t in T3}
    for t in T3[2:10]:  # 5 - 2 ("sub"); y_Int32 adds the 3 bytes of blob
        assert last[t] == (6.0 if t == "Int32" else 3.0), t
    assert last["Float64"] == -0.25  # unwired inputs: their start value 0
    assert last["Float32"] == float(-np.float32(0.1))
    assert last["Boolean"] == 1.0  # false != true
    assert last["Enumeration"] == 1.0  # (1 + 3 - 1) % 3 + 1 (p_Enumeration "c": 3)


def test_a_uint64_output_a_double_cannot_hold_exactly_is_an_error(fmus):
    res = run(fmus, scenario({"u_UInt64": "0"}, "types3.fmu", ", parameters: {mode: sub}"))
    assert res.status != "complete"
    msg = str(res.run["error"])
    assert "output port 'y_UInt64' (variable 'y_UInt64', UInt64) is 18446744073709551615" in msg


def test_a_large_int64_start_value_is_set_exactly(fmus):
    params = ", parameters: {p_Int64: 9007199254740992}"  # 2**53: exact as a double
    res = run(fmus, scenario({"u_Int64": "0"}, "types3.fmu", params, stop=0.125))
    assert res.status == "complete", res.run["error"]
    assert res.signal("plant.y_Int64")[-1, 0] == 2.0**53


@pytest.mark.parametrize(
    "fmu,param,pattern",
    [
        ("types2", "k: 2.5", r"'k' expects a 32-bit integer in \[-2147483648, 2147483647\] "),
        ("types2", "k: 2147483648", r"'k' expects a 32-bit integer .*got 2147483648"),
        ("types2", "k: true", r"'k' expects a 32-bit integer .*got True"),
        ("types2", "invert: 2", r"'invert' expects 0 or 1 \(false or true\) \(Boolean\), got 2"),
        ("types2", "level: 7", r"'level' expects one of the enumeration's values 1 \(a\), 2 \(b\)"),
        ("types2", "level: z", r"'level' expects one of the enumeration's values .*got 'z'"),
        ("types2", "mode: 3", r"'mode' expects a string \(quote it\) \(String\), got 3"),
        ("types2", "offset: abc", r"'offset' expects a number \(Real\), got 'abc'"),
        ("types3", "p_UInt8: 256", r"'p_UInt8' expects an unsigned 8-bit integer in \[0, 255\]"),
        ("types3", "p_Int8: -129", r"'p_Int8' expects a 8-bit integer in \[-128, 127\]"),
        ("types3", "p_UInt64: -1", r"'p_UInt64' expects an unsigned 64-bit integer"),
        ("types3", "p_Float32: 1.0e+39", r"'p_Float32' expects a number within float32's range"),
        ("types3", "blob: xyz", r"'blob' expects bytes as a hex string such as '0a1b' \(Binary\)"),
        ("types3", "arr_p: 1", r"'arr_p' is an array \[2\]: expects a list of 2 values"),
        ("types3", "p_Enumeration: 0", r"'p_Enumeration' expects one of the enumeration's"),
    ],
)
def test_bad_start_values_are_refused_at_validation(fmus, fmu, param, pattern):
    port = "u_int" if fmu == "types2" else "u_Int8"
    msg = problems(fmus, scenario({port: "0"}, f"{fmu}.fmu", f", parameters: {{{param}}}"))
    assert pytest.importorskip("re").search(pattern, msg), msg


@pytest.mark.parametrize(
    "fmu,ports,pattern",
    [
        ("types2", "{name: [label]}", r"'label' has type String; the diagram carries numbers"),
        ("types3", "{a: [label]}", r"'label' has type String; the diagram carries numbers"),
    ],
)
def test_mapping_a_string_port_is_an_error(fmus, fmu, ports, pattern):
    port = "u_int" if fmu == "types2" else "u_Int8"
    text = scenario({port: "0"}, f"{fmu}.fmu", f", ports: {ports}")
    assert pytest.importorskip("re").search(pattern, problems(fmus, text))


def test_an_unwired_typed_input_takes_its_start_value(fmus):
    res = run(fmus, scenario({"u_real": "0"}, "types2.fmu"))
    assert res.status == "complete", res.run["error"]
    assert res.signal("plant.y_int")[0, 0] == 1.0  # u_int start 0
    assert res.signal("plant.y_bool")[0, 0] == 1.0  # u_bool start false, invert true
    assert res.signal("plant.y_enum")[0, 0] == 2.0  # u_enum start 1: (1 + 1 - 1) % 3 + 1
