"""The pd2dof controller FMU (FMI 2.0 and 3.0, fmus/pd2dof): built, validated by fmpy,
simulated by fmpy.simulate_fmu, against the analytic solution of its equations
(dr/dt = (q_ref - r) / t_f, tau = kp (r - q) + kd (dr/dt - qd)) and at RK4's order."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from fmus.build import build, list_plants

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")

Q_REF, Q, QD = (0.5, -0.2), (0.1, 0.3), (0.05, -0.1)
KP, KD, T_F = (2.0, 1.0), (0.3, 0.2), 0.05  # plant.toml's start values


def run(fmi_version: int, fmu_cache, h: float, stop: float = 0.5, **params):
    path = build("pd2dof", fmi_version=fmi_version, cache_dir=fmu_cache).path
    starts = {f"{n}[{j + 1}]": v[j] for n, v in (("q_ref", Q_REF), ("q", Q), ("qd", QD))
              for j in range(2)}  # fmt: skip
    return simulate_fmu(
        str(path),
        start_values={**starts, **params},
        step_size=h,
        output_interval=h,
        stop_time=stop,
        output=["r[1]", "r[2]", "rd[1]", "rd[2]", "tau[1]", "tau[2]"],
    )


def test_listed_and_validated(fmu_cache):
    assert "pd2dof" in list_plants()
    for v in (2, 3):
        assert validate_fmu(str(build("pd2dof", fmi_version=v, cache_dir=fmu_cache).path)) == []


@pytest.mark.parametrize("v", [2, 3])
def test_matches_the_analytic_solution(v, fmu_cache):
    res = run(v, fmu_cache, 0.001)
    t = res["time"]
    assert t[-1] == pytest.approx(0.5)
    for j in range(2):
        n = f"[{j + 1}]"
        r = Q_REF[j] * (1 - np.exp(-t / T_F))  # r(0) = 0
        rd = (Q_REF[j] - r) / T_F
        # RK4 at h / t_f = 0.02: the relative error of exp(-t / t_f) stays below 1e-9
        assert np.allclose(res["r" + n], r, rtol=0, atol=1e-9)
        assert np.allclose(res["rd" + n], rd, rtol=0, atol=2e-8)
        assert np.allclose(res["tau" + n], KP[j] * (r - Q[j]) + KD[j] * (rd - QD[j]), atol=1e-8)


def test_fourth_order_as_the_step_shrinks(fmu_cache):
    exact = Q_REF[0] * (1 - math.exp(-0.2 / T_F))
    errs = [abs(run(2, fmu_cache, h, stop=0.2)["r[1]"][-1] - exact) for h in (0.01, 0.005)]
    assert 14 < errs[0] / errs[1] < 18  # RK4: 2^4


def test_gains_are_start_values(fmu_cache):
    res = run(3, fmu_cache, 0.001, stop=0.1, kp1=5.0, kd2=0.0)
    tau1 = 5.0 * (res["r[1]"] - Q[0]) + KD[0] * (res["rd[1]"] - QD[0])
    assert np.allclose(res["tau[1]"], tau1, rtol=0, atol=1e-15)
    assert np.allclose(res["tau[2]"], KP[1] * (res["r[2]"] - Q[1]), rtol=0, atol=1e-15)


def test_bad_time_constant_fails_initialization(fmu_cache):
    with pytest.raises(Exception, match=r"fmi2ExitInitializationMode failed with status 3"):
        run(2, fmu_cache, 0.001, stop=0.01, t_f=0.0)
