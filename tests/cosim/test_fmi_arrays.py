"""FMI 3 arrays as vector ports (row-major, one typed getter/setter call with nValues),
array start values (flat or nested lists), dimensions given by a structural parameter set in
Configuration Mode, with the C test FMU data/fmi_types/arrays3.c: results equal to
``fmpy.simulate_fmu`` to the last bit and to the FMU's equations; bad sizes, shapes and
types refused with the variable, the shape and what is expected."""

from __future__ import annotations

import re
import shutil

import fmpy
import numpy as np
import pytest
from fmpy.model_description import read_model_description
from fmpy.simulation import instantiate_fmu

from cosim import api
from cosim.cli import main
from cosim.errors import ScenarioError
from cosim.fmi.model import read_fmu
from tests.cosim.fmi_test_fmus import build_test_fmu

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")

H = 0.125
K = "floor(8*t)"  # 0, 1, 2, ... at the communication points t = k/8
SOURCES = {  # port -> one expression per element (row-major for A[2,3])
    "A": ["0.5*t - 0.3", "t*t", "3", "-t", "0.1*t", "sin(t)"],
    "K": [f"{K} - 3", f"2*{K}", "-7"],
    "F": ["0.1*t - 0.05", "1/3 + t"],
    "fl": [f"{K} - 2*floor(4*t)", f"1 - ({K} - 2*floor(4*t))"],
    "x": ["t", "1 - t", "0.25"],
}
OUT_SIZES = {"B": 6, "K2": 3, "G": 2, "nfl": 2, "cx": 3, "S": 3}
DTYPES = {"A": np.float64, "K": np.int32, "F": np.float32, "fl": np.bool_, "x": np.float64}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("fmi_arrays")
    build_test_fmu(d, "arrays3")
    return d


def scenario(sources: dict, params: str = "", stop: float = 2.0, engine: str = "interpreted"):
    blocks = "".join(
        f"  s_{p}: {{type: expression, params: {{expr: [{', '.join(map(repr, e))}]}}}}\n"
        for p, e in sources.items()
    )
    conns = ", ".join(f"s_{p}.y -> plant.{p}" for p in sources)
    return (
        f"blocks:\n{blocks}  plant: {{type: fmu, params: {{path: arrays3.fmu{params}}}}}\n"
        f"connections: [{conns}]\nsolver: {{step: {H}, stop: {stop}, engine: {engine}}}\n"
    )


def run(folder, text):
    return api.run(api.loads(text, base_dir=str(folder), filename="t.yaml"))


def problems(folder, text) -> str:
    with pytest.raises(ScenarioError) as ei:
        api.validate(api.loads(text, base_dir=str(folder), filename="t.yaml"))
    return "\n".join(p.message for p in ei.value.problems)


def held_input(res, sources: dict, n: dict) -> np.ndarray:
    """fmpy's input signal of what the plant got: over [t_k, t_k+1] the source's value at
    t_k+1 (Gauss-Seidel), which fmpy applies from row k; array columns with their size."""
    t = res.time
    cols = [("time", np.float64)] + [(p, DTYPES[p], (n[p],)) for p in sources]
    rows = []
    for k in range(len(t)):
        j = min(k + 1, len(t) - 1)
        rows.append((t[k], *(res.signal(f"s_{p}.y")[j] for p in sources)))
    return np.array(rows, dtype=cols)


def test_array_ports_have_their_total_sizes_and_strings_stay_out(folder):
    info = read_fmu(folder / "arrays3.fmu")
    sizes = {n: info.port_size(vs) for n, vs in (*info.inputs, *info.outputs)}
    assert sizes == {"A": 6, "K": 3, "F": 2, "fl": 2, "x": 3}  | {
        "B": 6, "K2": 3, "G": 2, "nfl": 2, "cx": 3, "S": 3
    }  # fmt: skip
    assert info.shapes["A"] == (2, 3) and info.shapes["x"] == (3,)  # n's start
    assert "label" not in sizes  # a String output is not a port
    five = read_fmu(folder / "arrays3.fmu", parameters={"n": 5})
    assert {n: five.port_size(vs) for n, vs in five.outputs}["cx"] == 5
    assert five.shapes["w"] == (5,) and five.shapes["B"] == (2, 3)


@pytest.mark.parametrize("engine", ["interpreted", "compiled"])
def test_array_ports_equal_fmpy_and_the_equations_to_the_last_bit(folder, engine):
    scale = [[1.5, -2.0, 3.0], [0.25, 5.0, 1.0 / 3.0]]  # nested, of shape [2,3]
    w = [2.0, -1.0, 0.5]
    params = f", parameters: {{scale: {scale}, w: {w}}}"
    res = run(folder, scenario(SOURCES, params, engine=engine))
    assert res.status == "complete", res.run["error"]
    # fmpy 0.3.32's Input takes float arrays, one table per type (A[6] and x[3], Float64
    # both, go in two runs; each output depends on one input only), but not discrete arrays
    # (it indexes their events as if flat): K and fl are set here with fmpy's own setters as
    # its Input would, from the start (row 0) and after each recorded step (row k).
    sizes = {"A": 6, "K": 3, "F": 2, "fl": 2, "x": 3}
    held = held_input(res, SOURCES, sizes)

    def set_discrete(time, recorder):
        k = round(time / H)
        recorder.fmu.setInt32([5], held["K"][k].tolist())
        recorder.fmu.setBoolean([9], held["fl"][k].tolist())
        return True

    starts = {"scale": np.ravel(scale).tolist(), "w": w}
    first = {"K": held["K"][0].tolist(), "fl": held["fl"][0].tolist()}
    for ins, outs, cb in (
        (("A", "F"), ("B", "K2", "G", "nfl"), set_discrete),
        (("x",), ("cx", "S"), None),
    ):
        ref = fmpy.simulate_fmu(
            str(folder / "arrays3.fmu"),
            stop_time=2.0,
            step_size=H,
            output_interval=H,
            input=held_input(res, {p: SOURCES[p] for p in ins}, sizes),
            start_values=starts | (first if cb else {}),
            output=list(outs),
            step_finished=cb,
        )
        assert np.array_equal(ref["time"], res.time)
        for port in outs:
            y = res.signal(f"plant.{port}")
            size = OUT_SIZES[port]
            assert y.shape == (len(res.time), size)
            r = np.asarray(ref[port], dtype=float).reshape(len(res.time), size)
            # row 0 is taken with the source at t_0 here, the held value in fmpy
            assert np.array_equal(y[1:], r[1:]), port
    u = {p: res.signal(f"s_{p}.y") for p in SOURCES}
    assert np.array_equal(res.signal("plant.B"), u["A"] * np.ravel(scale))  # row-major
    assert np.array_equal(res.signal("plant.K2"), 2 * u["K"])
    g = u["F"].astype(np.float32) + np.float32(0.5)
    assert np.array_equal(res.signal("plant.G"), g.astype(float))
    assert np.array_equal(res.signal("plant.nfl"), 1.0 - u["fl"])
    assert np.array_equal(res.signal("plant.cx"), np.cumsum(u["x"] * w, axis=1))
    S = np.zeros(3)
    for xk in u["x"][1:]:  # S += h x over each step, x held at the step's end value
        S = S + H * xk
    assert np.array_equal(res.signal("plant.S")[-1], S)


def test_a_structural_parameter_sizes_the_arrays_and_is_set_in_configuration_mode(folder):
    n, w = 5, [1.0, 0.5, 0.25, 2.0, -3.0]
    x = ["t", "1 - t", "0.25", "2*t", "-1"]
    res = run(folder, scenario({"x": x}, f", parameters: {{n: {n}, w: {w}}}"))
    assert res.status == "complete", res.run["error"]
    assert res.signal("plant.cx").shape == (len(res.time), n)
    # the FMU refuses n outside Configuration Mode: fmpy's simulate_fmu sets it in the
    # Instantiated state and fails
    with pytest.raises(Exception, match="fmi3SetUInt64"):
        fmpy.simulate_fmu(str(folder / "arrays3.fmu"), stop_time=0.5, start_values={"n": n})
    # the referee: fmpy's own instance, configured with fmpy's Configuration Mode calls
    unzip = fmpy.extract(str(folder / "arrays3.fmu"))
    md = read_model_description(unzip)
    for v in md.modelVariables:
        if v.name in ("x", "w", "cx", "S"):
            v.shape = (n,)
    fmu = instantiate_fmu(unzip, md, "CoSimulation")
    try:
        fmu.enterConfigurationMode()
        fmu.setUInt64([1], [n])
        fmu.exitConfigurationMode()
        sig = np.array(
            [
                (t, res.signal("s_x.y")[min(k + 1, len(res.time) - 1)])
                for k, t in enumerate(res.time)
            ],
            dtype=[("time", np.float64), ("x", np.float64, (n,))],
        )
        ref = fmpy.simulate_fmu(
            unzip,
            fmu_instance=fmu,
            model_description=md,
            stop_time=2.0,
            step_size=H,
            output_interval=H,
            input=sig,
            start_values={"w": w},
            output=["cx", "S"],
        )
    finally:
        fmu.freeInstance()
        shutil.rmtree(unzip, ignore_errors=True)
    assert np.array_equal(res.signal("plant.cx")[1:], ref["cx"][1:])
    assert np.array_equal(res.signal("plant.S"), ref["S"])
    u = res.signal("s_x.y")
    assert np.array_equal(res.signal("plant.cx"), np.cumsum(u * w, axis=1))


def test_an_array_port_map_mixes_types_and_an_unwired_array_takes_its_start(folder):
    # one port u = [A (Float64, 6 values), K (Int32, 3 values)]; x, F, fl left unwired
    src = ["t", "1", "2", "3", "4", "5", f"{K}", "2", "-1"]
    text = scenario({"u": src}, ", ports: {u: [A, K]}")
    res = run(folder, text)
    assert res.status == "complete", res.run["error"]
    u = res.signal("s_u.y")
    assert np.array_equal(res.signal("plant.B"), u[:, :6] * np.arange(1.0, 7.0))
    assert np.array_equal(res.signal("plant.K2"), 2 * u[:, 6:])
    assert np.array_equal(res.signal("plant.G"), np.full((len(res.time), 2), 0.5))
    assert np.array_equal(res.signal("plant.nfl"), np.ones((len(res.time), 2)))
    assert np.array_equal(res.signal("plant.cx"), np.zeros((len(res.time), 3)))


def test_inspect_shows_dimensions_and_resolved_sizes(folder, capsys):
    assert main(["fmu", "inspect", str(folder / "arrays3.fmu")]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split() for line in out.splitlines() if line.strip()}
    assert rows["x"][1:] == ["input", "continuous", "Float64", "[n=3]", "0", "0", "0"]
    assert rows["scale"][1:5] == ["parameter", "fixed", "Float64", "[2,3]"]
    assert "input  A[6] = A[2,3]" in out
    assert "output cx[3] = cx[3]  (feedthrough: x)" in out


@pytest.mark.parametrize(
    "param,pattern",
    [
        (
            "scale: [1, 2, 3]",
            r"'scale' is an array \[2,3\]: expects a list of 6 values or a "
            r"nested list of shape \[2,3\], got 3 \(Float64\)",
        ),
        ("scale: 2", r"'scale' is an array \[2,3\]: expects a list of 6 values"),
        ("scale: [[1, 2], [3, 4], [5, 6]]", r"'scale' .*needs 2 entries at the top level, got 3"),
        ("scale: [[1, 2, 3], [4, 5]]", r"'scale' .*needs 3 entries at \[1\], got 2 entries"),
        ("scale: [[1, 2, 3], [4, 5, [6]]]", r"'scale' .*has a list at \[1\]\[2\]"),
        ("w: [1, 2]", r"'w' is an array \[3\]: expects a list of 3 values"),
        ("n: 5, w: [1, 2, 3]", r"'w' is an array \[5\]: expects a list of 5 values"),
        ("K: [1, 2.5, 3]", r"'K' element \[1\] expects a 32-bit integer in \[-2147483648, "),
        ("fl: [0, 2]", r"'fl' element \[1\] expects 0 or 1 \(false or true\) \(Boolean\)"),
        ("F: [0, 1.0e+39]", r"'F' element \[1\] expects a number within float32's range"),
        ("n: 0", r"array 'x': its dimension 'n' \(parameters\) must be an integer >= 1, got 0"),
        ("n: 2.5", r"its dimension 'n' \(parameters\) must be an integer >= 1, got 2\.5"),
        ("n: -1", r"^[^\n]*x': its dimension 'n' \(parameters\) must be an integer >= 1, got -1$"),
    ],
)
def test_bad_array_start_values_are_refused_at_validation(folder, param, pattern):
    msg = problems(folder, scenario({"x": ["t", "t", "t"]}, f", parameters: {{{param}}}"))
    assert re.search(pattern, msg), msg


def test_a_structural_parameter_in_initial_is_refused(folder):
    text = scenario({"x": ["t", "t", "t"]}).replace(
        "{path: arrays3.fmu}}", "{path: arrays3.fmu}, initial: {n: 4}}"
    )
    msg = problems(folder, text)
    assert "initial: 'n' sets the dimension of an array; give it in the block's 'parameters'" in msg


def test_a_wire_of_the_wrong_size_and_a_bad_element_are_errors(folder):
    msg = problems(folder, scenario({"A": ["t", "t"]}))  # A takes 6 values
    assert re.search(r"plant\.A.*\b6\b", msg) and re.search(r"\b2\b", msg), msg
    res = run(folder, scenario({"K": ["1", "t + 0.0625", "3"]}, stop=0.25))
    assert res.status != "complete"
    err = str(res.run["error"])
    assert "input port 'K' (variable 'K[1]', Int32) got 0.0625; it takes a 32-bit" in err, err


def test_a_dimension_the_fmu_refuses_fails_with_its_log(folder):
    res = run(folder, scenario({"x": ["t"] * 9}, ", parameters: {n: 9}", stop=0.25))
    assert res.status != "complete"
    err = str(res.run["error"])
    assert "initialization" in err and "n not in 1..8" in err, err


def test_ssp_export_refuses_used_arrays_and_leaves_unused_ones_out(folder, tmp_path):
    import zipfile

    from cosim.ssp import SSPError, export_ssp

    fmu = str(folder / "arrays3.fmu")
    used = tmp_path / "used.yaml"
    used.write_text(
        f"blocks:\n  a: {{type: fmu, params: {{path: {fmu}}}}}\n"
        f"  plant: {{type: fmu, params: {{path: {fmu}}}}}\n"
        "connections: [a.cx -> plant.x]\nsolver: {step: 0.1, stop: 1}\n"
    )
    with pytest.raises(SSPError, match=r"block 'a': FMI 3 arrays \(cx\[3\]\) have no SSP"):
        export_ssp(used, tmp_path / "a.ssp")
    started = tmp_path / "started.yaml"
    started.write_text(
        f"blocks:\n  plant: {{type: fmu, params: {{path: {fmu}, "
        "parameters: {scale: [1, 2, 3, 4, 5, 6]}}}\nsolver: {step: 0.1, stop: 1}\n"
    )
    with pytest.raises(SSPError, match=r"FMI 3 arrays \(scale\[2,3\]\) have no SSP"):
        export_ssp(started, tmp_path / "s.ssp")
    alone = tmp_path / "alone.yaml"  # nothing uses an array: they are no connectors
    alone.write_text(
        f"blocks:\n  plant: {{type: fmu, params: {{path: {fmu}}}}}\n"
        "solver: {step: 0.1, stop: 1}\n"
    )
    export_ssp(alone, tmp_path / "alone.ssp")
    with zipfile.ZipFile(tmp_path / "alone.ssp") as z:
        assert "Connector" not in z.read("SystemStructure.ssd").decode()
