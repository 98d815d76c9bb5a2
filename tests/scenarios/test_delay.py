"""scenarios/delay/: the position-force scheme over a delayed network, plain, with wave
variables, with a passivity controller and with a two-port controller, under the default
coupling (monolithic). Every scenario validates and runs; without delay the wiring is
architectures/dfr.yaml's run bit for bit; with delay the plain scheme generates energy (and at
100 ms oscillates in a bounded limit cycle), the wave-variable one does not; the passivity
controller keeps its own port passive and shrinks what the two-port generates (at 20 ms some
is left, at 100 ms none over the 12 s), but the network behind it still gives out energy; the
two-port controller keeps the teleoperator passive and tracks at 20 ms, and at 100 ms holds
the slave in free motion for seconds; the README's table is these runs' metrics."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.scenario.extends import load_raw
from cosim.scenario.yamlio import load_yaml_file
from tests.scenarios.conftest import leaves

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
DELAY = SCENARIOS / "delay"
NAMES = [
    "dfr_0ms", "dfr_20ms", "dfr_100ms", "wave_20ms", "wave_100ms", "pc_20ms", "pc_100ms",
    "tdpn_20ms", "tdpn_100ms",
]  # fmt: skip
H = 0.001  # s: solver.step of the base
ROUND_TRIP = {"0ms": 0.0, "20ms": 0.02, "100ms": 0.1}  # s


@pytest.fixture(scope="module")
def runs():
    """Every delay scenario and architectures/dfr.yaml, run once (a few seconds in all)."""
    out = {n: api.run(DELAY / f"{n}.yaml") for n in NAMES}
    out["dfr"] = api.run(SCENARIOS / "architectures" / "dfr.yaml")
    return out


def test_the_folder_holds_exactly_the_scenarios_tested():
    assert sorted(p.stem for p in DELAY.glob("*.yaml")) == sorted(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_every_delay_scenario_validates(name):
    dg = api.validate(api.load(DELAY / f"{name}.yaml"))
    assert {"forward", "backward", "energy"} <= set(dg.nodes)


@pytest.mark.parametrize("name", NAMES)
def test_every_delay_scenario_runs_to_the_end_with_its_metrics(runs, name):
    res = runs[name]
    assert res.status == "complete", res.run["error"]
    assert res.time[-1] == pytest.approx(12.0)
    assert {"rmse_position", "rmse_force", "energy_min", "position_peak"} <= set(res.metrics)
    assert all(np.isfinite(v) for v in res.metrics.values())
    # the model takes the channels; the sampled controllers are refused (estimate from runs)
    assert ("transparency_error" in res.run) == name.startswith(("pc_", "tdpn_"))


@pytest.mark.parametrize("name", NAMES)
def test_the_channels_carry_the_round_trip_in_whole_steps(name):
    """Half the round trip each way, and a ring of the packets in flight plus 8."""
    raw = load_raw(DELAY / f"{name}.yaml")
    trip = ROUND_TRIP[name.split("_")[1]]
    for ch in ("forward", "backward"):
        p = raw["blocks"][ch]["params"]
        assert p["delay"] == pytest.approx(trip / 2)
        if trip:
            assert p["buffer"] == round(p["delay"] / H) + 8
    assert raw["solver"]["step"] == H


@pytest.mark.parametrize(
    "name, base",
    [
        ("dfr_20ms", "dfr_0ms.yaml"),
        ("dfr_100ms", "dfr_0ms.yaml"),
        ("wave_100ms", "wave_20ms.yaml"),
        ("pc_100ms", "pc_20ms.yaml"),
        ("tdpn_100ms", "tdpn_20ms.yaml"),
    ],
)
def test_a_longer_delay_is_a_diff_of_the_delays_only(name, base):
    diff = load_yaml_file(DELAY / f"{name}.yaml")
    assert diff["extends"] == base
    assert set(leaves(diff)) == {
        ("description",),
        ("extends",),
        *(
            ("blocks", ch, "params", k)
            for ch in ("forward", "backward")
            for k in ("delay", "buffer")
        ),
    }


def test_the_wave_scenario_sends_only_waves():
    """The channels carry u and w, the master's force is wave_m's, and the slave's PD tracks
    v_d and its integral."""
    conns = load_raw(DELAY / "wave_20ms.yaml")["connections"]
    src = {}
    for c in conns:
        a, b = (s.strip() for s in c.split("->")) if isinstance(c, str) else (c["from"], c["to"])
        src[b] = a
    into = {b: a for b, a in src.items() if b.startswith(("forward.", "backward."))}
    assert into == {"forward.u[0]": "wave_m.u", "backward.u": "wave_s.w"}
    assert src["master_force.u1"] == "wave_m.f"
    assert src["wave_m.w"] == "backward.y" and src["wave_s.u"] == "forward.y"
    assert src["channels.u[0]"] == "x_d.y" and src["channels.u[1]"] == "wave_s.v_d"
    assert src["wave_s.f_s"] == "channels.y[1]"


def test_without_delay_the_wiring_is_architectures_dfr_bit_for_bit(runs):
    a, b = runs["dfr"], runs["dfr_0ms"]
    assert set(a.columns) <= set(b.columns)
    for c in a.columns:
        x, y = np.asarray(a[c], float), np.asarray(b[c], float)
        assert np.array_equal(x.view(np.int64), y.view(np.int64)), c
    for m in ("rmse_position", "rmse_force"):
        assert a.metrics[m] == b.metrics[m]
    assert b.metrics["energy_min"] >= 0.0  # and the teleoperator is passive over the run


@pytest.mark.parametrize("name", ["dfr_20ms", "dfr_100ms"])
def test_the_plain_scheme_with_delay_generates_energy(runs, name):
    assert runs[name].metrics["energy_min"] < -0.01  # J


def test_more_delay_generates_more_energy_and_a_bounded_limit_cycle(runs):
    m20, m100 = runs["dfr_20ms"].metrics, runs["dfr_100ms"].metrics
    assert m100["energy_min"] < 10 * m20["energy_min"] < 0.0
    res = runs["dfr_100ms"]
    late = res.time > 8.0
    swing = np.ptp(res.signal("slave.q")[late, 0])
    assert swing > 0.01  # m: the slave bounces off the wall, to the end
    assert swing > 20 * np.ptp(runs["dfr_0ms"].signal("slave.q")[late, 0])  # the chirp's alone
    assert m100["position_peak"] < 0.06  # m: held by the wall and the hand
    # while without delay and at 20 ms the slave stays within a few mm of the wall
    for n in ("dfr_0ms", "dfr_20ms"):
        assert runs[n].metrics["position_peak"] < 0.053


@pytest.mark.parametrize("name", ["wave_20ms", "wave_100ms"])
def test_wave_variables_keep_the_teleoperator_passive_and_bounded(runs, name):
    m = runs[name].metrics
    assert m["energy_min"] > -1e-6  # J
    assert m["position_peak"] < 0.053  # m: within 3 mm of the wall
    assert m["rmse_position"] < 0.01 and m["rmse_force"] < 1.0


def network_energy(res) -> np.ndarray:
    """The energy (J) into the network of the passivity controller, the channels and the
    slave's PD through its two ports, per sample: the master's, where the master feels
    -f_out, and the slave's, where the slave feels tau_s."""
    f_out, v_m = res.signal("pc.f_out")[:, 0], res.signal("master.qd")[:, 0]
    tau_s, v_s = res.signal("channels.y")[:, 1], res.signal("slave.qd")[:, 0]
    return np.cumsum((f_out * v_m - tau_s * v_s) * H)


@pytest.mark.parametrize("name, plain", [("pc_20ms", "dfr_20ms"), ("pc_100ms", "dfr_100ms")])
def test_the_passivity_controller_keeps_the_master_port_passive(runs, name, plain):
    """Its own port's energy never goes below 0, the slave stays bounded and the two-port's
    deficit shrinks; the network behind the port still gives out energy (README.md: the
    position channel puts energy into the slave that no one-port controller at the master
    sees)."""
    m, p = runs[name].metrics, runs[plain].metrics
    assert m["pc_energy_min"] > -1e-9  # J
    assert m["position_peak"] < 0.053
    assert m["energy_min"] > 5 * p["energy_min"]  # at least 5 times less generated
    late = runs[name].time > 8.0
    assert np.ptp(runs[name].signal("slave.q")[late, 0]) < 0.002  # no limit cycle
    assert network_energy(runs[name]).min() < -0.01  # J: 0.045 at 20 ms, 0.021 at 100 ms


def test_at_20ms_the_one_port_controller_leaves_a_deficit(runs):
    """A tenth of plain DFR's, and not the coupling's (README.md: about 0.008 J as the step
    shrinks, under either coupling)."""
    assert runs["pc_20ms"].metrics["energy_min"] < -0.005  # J: -0.0127 (dfr_20ms: -0.128)


def test_at_100ms_the_devices_cover_the_deficit_over_12s_only(runs):
    """No energy generated over the 12 s, with the two-port's energy falling towards 0; taken
    on to 30 s the run generates some (README.md)."""
    res = runs["pc_100ms"]
    E = res.signal("energy.E")[:, 0]
    assert res.metrics["energy_min"] > -1e-9
    assert E[-1] < 0.5 * E[np.searchsorted(res.time, 2.0)]  # J: 0.0015 at 12 s, 0.0060 at 2 s
    longer = api.run(DELAY / "pc_100ms.yaml", overrides=["solver.stop=30"])
    assert longer.status == "complete", longer.run["error"]
    assert longer.metrics["energy_min"] < -1e-3  # J: -0.0043, below 0 from 16 s


def readme_table() -> dict[str, dict[str, float | None]]:
    text = (DELAY / "README.md").read_text(encoding="utf-8")
    head = re.search(r"^\| scenario \|.*$", text, re.M)
    assert head, "the README's table"
    cols = [c.strip().split(" (")[0] for c in head.group(0).strip("|").split("|")]
    rows = {}
    for line in re.findall(r"^\| `\w+` \|.*$", text, re.M):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        row = dict(zip(cols, cells))
        name = row.pop("scenario").strip("`")
        row.pop("round trip")
        rows[name] = {k: (float(v) if v not in ("", "-") else None) for k, v in row.items()}
    return rows


def test_the_readme_table_is_these_runs(runs):
    table = readme_table()
    assert list(table) == NAMES
    for name, row in table.items():
        for metric, value in row.items():
            got = runs[name].metrics.get(metric)
            if value is None:
                assert got is None, (name, metric)
            else:  # three significant digits (two for a rounding-sized energy)
                assert got == pytest.approx(value, rel=5e-3, abs=1e-12), (name, metric)


@pytest.mark.parametrize("name, plain", [("tdpn_20ms", "dfr_20ms"), ("tdpn_100ms", "dfr_100ms")])
def test_the_two_port_controller_keeps_the_teleoperator_passive(runs, name, plain):
    """Ryu, Artigas and Preusche's network: no energy generated at any delay, bounded, the
    slave in contact at the end, and both ports' dampers acting."""
    m, p = runs[name].metrics, runs[plain].metrics
    assert p["energy_min"] < -0.01 and m["energy_min"] > -1e-9
    assert m["position_peak"] < 0.053
    assert m["rmse_force"] < p["rmse_force"]
    assert m["alpha_peak_m"] > 0 and m["alpha_peak_s"] > 0  # both ports' dampers acted
    res = runs[name]
    late = res.time > 8.0
    xs, xm = res.signal("slave.q")[late, 0], res.signal("master.q")[late, 0]
    assert np.all(xs > 0.05)  # m: against the wall from 8 s on
    assert np.sqrt(np.mean((xm - xs) ** 2)) < 0.005  # m: and tracking there (4.4, 4.6 mm)


def test_at_20ms_the_two_port_controller_tracks(runs):
    """Position tracking near DFR's without delay, force tracking better than the one-port
    controller's, the slave at the wall within 1.1 s."""
    res, m = runs["tdpn_20ms"], runs["tdpn_20ms"].metrics
    assert m["rmse_position"] < 1.2 * runs["dfr_0ms"].metrics["rmse_position"]  # 4.2, 3.8 mm
    assert m["rmse_force"] < runs["pc_20ms"].metrics["rmse_force"]  # 0.75 against 0.89 N
    assert res.time[np.argmax(res.signal("slave.q")[:, 0] > 0.05)] < 1.1  # s: 1.07


def test_at_100ms_the_two_port_controller_holds_the_slave_in_free_motion(runs):
    """README.md: from 2 to 6 s the slave's damper has spent the energy the master's port
    took in and cancels the PD's force; the slave stands still 1.3 to 1.4 cm short of the
    wall, the master feels no force and sits at the hand's target, and the slave first touches
    the wall at 7 s."""
    res, m = runs["tdpn_100ms"], runs["tdpn_100ms"].metrics
    t = res.time
    xs, xm = res.signal("slave.q")[:, 0], res.signal("master.q")[:, 0]
    held = (t >= 2.0) & (t <= 6.0)
    assert np.all((xs[held] > 0.035) & (xs[held] < 0.04))  # m: 3.60 to 3.72 cm
    assert np.ptp(xs[held]) < 0.002  # m: standing still
    assert np.all(xm[held] > 0.055)  # m: the master at the hand's target (6 cm)
    assert np.abs(res.signal("backward.y")[held, 0]).mean() < 0.01  # N: nothing reflected
    assert 6.5 < t[np.argmax(xs > 0.05)] < 7.5  # s: first contact at 7.0
    assert m["rmse_position"] > 3 * runs["tdpn_20ms"].metrics["rmse_position"]  # 18, 4.2 mm
