"""The URDF scenarios (slow): every file under scenarios/urdf/ runs to completion in C, and a
URDF pair means the same under both engines, both master algorithms and both couplings."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from cosim import api

URDF_SCENARIOS = sorted((Path(__file__).resolve().parents[2] / "scenarios" / "urdf").glob("*.yaml"))


@pytest.mark.slow
@pytest.mark.parametrize("path", URDF_SCENARIOS, ids=[p.stem for p in URDF_SCENARIOS])
def test_every_urdf_scenario_runs_to_completion_in_c(path, tmp_path):
    res = api.run(api.load(path), out_dir=tmp_path)
    assert res.run["status"] == "complete", res.run["error"]
    assert res.run["engine"] == "c", res.run.get("engine_note")
    assert res.run["t_end"] == pytest.approx(api.load(path).solver.stop)


PAIR = """\
blocks:
  hand: {type: expression, params: {expr: ["0.05*sin(5*t)", "0.05*cos(4*t)", "0.02"]}}
  master:
    type: urdf_robot
    params: {urdf: robots/haptic_3dof.urdf, external_torque: true}
    initial: {q: [0.3, 0.2, -0.1]}
  slave: {type: urdf_robot, params: {urdf: robots/haptic_3dof.urdf}, initial: {q: 0.3}}
  error: {type: sum, params: {n: 3, signs: "+-"}}
  rate: {type: sum, params: {n: 3, signs: "+-"}}
  kp: {type: gain, params: {n: 3, k: 2.0}}
  kd: {type: gain, params: {n: 3, k: 0.02}}
  coupling: {type: sum, params: {n: 3, signs: "++"}}
  g_m: {type: urdf_gravity, params: {urdf: robots/haptic_3dof.urdf}}
  g_s: {type: urdf_gravity, params: {urdf: robots/haptic_3dof.urdf}}
  tau_m: {type: sum, params: {n: 3, signs: "+-"}}
  tau_s: {type: sum, params: {n: 3, signs: "++"}}
  acc: {type: gain, params: {n: 3, k: 0.001}}     # the master's qdd (feedthrough) in a sum
connections:
  - hand.y -> master.tau_ext
  - master.q -> error.u0
  - slave.q -> error.u1
  - master.qd -> rate.u0
  - slave.qd -> rate.u1
  - error.y -> kp.u
  - rate.y -> kd.u
  - kp.y -> coupling.u0
  - kd.y -> coupling.u1
  - master.q -> g_m.q
  - slave.q -> g_s.q
  - g_m.tau -> tau_m.u0
  - coupling.y -> tau_m.u1
  - g_s.tau -> tau_s.u0
  - coupling.y -> tau_s.u1
  - tau_m.y -> master.tau
  - tau_s.y -> slave.tau
  - master.qdd -> acc.u
solver: {step: 0.001, stop: 0.3}
"""


def pair_q(alg: str, coup: str, engine: str = "compiled", step: float = 0.001, stop=0.3):
    over = [f"solver.algorithm={alg}", f"solver.coupling={coup}", f"solver.engine={engine}",
            f"solver.step={step}", f"solver.stop={stop}"]  # fmt: skip
    res = api.run(api.loads(PAIR, overrides=over))
    assert res.run["status"] == "complete"
    assert res.run["engine"] == ("c" if engine == "compiled" else "interpreted")
    q = [res[f"{r}.q[{i}]"] for r in ("master", "slave") for i in range(3)]
    return np.array([*q, res["acc.y[2]"]])


SETTINGS = list(itertools.product(("jacobi", "gauss-seidel"), ("monolithic", "cosimulation")))


@pytest.mark.slow
@pytest.mark.parametrize("alg, coup", SETTINGS)
def test_pair_gives_the_interpreters_bits_in_c(alg, coup):
    a = pair_q(alg, coup, "compiled", stop=0.1)
    b = pair_q(alg, coup, "interpreted", stop=0.1)
    assert np.array_equal(a.view(np.int64), b.view(np.int64))


@pytest.mark.slow
def test_pair_settings_converge_to_one_solution():
    """Each algorithm/coupling setting converges to one solution as the step shrinks: its
    distance from monolithic Gauss-Seidel at h = 0.25 ms falls by at least 40 % from
    h = 1 ms to 0.5 ms (co-simulation's held inputs: O(h); monolithic RK4: O(h^4))."""
    ref = pair_q("gauss-seidel", "monolithic", step=2.5e-4)[:6, ::4]
    assert np.ptp(ref[3]) > 1e-2  # the slave moves
    for alg, coup in SETTINGS:
        d1 = np.abs(pair_q(alg, coup, step=1e-3)[:6] - ref).max()
        d2 = np.abs(pair_q(alg, coup, step=5e-4)[:6, ::2] - ref).max()
        assert d2 <= 0.6 * d1, (alg, coup, d1, d2)
