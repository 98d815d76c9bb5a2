"""FMUs whose model description declares no output dependencies (issue 20, case 5).

Such an FMU is taken as "every output depends on every input", which can make an algebraic
loop that is not there. Checked here, with the lag FMUs of data/no_deps (FMI 2 and 3:
outputs x and y = x + d u, no dependencies declared) under every engine:

- the run is the run with the dependencies declared, bit for bit, or it is refused naming
  ``feedthrough:``: a loop through assumed dependencies is probed at the first communication
  point, refused with what the probe found where it refutes one, iterated where it confirms
  them; ``probe_feedthrough: true`` takes the probe as the declaration;
- why a false loop changed the run: under Gauss-Seidel a block in a loop passes on after its
  step only its outputs that depend on its state alone, so the FMU's x reached the filter
  stepping after it one step late (not the loop solver: a false loop declared on purpose is
  iterated to the exact values under Jacobi, and under Gauss-Seidel where nothing steps
  after the FMU);
- the loop error (``solver.loops.mode: error``) names ``feedthrough:`` for such an FMU;
- ``cosim validate`` reports the assumption and what the probe shows.
fmpy is the referee for the FMUs themselves (its validation, its simulate_fmu).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.errors import AlgebraicLoopError
from tests.cosim import fmi_test_fmus

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")

DATA = Path(__file__).parent / "data" / "no_deps"
ENGINES = ("compiled", "python", "interpreted")

# plant.x -> k -> plant.u is a loop only if x depends on u; the filter f steps after the plant
# in the Gauss-Seidel sweep and so sees x(t + h) where the plant passes it on
SCENARIO = """\
blocks:
  plant:
    type: fmu
    params: {{path: {fmu}, parameters: {{x_start: 1.0, d: {d}}}{extra}}}
  k: {{type: gain, params: {{k: -2.0}}}}
  f: {{type: first_order, params: {{T: 0.05}}}}
connections:
  - plant.x -> k.u
  - k.y -> plant.u
  - plant.x -> f.u
record: [plant.x, plant.y, f.y, k.y]
solver:
  step: 0.01
  stop: 1.0
  engine: {engine}
  algorithm: {algorithm}
  loops: {{mode: {mode}}}
"""


@pytest.fixture(scope="module")
def fmus(tmp_path_factory, monkeypatch_module) -> dict[int, Path]:
    """lag2.fmu and lag3.fmu built from data/no_deps."""
    monkeypatch_module.setattr(fmi_test_fmus, "DATA", DATA)
    d = tmp_path_factory.mktemp("no_deps")
    return {v: fmi_test_fmus.build_test_fmu(d, f"lag{v}") for v in (2, 3)}


@pytest.fixture(scope="module")
def monkeypatch_module():
    mp = pytest.MonkeyPatch()
    yield mp
    mp.undo()


def scenario(fmu: Path, extra: str = "", d: float = 0.0, engine: str = "compiled",
             algorithm: str = "gauss-seidel", mode: str = "iterate", plant: str = "plant",
             x_start: float = 1.0, gain: float = -2.0):  # fmt: skip
    text = SCENARIO.format(fmu=fmu.name, d=d, extra=extra, engine=engine, algorithm=algorithm,
                           mode=mode).replace("plant", plant)  # fmt: skip
    text = text.replace("x_start: 1.0", f"x_start: {x_start}").replace("k: -2.0", f"k: {gain}")
    return api.loads(text, base_dir=str(fmu.parent), filename="t.yaml")


DECLARED = ", feedthrough: {x: [], y: [u]}"  # what the FMU does (y: [u] while d may be nonzero)


def _same(a, b) -> None:
    assert a.status == b.status == "complete", (a.run.get("error"), b.run.get("error"))
    for sig in ("plant.x", "plant.y", "f.y", "k.y"):
        assert np.array_equal(a.signal(sig), b.signal(sig)), sig


def test_the_fmus_pass_fmpys_validation_and_run_under_it(fmus):
    from fmpy import simulate_fmu
    from fmpy.validation import validate_fmu

    for fmu in fmus.values():
        assert validate_fmu(str(fmu)) == []
        r = simulate_fmu(str(fmu), stop_time=1.0, output_interval=0.1,
                         start_values={"x_start": 0.5, "d": 1.0})  # fmt: skip
        assert r["x"][-1] == r["y"][-1] == 0.5  # u = 0: x holds, y = x + d u


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("engine", ENGINES)
def test_a_false_loop_is_refused_naming_feedthrough_with_what_the_probe_found(fmus, version,
                                                                            engine):  # fmt: skip
    with pytest.raises(AlgebraicLoopError) as ei:
        api.run(scenario(fmus[version], engine=engine))
    (p,) = ei.value.problems
    assert (p.where.file, p.where.line) == ("t.yaml", 3)
    msg = p.message
    assert msg.startswith(f"block 'plant' (FMU lag{version}.fmu) declares no output dependencies")
    assert "shows: x does not change with u; y does not change with u" in msg
    assert "give feedthrough: {x: [], y: []}" in msg and "probe_feedthrough: true" in msg


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("engine", ENGINES)
def test_with_the_probe_taken_it_runs_as_with_the_dependencies_declared(fmus, version, engine):
    probed = api.run(scenario(fmus[version], ", probe_feedthrough: true", engine=engine))
    declared = api.run(scenario(fmus[version], DECLARED, engine=engine))
    _same(probed, declared)
    assert not probed.run.get("algebraic_loops")
    assert np.ptp(probed["f.y[0]"]) > 0.1


@pytest.mark.parametrize("version", [2, 3])
def test_a_probe_that_finds_the_dependency_keeps_the_loop(fmus, version):
    """With d = 1, y = x + u depends on u: a loop through y is real. The probe confirms
    y's assumed dependency but refutes x's (x is outside the loop, yet the sweep would hold
    it from the filter: a block in a loop passes on only its state outputs), so the scenario
    is refused naming feedthrough: {x: [], y: [u]}; given that, or probe_feedthrough: true,
    the real loop is iterated."""
    text = SCENARIO.replace("plant.x -> k.u", "plant.y -> k.u")
    sc = api.loads(text.format(fmu=fmus[version].name, d=1.0, extra="", engine="interpreted",
                               algorithm="gauss-seidel", mode="iterate"),
                   base_dir=str(fmus[version].parent), filename="t.yaml")  # fmt: skip
    with pytest.raises(AlgebraicLoopError, match=r"so y is taken as depending on every input, "
                       r"which makes an algebraic loop through blocks k, plant\. Probing at "
                       r"the first communication point \(t=0 s\) shows: x does not change "
                       r"with u\. .* give feedthrough: \{x: \[\], y: \[u\]\}"):  # fmt: skip
        api.validate(sc)
    sc = api.loads(text.format(fmu=fmus[version].name, d=1.0, extra=", feedthrough: {x: []}",
                               engine="interpreted", algorithm="gauss-seidel", mode="iterate"),
                   base_dir=str(fmus[version].parent), filename="t.yaml")  # fmt: skip
    dg = api.validate(sc)
    assert [sorted(b for b, _ in lp) for lp in dg.loops] == [["k", "plant"]]
    sc = api.loads(text.format(fmu=fmus[version].name, d=1.0, extra=", probe_feedthrough: true",
                               engine="interpreted", algorithm="gauss-seidel", mode="iterate"),
                   base_dir=str(fmus[version].parent), filename="t.yaml")  # fmt: skip
    dg = api.validate(sc)
    outs = {p.name: p.feedthrough for p in dg.nodes["plant"].block.outputs}
    assert outs == {"x": (), "y": ("u",)}
    assert dg.loops and any("probe_feedthrough: took feedthrough: {x: [], y: [u]}" in n
                            for n in dg.notes)  # fmt: skip


def test_the_run_a_false_loop_gave_before(fmus):
    """The cause: the loop iterated through x made the Gauss-Seidel sweep hold x from the
    filter stepping after the plant. Declaring the false loop on purpose (feedthrough: {x:
    [u]}, no assumption, so it runs) shows it: the filter differs, the plant does not."""
    false = api.run(scenario(fmus[2], ", feedthrough: {x: [u], y: [u]}", engine="interpreted"))
    declared = api.run(scenario(fmus[2], DECLARED, engine="interpreted"))
    assert false.run["algebraic_loops"]
    assert not np.array_equal(false.signal("f.y"), declared.signal("f.y"))
    # from the first step on: f integrated x(t_k) where it gets x(t_k + h) with x declared
    assert np.array_equal(false.signal("f.y")[:1], declared.signal("f.y")[:1])
    assert false["f.y[0]"][1] != declared["f.y[0]"][1]
    assert np.array_equal(false.signal("plant.x"), declared.signal("plant.x"))


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("engine", ENGINES)
def test_a_false_loop_is_iterated_to_the_exact_values(fmus, version, engine):
    """The loop solver itself changes nothing: with x declared as depending on u (no
    assumption) under Jacobi, and the loop torn at the FMU's own output x, the run is the
    declared run bit for bit (the Newton step lands on G(z) itself, not z + (G(z) - z)
    rounded: before, up to 1.5e-11 apart in k.y)."""
    tear = ", feedthrough: {x: [u], y: [u]}"
    # a.x sorts first: torn; x = 0.3 exp(1.7 t), numbers whose Newton step rounds off G(z)
    kw = {"engine": engine, "algorithm": "jacobi", "plant": "a", "x_start": 0.3, "gain": 1.7}
    false = api.run(scenario(fmus[version], tear, **kw))
    declared = api.run(scenario(fmus[version], DECLARED, **kw))
    (lp,) = false.run["algebraic_loops"]
    assert lp["loop"] == ["k", "a"]  # k evaluated from z, then a gives G(z)
    assert lp["evaluations"] <= 2 * 101 + 2  # G(z0), then G(G(z0)) = G(z0): converged
    assert false.status == declared.status == "complete"
    for sig in ("a.x", "a.y", "f.y", "k.y"):
        assert np.array_equal(false.signal(sig), declared.signal(sig)), sig


@pytest.mark.parametrize("version", [2, 3])
def test_the_loop_error_names_the_feedthrough_override(fmus, version):
    with pytest.raises(AlgebraicLoopError) as ei:
        api.validate(scenario(fmus[version], mode="error"))
    (p,) = ei.value.problems
    assert "algebraic loop: " in p.message
    assert (
        f"block 'plant' (FMU lag{version}.fmu) declares no dependencies for x, so it is taken "
        "as depending on every input; if that is not so, give them beside its ports: "
        "feedthrough: {x: []}" in p.message
    )
    # a loop through a native block only: no such hint
    with pytest.raises(AlgebraicLoopError) as ei:
        api.validate(scenario(fmus[version], ", feedthrough: {x: [u]}", mode="error"))
    assert "feedthrough: {" not in ei.value.problems[0].message


def test_validate_reports_the_assumption_and_the_probe(fmus, tmp_path, capsys):
    from cosim.cli import main

    text = SCENARIO.format(fmu=fmus[3], d=1.0, extra="", engine="compiled",
                           algorithm="gauss-seidel", mode="iterate")  # fmt: skip
    text = text.replace("  - k.y -> plant.u\n", "")  # no loop: the assumption is kept
    path = tmp_path / "s.yaml"
    path.write_text(text)
    assert main(["validate", str(path)]) == 0
    out = capsys.readouterr().out
    assert (
        "block 'plant' (FMU lag3.fmu) declares no output dependencies for x, y: each is taken "
        "as depending on every input" in out
    )
    assert "probing at t=0 s shows: x does not change with u; feedthrough: {x: [], y: [u]}" in out


def test_an_fmu_that_cannot_be_probed_is_refused_naming_feedthrough(tmp_path, monkeypatch):
    """lag2 built to fail its initialization: the probe's reason, and feedthrough: as the
    fix; with the override the scenario validates (no instance is made at validation)."""
    monkeypatch.setattr(fmi_test_fmus, "DATA", DATA)
    fmu = fmi_test_fmus.build_test_fmu(tmp_path, "lag2", defines=("FAIL_INIT",))
    with pytest.raises(AlgebraicLoopError) as ei:
        api.validate(scenario(fmu))
    msg = ei.value.problems[0].message
    assert "The FMU could not be probed at t=0 s (FMU block 'plant': initialization" in msg
    assert msg.endswith("give feedthrough: {x: []} beside its ports, with the inputs each "
                        "output depends on ([] for none)")  # fmt: skip
    assert not api.validate(scenario(fmu, DECLARED)).loops
