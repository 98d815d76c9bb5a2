"""Tests of the robot2dof plant FMUs (FMI 2.0 and 3.0) built with fmus.build."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.model_description import read_build_description
from fmpy.validation import validate_fmu

import fmus
import fmus.plant
from fmus import build as fb
from fmus.build import (
    CompilerNotFoundError,
    FMUBuildError,
    FMUParameterError,
    build,
    build_fmu,
    list_plants,
    plant_parameters,
)

VARIANTS = ["fmi2-derived", "fmi3-derived", "fmi2-printed", "fmi3-printed"]
STATES = ["q[1]", "q[2]", "qd[1]", "qd[2]"]
OUTPUTS = [*STATES, "qdd[1]", "qdd[2]"]
INPUTS = ["tau[1]", "tau[2]", "tau_ext[1]", "tau_ext[2]"]
DEFAULTS = dict(
    alpha1=0.06256,
    alpha2=0.00289,
    alpha3=0.04194,
    b1=0.0,
    b2=0.0,
    ext_sign=1.0,
    coriolis=0,
    substeps=1,
)


# ---- independent reference implementation ---------------------------------------------


def reference_derivatives(x, u, p):
    """d/dt [q1, q2, qd1, qd2] of the 2-DOF robot, written out with 2x2 matrices."""
    q1, q2, qd1, qd2 = x
    tau = [u[0], u[1]]
    tau_ext = [u[2], u[3]]
    g = 0.5 * p["alpha2"]
    s = math.sin(q1 - q2)
    c = math.cos(q1 - q2)
    M = [[p["alpha1"], -g * s], [-g * s, p["alpha3"]]]
    if p["coriolis"] == 0:
        C = [[0.0, g * c * qd2], [-g * c * qd1, 0.0]]
    else:
        C = [[0.0, g * s * qd2], [g * s * qd1, 0.0]]
    qd = [qd1, qd2]
    b = [p["b1"], p["b2"]]
    rhs = [
        tau[i] + p["ext_sign"] * tau_ext[i] - (C[i][0] * qd[0] + C[i][1] * qd[1]) - b[i] * qd[i]
        for i in range(2)
    ]
    det = M[0][0] * M[1][1] - M[0][1] ** 2
    m12 = M[0][1]
    qdd1 = (M[1][1] * rhs[0] - m12 * rhs[1]) / det
    qdd2 = (-m12 * rhs[0] + M[0][0] * rhs[1]) / det
    return [qd1, qd2, qdd1, qdd2]


def reference_step(x, u, p, h):
    n = p["substeps"]
    dt = h / n
    x = list(x)
    for _ in range(n):
        k1 = reference_derivatives(x, u, p)
        k2 = reference_derivatives([x[i] + 0.5 * dt * k1[i] for i in range(4)], u, p)
        k3 = reference_derivatives([x[i] + 0.5 * dt * k2[i] for i in range(4)], u, p)
        k4 = reference_derivatives([x[i] + dt * k3[i] for i in range(4)], u, p)
        x = [x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in range(4)]
    return x


def inputs_at(t):
    return [
        0.02 * math.sin(2.0 * t),
        -0.015 * math.sin(3.1 * t + 0.4),
        0.01 * math.cos(1.3 * t),
        0.005 * math.sin(5.0 * t),
    ]


def kinetic_energy(x, p):
    q1, q2, qd1, qd2 = x
    g = 0.5 * p["alpha2"]
    m12 = -g * math.sin(q1 - q2)
    return 0.5 * (p["alpha1"] * qd1 * qd1 + 2.0 * m12 * qd1 * qd2 + p["alpha3"] * qd2 * qd2)


def run_against_reference(slave, p, x0, h=1e-3, n=400):
    """Drive the FMU and the reference with the same inputs; max abs deviation."""
    slave.initialize(dict(zip(STATES, x0)))
    x = list(x0)
    worst = 0.0
    for k in range(n):
        t = k * h
        u = inputs_at(t)
        slave.set(dict(zip(INPUTS, u)))
        # outputs at t: states and feedthrough qdd with the new inputs
        ref = x + reference_derivatives(x, u, p)[2:]
        worst = max(worst, max(abs(a - b) for a, b in zip(slave.get(OUTPUTS), ref)))
        slave.step(h)
        x = reference_step(x, u, p, h)
    worst = max(worst, max(abs(a - b) for a, b in zip(slave.get(STATES), x)))
    return worst, x


# ---- build API ---------------------------------------------------------------------------


def test_list_plants_and_parameters():
    assert "robot2dof" in list_plants()
    params = plant_parameters("robot2dof")
    assert params == DEFAULTS
    assert isinstance(params["coriolis"], int) and isinstance(params["substeps"], int)
    assert fmus.build_fmu is build_fmu


def test_unknown_plant():
    with pytest.raises(ValueError, match=r"unknown plant 'nope'.*robot2dof"):
        build_fmu("nope")


@pytest.mark.parametrize("variant", VARIANTS)
def test_validates(built, variant):
    r = built(variant)
    assert r.path.is_file()
    assert validate_fmu(str(r.path)) == []
    md = read_model_description(str(r.path), validate=True)
    assert md.coSimulation is not None and md.modelExchange is not None
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert md.numberOfContinuousStates == 4
    import fmpy

    with zipfile.ZipFile(r.path) as zf:
        names = set(zf.namelist())
    folder = fmpy.platform if r.fmi_version == 2 else fmpy.platform_tuple
    assert f"binaries/{folder}/robot2dof{fmpy.sharedLibraryExtension}" in names
    for src in (
        "model.h",
        "model_config.h",
        "model_runtime.c",
        "model.c",
        "model_variables.c",
        f"fmi{r.fmi_version}_functions.c",
    ):
        assert f"sources/{src}" in names
    if r.fmi_version == 3:
        assert read_build_description(str(r.path))  # sources/buildDescription.xml validates
    (config,) = md.buildConfigurations  # FMI 2: <SourceFiles>, FMI 3: buildDescription.xml
    assert config.modelIdentifier == "robot2dof"
    listed = config.sourceFileSets[0].sourceFiles
    assert set(listed) == {
        "model_runtime.c",
        f"fmi{r.fmi_version}_functions.c",
        "model.c",
        "model_variables.c",
    }
    assert {f"sources/{s}" for s in listed} <= names


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_model_description_variables(built, fmi_version):
    md = read_model_description(str(built(f"fmi{fmi_version}-derived").path))
    by_name = {v.name: v for v in md.modelVariables}
    expected_vr = {
        "q[1]": 1,
        "q[2]": 2,
        "qd[1]": 3,
        "qd[2]": 4,
        "qdd[1]": 5,
        "qdd[2]": 6,
        "tau[1]": 7,
        "tau[2]": 8,
        "tau_ext[1]": 9,
        "tau_ext[2]": 10,
        "alpha1": 11,
        "alpha2": 12,
        "alpha3": 13,
        "b1": 14,
        "b2": 15,
        "ext_sign": 16,
        "coriolis": 17,
        "substeps": 18,
    }
    for name, vr in expected_vr.items():
        assert by_name[name].valueReference == vr
    if fmi_version == 3:
        assert by_name["time"].valueReference == 0
        assert by_name["time"].causality == "independent"
    for n in STATES:
        v = by_name[n]
        assert (v.causality, v.variability, v.initial, float(v.start)) == (
            "output",
            "continuous",
            "exact",
            0.0,
        )
    for n in INPUTS:
        assert by_name[n].causality == "input"
    for n, default in DEFAULTS.items():
        assert by_name[n].causality == "parameter"
        assert float(by_name[n].start) == default
    # output dependencies: q, qd on states only; qdd on states and all four inputs
    deps = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
    for n in STATES:
        assert deps[n] == {n}
    for n in ("qdd[1]", "qdd[2]"):
        assert deps[n] == set(STATES) | set(INPUTS)
    assert [u.variable.name for u in md.derivatives] == ["qd[1]", "qd[2]", "qdd[1]", "qdd[2]"]


def test_cache_reuses_and_rebuilds(tmp_path):
    first = build("robot2dof", fmi_version=2, cache_dir=tmp_path)
    assert first.rebuilt
    mtime = first.path.stat().st_mtime_ns
    second = build("robot2dof", fmi_version=2, cache_dir=tmp_path)
    assert not second.rebuilt
    assert second.path == first.path and second.path.stat().st_mtime_ns == mtime
    # effective parameters define the key: an explicit default is the same FMU
    same = build("robot2dof", fmi_version=2, cache_dir=tmp_path, params={"alpha1": 0.06256})
    assert not same.rebuilt and same.path == first.path
    other = build("robot2dof", fmi_version=2, cache_dir=tmp_path, params={"substeps": 4})
    assert other.rebuilt and other.path != first.path
    v3 = build("robot2dof", fmi_version=3, cache_dir=tmp_path)
    assert v3.rebuilt and v3.path != first.path
    assert first.instantiation_token != other.instantiation_token
    # build_fmu returns the path; out_dir receives a copy
    out = build_fmu("robot2dof", fmi_version=2, cache_dir=tmp_path, out_dir=tmp_path / "out")
    assert out.parent == tmp_path / "out" and out.read_bytes() == first.path.read_bytes()


def test_cache_dir_from_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("TELEOP_COSIM_CACHE", str(tmp_path / "envcache"))
    assert fb.default_cache_dir() == tmp_path / "envcache"
    r = build("robot2dof", fmi_version=2)
    assert r.path.parent == tmp_path / "envcache"
    monkeypatch.delenv("TELEOP_COSIM_CACHE")
    assert fb.default_cache_dir() == Path.home() / ".cache" / "teleop-cosim" / "fmus"


def test_params_change_start_value_and_dynamics(fmu_cache, built, open_slave):
    r = build("robot2dof", fmi_version=2, cache_dir=fmu_cache, params={"alpha1": 0.1})
    assert r.params["alpha1"] == 0.1
    md = read_model_description(str(r.path))
    start = {v.name: v.start for v in md.modelVariables}
    assert float(start["alpha1"]) == 0.1 and float(start["alpha2"]) == 0.00289
    assert validate_fmu(str(r.path)) == []

    p = dict(DEFAULTS, alpha1=0.1)
    x0 = [0.2, -0.1, 0.5, -0.4]
    worst, x_new = run_against_reference(open_slave(r.path), p, x0, n=200)
    assert worst < 1e-9
    worst_default, x_default = run_against_reference(
        open_slave(built("fmi2-derived").path), DEFAULTS, x0, n=200
    )
    assert worst_default < 1e-9
    assert abs(x_new[0] - x_default[0]) > 1e-3


def test_unknown_parameter_is_a_clear_error():
    with pytest.raises(FMUParameterError) as info:
        build_fmu("robot2dof", params={"alpha4": 1.0})
    msg = str(info.value)
    assert "alpha4" in msg and "robot2dof" in msg
    for name in DEFAULTS:
        assert name in msg
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    "params, fragment",
    [
        ({"substeps": 0}, "substeps"),
        ({"substeps": 1.5}, "integer"),
        ({"coriolis": 2}, "coriolis"),
        ({"alpha1": float("nan")}, "finite"),
        ({"alpha1": "0.1"}, "number"),
        ({"ext_sign": True}, "number"),
        ({"substeps": 10**12}, "32-bit integer"),
    ],
)
def test_invalid_parameter_values(params, fragment):
    with pytest.raises(FMUParameterError, match=fragment):
        build_fmu("robot2dof", params=params)


def test_missing_compiler(monkeypatch, tmp_path):
    empty = tmp_path / "empty-bin"
    empty.mkdir()
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    monkeypatch.setenv("PATH", str(empty))
    with pytest.raises(CompilerNotFoundError) as info:
        build_fmu("robot2dof", cache_dir=tmp_path)
    assert str(info.value) == (
        "no C compiler found (looked for $CC, gcc, cc): install gcc or set CC"
    )
    assert isinstance(info.value, RuntimeError)


def test_cc_environment_variable_is_used(monkeypatch, tmp_path):
    gcc = shutil.which("gcc") or shutil.which("cc")
    monkeypatch.setenv("CC", f"{gcc} -g0")
    assert fb.find_compiler() == [gcc, "-g0"]


def test_compiler_error_carries_stderr(monkeypatch, tmp_path):
    fake_pkg = tmp_path / "pkg"
    shutil.copytree(fb.PACKAGE_DIR / "robot2dof", fake_pkg / "robot2dof")
    model_c = fake_pkg / "robot2dof" / "model.c"
    model_c.write_text(model_c.read_text() + "\nthis is not C;\n")
    monkeypatch.setattr(fmus.plant, "PACKAGE_DIR", fake_pkg)  # where plants are found
    with pytest.raises(FMUBuildError) as info:
        build("robot2dof", cache_dir=tmp_path / "cache")
    msg = str(info.value)
    assert "model.c" in msg and "error" in msg


def test_sources_rebuild_from_the_fmu(built, tmp_path):
    """sources/ alone (plus the standard FMI headers) compiles to a working library."""
    import fmpy

    gcc = shutil.which("gcc") or shutil.which("cc")
    for variant in ("fmi2-derived", "fmi3-derived"):
        r = built(variant)
        d = tmp_path / variant
        with zipfile.ZipFile(r.path) as zf:
            zf.extractall(d)
        c_files = sorted(str(p) for p in (d / "sources").glob("*.c"))
        lib = d / "rebuilt.so"
        subprocess.run(
            [
                gcc,
                "-shared",
                "-fPIC",
                "-std=c99",
                "-I",
                str(d / "sources"),
                "-I",
                os.path.join(os.path.dirname(fmpy.__file__), "c-code"),
                *c_files,
                "-o",
                str(lib),
                "-lm",
            ],
            check=True,
            capture_output=True,
        )
        assert lib.stat().st_size > 0


# ---- simulation with fmpy ----------------------------------------------------------------


def _input_signal(stop=0.5, n=51):
    t = np.linspace(0.0, stop, n)
    u = np.array([inputs_at(ti) for ti in t])
    dtype = [("time", float)] + [(name, float) for name in INPUTS]
    return np.array([(t[i], *u[i]) for i in range(n)], dtype=dtype)


@pytest.mark.parametrize("variant", VARIANTS)
def test_simulate_fmu_co_simulation(built, variant):
    res = simulate_fmu(
        str(built(variant).path),
        stop_time=0.5,
        output_interval=0.01,
        input=_input_signal(),
        start_values={"q[1]": 0.3, "qd[2]": -0.2},
    )
    assert res["time"][-1] == pytest.approx(0.5)
    assert res["q[1]"][0] == 0.3
    for name in OUTPUTS:
        assert np.all(np.isfinite(res[name]))


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_model_exchange_agrees_with_co_simulation(built, fmi_version):
    """fmpy's CVode on the ME interface reproduces the RK4 co-simulation (constant input)."""
    path = str(built(f"fmi{fmi_version}-derived").path)
    start = {
        "q[1]": 0.4,
        "q[2]": -0.2,
        "qd[1]": 0.8,
        "qd[2]": -1.0,
        "tau[1]": 0.01,
        "tau[2]": -0.02,
        "tau_ext[1]": 0.005,
    }
    cs = simulate_fmu(path, stop_time=0.5, output_interval=1e-3, start_values=start)
    me = simulate_fmu(
        path,
        fmi_type="ModelExchange",
        stop_time=0.5,
        output_interval=1e-2,
        relative_tolerance=1e-9,
        start_values=start,
    )
    for name in STATES:
        assert me[name][-1] == pytest.approx(cs[name][-1], abs=1e-6)


# ---- co-simulation numerics --------------------------------------------------------------


@pytest.mark.parametrize("variant", VARIANTS)
def test_matches_python_reference(built, open_slave, variant):
    p = dict(DEFAULTS, coriolis=1 if "printed" in variant else 0)
    worst, _ = run_against_reference(open_slave(built(variant).path), p, [0.3, -0.2, 0.4, -0.6])
    assert worst < 1e-9


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_matches_reference_with_friction_slave_sign_and_substeps(
    fmu_cache, open_slave, fmi_version
):
    params = {"b1": 0.01, "b2": 0.02, "ext_sign": -1, "substeps": 3, "coriolis": 1, "alpha3": 0.05}
    r = build("robot2dof", fmi_version=fmi_version, cache_dir=fmu_cache, params=params)
    p = dict(DEFAULTS, **params)
    worst, _ = run_against_reference(open_slave(r.path), p, [0.1, 0.2, -0.3, 0.9], h=2e-3)
    assert worst < 1e-9


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_feedthrough_of_inputs_to_qdd(built, open_slave, fmi_version):
    s = open_slave(built(f"fmi{fmi_version}-derived").path)
    x0 = [0.7, 0.1, 0.3, -0.2]
    s.initialize(dict(zip(STATES, x0)))
    for _ in range(5):
        s.step(1e-3)
    x = s.get(STATES)
    before = s.get(["qdd[1]", "qdd[2]"])
    assert before == pytest.approx(reference_derivatives(x, [0, 0, 0, 0], DEFAULTS)[2:], abs=1e-12)
    u = [0.05, -0.03, 0.02, 0.01]
    s.set(dict(zip(INPUTS, u)))  # no doStep
    after = s.get(["qdd[1]", "qdd[2]"])
    assert s.get(STATES) == x
    assert abs(after[0] - before[0]) > 0.1
    assert after == pytest.approx(reference_derivatives(x, u, DEFAULTS)[2:], abs=1e-12)
    # M qdd = tau + tau_ext - C qd (derived C)
    g = 0.5 * DEFAULTS["alpha2"]
    sn, cs = math.sin(x[0] - x[1]), math.cos(x[0] - x[1])
    lhs1 = DEFAULTS["alpha1"] * after[0] - g * sn * after[1]
    lhs2 = -g * sn * after[0] + DEFAULTS["alpha3"] * after[1]
    assert lhs1 == pytest.approx(u[0] + u[2] - g * cs * x[3] * x[3], abs=1e-12)
    assert lhs2 == pytest.approx(u[1] + u[3] + g * cs * x[2] * x[2], abs=1e-12)


def _energy_drift(slave, h=1e-2, n=200):
    slave.initialize({"q[1]": 0.5, "q[2]": -0.3, "qd[1]": 1.0, "qd[2]": -2.0})
    e0 = kinetic_energy(slave.get(STATES), DEFAULTS)
    worst = 0.0
    for _ in range(n):
        slave.step(h)
        worst = max(worst, abs(kinetic_energy(slave.get(STATES), DEFAULTS) - e0) / e0)
    return worst


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_energy_conserved_with_derived_coriolis_only(built, open_slave, fmi_version):
    derived = _energy_drift(open_slave(built(f"fmi{fmi_version}-derived").path))
    printed = _energy_drift(open_slave(built(f"fmi{fmi_version}-printed").path))
    assert derived < 1e-9  # RK4 error only (measured ~2e-11)
    assert printed > 1e-3  # measured ~5e-2: the printed C is not skew-symmetric
    assert printed > 1e5 * derived


# ---- FMU state -----------------------------------------------------------------------------


def _state_api(slave):
    f = slave.fmu
    if slave.version == 2:
        return (
            f.getFMUstate,
            f.setFMUstate,
            f.freeFMUstate,
            f.serializeFMUstate,
            f.deSerializeFMUstate,
        )
    return (
        f.getFMUState,
        f.setFMUState,
        f.freeFMUState,
        f.serializeFMUState,
        f.deserializeFMUState,
    )


def _trajectory(slave, n=20, h=1e-3):
    out = []
    for _ in range(n):
        slave.set(dict(zip(INPUTS, inputs_at(slave.time))))
        slave.step(h)
        out.append(slave.get(OUTPUTS))
    return out


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_get_set_and_serialize_fmu_state(built, open_slave, fmi_version):
    path = built(f"fmi{fmi_version}-derived").path
    s = open_slave(path)
    get_state, set_state, free_state, serialize, deserialize = _state_api(s)
    s.initialize({"q[1]": 0.2, "qd[1]": 0.5})
    _trajectory(s, n=5)
    t0 = s.time
    state = get_state()
    first = _trajectory(s)
    set_state(state)
    s.time = t0
    assert _trajectory(s) == first

    blob = serialize(state)
    assert isinstance(blob, bytes) and len(blob) > 0
    restored = deserialize(blob)
    assert serialize(restored) == blob
    set_state(restored)
    s.time = t0
    assert _trajectory(s) == first

    # a second instance of the same FMU continues from the serialized state
    other = open_slave(path, name="other").initialize()
    _, o_set, o_free, _, o_deser = _state_api(other)
    o_state = o_deser(blob)
    o_set(o_state)
    other.time = t0
    assert _trajectory(other) == first
    o_free(o_state)

    # garbage is rejected with a message
    with pytest.raises(FMICallException):
        deserialize(b"\0" * len(blob))
    assert "DeserializeFMUState" in s.log_text()
    free_state(restored)
    free_state(state)


def test_serialized_state_of_other_parameters_is_rejected(fmu_cache, built, open_slave):
    s = open_slave(built("fmi2-derived").path).initialize()
    blob = s.fmu.serializeFMUstate(s.fmu.getFMUstate())
    r = build("robot2dof", fmi_version=2, cache_dir=fmu_cache, params={"alpha1": 0.1})
    other = open_slave(r.path, name="other").initialize()
    with pytest.raises(FMICallException):
        other.fmu.deSerializeFMUstate(blob)
    assert "instantiation token mismatch" in other.log_text()


# ---- error statuses and state checks --------------------------------------------------------


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_singular_mass_matrix_returns_error(built, open_slave, fmi_version):
    s = open_slave(built(f"fmi{fmi_version}-derived").path)
    s.initialize({"q[1]": 1.0, "q[2]": 0.0})
    s.step(1e-3)
    get_state, set_state, free_state, _, _ = _state_api(s)
    good = get_state()
    s.set({"alpha1": 0.0})  # tunable: accepted between steps
    with pytest.raises(FMICallException) as info:
        s.step(1e-3)
    assert info.value.status == 3  # fmi2Error / fmi3Error
    log = s.log_text()
    assert "singular mass matrix" in log and "alpha1 = 0" in log and "q[1] =" in log
    # outputs can still be read for diagnosis; further steps are refused
    assert s.get(["q[1]"])[0] == pytest.approx(1.0, abs=1e-3)
    with pytest.raises(FMICallException):
        s.step(1e-3)
    assert "illegal call" in s.log_text()
    # rolling back to a saved FMU state leaves the Error state
    set_state(good)
    s.time = 1e-3
    s.step(1e-3)
    assert s.get(["alpha1"]) == [DEFAULTS["alpha1"]]
    free_state(good)


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_non_finite_state_returns_error(built, open_slave, fmi_version):
    s = open_slave(built(f"fmi{fmi_version}-derived").path).initialize()
    s.set({"tau[1]": 1e306})
    with pytest.raises(FMICallException):
        s.step(1.0)
    assert "not finite" in s.log_text() or "non-finite" in s.log_text()


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_bad_parameters_rejected_at_initialization(fmu_cache, open_slave, fmi_version):
    r = build("robot2dof", fmi_version=fmi_version, cache_dir=fmu_cache, params={"alpha1": 0.0})
    s = open_slave(r.path)
    with pytest.raises(FMICallException):
        s.initialize()
    assert "not positive definite" in s.log_text() and "alpha1" in s.log_text()


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_calls_in_the_wrong_state_are_errors(built, open_slave, fmi_version):
    s = open_slave(built(f"fmi{fmi_version}-derived").path)
    with pytest.raises(FMICallException):
        s.step(1e-3)  # before initialization
    assert "DoStep: illegal call in state Instantiated" in s.log_text()
    with pytest.raises(FMICallException):
        s.set({"qdd[1]": 1.0})  # calculated output
    assert '"qdd[1]"' in s.log_text()
    s.initialize()
    with pytest.raises(FMICallException):
        s.set({"coriolis": 1})  # fixed parameter after initialization
    assert '"coriolis"' in s.log_text() and "cannot be set" in s.log_text()
    with pytest.raises(FMICallException):
        s.set({"q[1]": 1.0})  # state output after initialization
    with pytest.raises(FMICallException):
        s.set({"tau[1]": float("nan")})
    assert "not finite" in s.log_text()
    with pytest.raises(FMICallException):
        s.fmu.doStep(0.0, 0.0)
    assert "step size must be > 0" in s.log_text()
    vr_unknown = 99
    with pytest.raises(FMICallException):
        if fmi_version == 2:
            s.fmu.getReal([vr_unknown])
        else:
            s.fmu.getFloat64([vr_unknown])
    assert "unknown value reference 99" in s.log_text()
    # still usable after rejected calls
    s.set({"tau[1]": 0.1})
    s.step(1e-3)
    assert s.get(["qd[1]"])[0] > 0.0
    if fmi_version == 3:
        assert s.fmu.getFloat64([0])[0] == pytest.approx(1e-3)  # time


def test_wrong_guid_is_refused(built, unzipped):
    from fmpy.fmi2 import FMU2Slave

    path = built("fmi2-derived").path
    md = read_model_description(str(path))
    fmu = FMU2Slave(
        guid="{00000000-0000-0000-0000-000000000000}",
        unzipDirectory=str(unzipped(path)),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="x",
    )
    with pytest.raises(Exception, match="instantiate"):
        fmu.instantiate()


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_reset_restores_start_values(built, open_slave, fmi_version):
    s = open_slave(built(f"fmi{fmi_version}-derived").path)
    s.initialize({"q[1]": 0.5, "tau[1]": 0.2})
    s.step(0.01)
    s.fmu.reset()
    s.initialize()
    assert s.get([*STATES, "tau[1]"]) == [0.0] * 5


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_debug_logging_reports_life_cycle(built, open_slave, fmi_version):
    s = open_slave(built(f"fmi{fmi_version}-derived").path)
    s.initialize()
    assert not any(status == "OK" for status, _, _ in s.messages)  # loggingOn=False
    s.fmu.setDebugLogging(True, ["logEvents"])
    s.fmu.terminate()
    assert ("OK", "logEvents") in {(st, cat) for st, cat, _ in s.messages}
    with pytest.raises(FMICallException):
        s.fmu.setDebugLogging(True, ["noSuchCategory"])
    assert 'unknown log category "noSuchCategory"' in s.log_text()
