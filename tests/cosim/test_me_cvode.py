"""``integrator: cvode`` for Model Exchange FMUs (cosim/fmi/me_cvode.py): the stiff Robertson
problem (data/me_cvode/robertson.h, FMI 2 and FMI 3) at a 0.1 s communication step against
fmpy.simulate_fmu's CVode at rtol 1e-10 and its invariant y1 + y2 + y3 = 1, where RK4 at a
2 ms step diverges; state events as CVode roots on the bouncing ball against its analytic
solution; every engine and both couplings give one result bit for bit."""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.errors import CosimError

from .fmi_test_fmus import build_fmu as build_ball
from .me_cvode_fmus import build
from .test_me_events import DATA, PURE, analytic

ENGINES = ("interpreted", "python", "compiled")
COUPLINGS = ("monolithic", "cosimulation")
pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    """robertson2.fmu, robertson3.fmu, ball.fmu (FMI 2), ball3.fmu (FMI 3)."""
    d = tmp_path_factory.mktemp("me_cvode")
    build(d, "robertson", 2)
    build(d, "robertson", 3)
    build_ball(d, DATA / "model_exchange", "ball", 2)
    build_ball(d, DATA / "model_exchange", "ball3", 3)
    return d


def run(base: Path, block: str, engine: str, coupling: str, step: float, stop: float):
    text = textwrap.dedent(block) + (
        f"connections: []\nsolver: {{step: {step!r}, stop: {stop!r}, engine: {engine}, "
        f"coupling: {coupling}}}\n"
    )
    return api.run(api.loads(text, filename="t.yaml", base_dir=str(base)))


def robertson(base: Path, fmi: int, engine: str, coupling: str, extra: str = "", step=0.1):
    block = f"""
        blocks:
          r: {{type: fmu_model_exchange, params: {{path: robertson{fmi}.fmu{extra}}}}}
        """
    return run(base, block, engine, coupling, step, 40.0)


@pytest.fixture(scope="module")
def referee(fmus) -> dict:
    """fmpy's CVode at rtol 1e-10 (absolute 1e-10), sampled every 0.1 s to 40 s."""
    import fmpy

    out = {}
    for fmi in (2, 3):
        out[fmi] = fmpy.simulate_fmu(
            str(fmus / f"robertson{fmi}.fmu"),
            stop_time=40.0,
            relative_tolerance=1e-10,
            output_interval=0.1,
            output=["y1", "y2", "y3", "marks"],
        )
    return out


def rel_error(res, ref) -> float:
    """The largest relative deviation from the referee of y1, y2, y3 at t > 0."""
    worst = 0.0
    for k in ("y1", "y2", "y3"):
        got = res[f"r.{k}[0]"][1:]
        want = np.interp(res.time[1:], ref["time"], ref[k])
        worst = max(worst, float(np.max(np.abs(got - want) / np.abs(want))))
    return worst


@pytest.mark.parametrize("coupling", COUPLINGS)
@pytest.mark.parametrize("fmi", [2, 3])
def test_robertson_at_a_tenth_of_a_second_matches_cvode(fmus, referee, fmi, coupling):
    """CVode at 0.1 s: within 1e-5 of the referee (relative, every state, 400 points),
    y1 + y2 + y3 = 1 to 1e-9, y(40) the published one (Hairer-Wanner: y1 = 0.7158271)."""
    res = robertson(fmus, fmi, "interpreted", coupling, ", integrator: cvode")
    assert res.status == "complete", res.run.get("error")
    assert len(res.time) == 401
    err = rel_error(res, referee[fmi])
    assert err < 1e-5, err
    total = res["r.y1[0]"] + res["r.y2[0]"] + res["r.y3[0]"]
    assert np.max(np.abs(total - 1.0)) < 1e-9
    assert abs(res["r.y1[0]"][-1] - 0.7158271) < 1e-6
    # y1 passes 0.9 (the indicator's root) once: CVode's root, the event iteration counts it
    assert res["r.marks[0]"][-1] == 1.0 == referee[fmi]["marks"][-1]
    cross = res.time[np.argmax(res["r.marks[0]"] > 0)]
    want = referee[fmi]["time"][np.argmax(referee[fmi]["marks"] > 0)]
    assert abs(cross - want) < 0.1 + 1e-9


@pytest.mark.parametrize("coupling", COUPLINGS)
@pytest.mark.parametrize("fmi", [2, 3])
def test_robertson_engines_bit_identical(fmus, fmi, coupling):
    """The C engine steps a cvode block through Python (me_code's callback): one result."""
    runs = [robertson(fmus, fmi, e, coupling, ", integrator: cvode") for e in ENGINES]
    assert runs[2].run["engine"] == "c", runs[2].run.get("engine_note")
    for r in runs:
        assert r.status == "complete", r.run.get("error")
        for k in ("y1", "y2", "y3", "marks"):
            np.testing.assert_array_equal(r[f"r.{k}[0]"], runs[0][f"r.{k}[0]"])


def test_robertson_diverges_under_rk4_at_2_ms(fmus):
    """The reason for cvode: RK4 (h |lambda| ~ 2e-3 * 3e4 far past its stability bound 2.8)
    blows up at a 2 ms step, the run stops on a non-finite value."""
    res = robertson(fmus, 3, "interpreted", "monolithic", step=0.002)
    assert res.status == "failed"
    assert "non-finite value" in res.run["error"]


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("fmu", ["ball.fmu", "ball3.fmu"])
def test_bouncing_ball_events_are_cvode_roots(fmus, fmu, engine):
    """The ball's floor contacts as CVode roots at a 0.1 s step (several per step): h(t) is
    the analytic one to 1e-6 m over 2.5 s, every bounce counted."""
    block = f"""
        blocks:
          ball: {{type: fmu_model_exchange, params: {{path: {fmu}, integrator: cvode,
                  rtol: 1e-10, atol: 1e-12, parameters: {{{PURE}}}}}}}
        """
    res = run(fmus, block, engine, "cosimulation", 0.1, 2.5)
    assert res.status == "complete", res.run.get("error")
    want, bounces = analytic(res.time)
    assert np.max(np.abs(res["ball.h[0]"] - want)) < 1e-6
    assert res["ball.bounces[0]"][-1] == len(bounces)


@pytest.mark.parametrize(
    "extra, pattern",
    [
        (", integrator: cvode, rtol: 0", r"parameter 'rtol': expected a number > 0"),
        (", integrator: cvode, atol: -1e-9", r"parameter 'atol': expected a number > 0"),
        (", integrator: cvode, rtol: 2.0", r"parameter 'rtol': expected a relative tolerance < 1"),
        (", integrator: bdf", r"integrator"),
    ],
)
def test_bad_integrator_settings_are_refused(fmus, extra, pattern):
    with pytest.raises(CosimError, match=pattern):
        robertson(fmus, 2, "interpreted", "cosimulation", extra)
