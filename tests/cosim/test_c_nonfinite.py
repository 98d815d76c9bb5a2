"""A non-finite value in the C engine is named as the interpreter names it, also where the C
code stops before it has recorded a row (its first point) and with a row sink (``--out``):
the sink gets whole batches of rows, never an empty one."""

from __future__ import annotations

import json

import pytest

from cosim import api
from cosim.engine.master import Master
from tests.cosim.conftest import scenario

#: (blocks and connections, step, stop, record_every): each fails with a non-finite value
CASES = {
    # an expression's output overflows in the output pass at t=0 (the C code's first point)
    "output inf at the start": (
        "s: {type: expression, params: {expr: '(1e200 + t)*1e200'}}\n"
        "  p: {type: integrator}\nconnections: [s.y -> p.u]",
        0.001,
        0.1,
        1,
    ),
    # inf*0: a NaN at t=0
    "output nan at the start": (
        "s: {type: expression, params: {expr: '(1e200 + t)*1e200*0.0'}}\n"
        "  p: {type: integrator}\nconnections: [s.y -> p.u]",
        0.001,
        0.1,
        1,
    ),
    # a block downstream of a finite source overflows at t=0
    "downstream output at the start": (
        "c: {type: constant, params: {value: 1.0e300}}\n"
        "  g: {type: gain, params: {k: 1.0e10}}\n  p: {type: integrator}\n"
        "connections: [c.y -> g.u, g.y -> p.u]",
        0.001,
        0.1,
        1,
    ),
    # the output overflows at k = 1023, the first step of the C code's second chunk (it
    # returns when its 512 rows are full: k = 0, 2, ..., 1022), which records no row
    "output in a chunk without rows": (
        "s: {type: expression, params: {expr: '1e300*(1 + 1e10*(abs(t - 1.0225) + t - 1.0225))'}}\n"
        "  g: {type: gain, params: {k: 2.0}}\n  p: {type: integrator}\n"
        "connections: [s.y -> g.u, g.y -> p.u]",
        0.001,
        2.0,
        2,
    ),
}


def _text(case: str, engine: str) -> str:
    body, step, stop, every = CASES[case]
    return (
        f"blocks:\n  {body}\nsolver: {{step: {step}, stop: {stop}, engine: {engine}, "
        f"record_every: {every}}}\nrecord: all\n"
    )


def _run_with_sink(case: str, engine: str) -> tuple[dict, list[list[float]]]:
    """The run's summary and the batches of rows its sink received."""
    batches: list[list[float]] = []
    master = Master(api.validate(scenario(_text(case, engine))))
    rr, _ = api.simulate(master.dg, on_rows=lambda f: batches.append(list(f)), master=master)
    return {"status": rr.status, "error": rr.error, "engine": master.engine_used}, batches


@pytest.fixture(autouse=True)
def _private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TELEOP_COSIM_CACHE", str(tmp_path / "cache"))


@pytest.mark.parametrize("case", list(CASES))
def test_the_sink_gets_the_interpreters_rows_and_error(case):
    ref, ref_batches = _run_with_sink(case, "interpreted")
    got, batches = _run_with_sink(case, "compiled")
    assert got["engine"] == "c", "the case must run in C to test it"
    assert ref["status"] == got["status"] == "failed"
    assert "non-finite value" in ref["error"]
    assert got["error"] == ref["error"]
    assert [b for b in batches if not b] == [], "the sink was handed an empty batch"
    assert [v for b in batches for v in b] == [v for b in ref_batches for v in b]


@pytest.mark.parametrize("case", list(CASES))
def test_a_run_folder_names_the_block_in_every_engine(case, tmp_path):
    seen = {}
    for engine in ("compiled", "python", "interpreted"):
        out = tmp_path / engine
        res = api.run(scenario(_text(case, engine)), out_dir=out, plots=False)
        info = json.loads((out / "run.json").read_text())
        seen[engine] = (
            info["status"],
            info["error"],
            info["steps"],
            info["t_end"],
            info["rows"],
            (out / "signals.csv").read_text(),
        )
        assert res.status == "failed"
        assert "'<unknown>'" not in info["error"], info["error"]
    assert json.loads((tmp_path / "compiled" / "run.json").read_text())["engine"] == "c"
    assert seen["compiled"] == seen["interpreted"]
    assert seen["python"] == seen["interpreted"]
