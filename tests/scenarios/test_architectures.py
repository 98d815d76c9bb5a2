"""scenarios/architectures/: every variant validates and runs, and differs from the base only
in what makes it that architecture (the channel matrix)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.scenario.yamlio import load_yaml_file
from tests.scenarios.conftest import leaves

ARCH = Path(__file__).resolve().parents[2] / "scenarios" / "architectures"
VARIANTS = ["peb", "dfr", "lawrence_4ch"]


@pytest.mark.parametrize("name", VARIANTS)
def test_a_variant_differs_from_the_base_only_in_its_channels(name):
    diff = load_yaml_file(ARCH / f"{name}.yaml")
    assert diff["extends"] == "base.yaml"
    assert set(leaves(diff)) == {
        ("description",),
        ("extends",),
        ("blocks", "channels", "params", "K"),
    }
    K = np.array(diff["blocks"]["channels"]["params"]["K"], float)
    assert K.shape == (2, 8)


@pytest.mark.parametrize("name", ["base", *VARIANTS, "base_2dof", "peb_2dof", "adaptive_4ch"])
def test_every_architecture_validates_and_runs(name, tmp_path):
    res = api.run(ARCH / f"{name}.yaml", out_dir=tmp_path, plots=False)
    assert res.status == "complete", res.run["error"]
    assert res.time[-1] == pytest.approx(12.0)
    if name in ("base_2dof", "peb_2dof", "adaptive_4ch"):  # see the 2-DOF tests below
        assert {"rmse_q1", "rmse_q2", "rmse_tau1", "rmse_tau2"} <= set(res.metrics)
        return
    if name == "base":  # no teleoperation: the slave stays, Z_e is undefined
        assert "not move" in res.run["transparency_error"]
        return
    # the hand takes the slave to the wall (5 cm) and it stays in contact: both phases exist
    assert res["wall.in_contact[0]"][0] == 0.0 and res["wall.in_contact[0]"][-1] == 1.0
    if name != "base":
        assert res.metrics["rmse_position"] < 0.01  # the slave follows the master
        assert "transparency_log10_rms" in res.metrics


def test_the_architectures_rank_as_the_theory_says():
    m = {n: api.run(ARCH / f"{n}.yaml").metrics for n in VARIANTS}
    assert m["lawrence_4ch"]["transparency_log10_rms"] < 1e-6
    assert m["lawrence_4ch"]["rmse_force"] < 1e-6  # the hand feels the wall's force exactly
    for other in ("peb", "dfr"):
        assert m[other]["transparency_log10_rms"] > 0.5
        assert m[other]["rmse_force"] > 100 * m["lawrence_4ch"]["rmse_force"]


def test_the_2dof_variants_are_diffs_of_their_base():
    peb = load_yaml_file(ARCH / "peb_2dof.yaml")
    assert peb["extends"] == "base_2dof.yaml"
    assert set(leaves(peb)) == {
        ("description",),
        ("extends",),
        ("blocks", "channels", "params", "K"),
    }
    assert np.array(peb["blocks"]["channels"]["params"]["K"], float).shape == (4, 16)
    ada = load_yaml_file(ARCH / "adaptive_4ch.yaml")
    base = load_yaml_file(ARCH / "base_2dof.yaml")
    assert ada["blocks"]["channels"] is None  # the channel matrix gives way to
    added = set(ada["blocks"]) - {"channels"}  # the paper's controllers, nothing of the base
    assert added == {
        "master_ctrl", "C2", "C6", "master_torque", "slave_ctrl", "C3", "C5", "slave_torque"
    }  # fmt: skip
    assert not added & set(base["blocks"])
    for c in ada["connections"]:
        dst = c["to"] if isinstance(c, dict) else c.split("->")[1].strip()
        assert dst.split(".")[0] in added | {"channels", "master", "slave", "deadzone"}, c


def test_the_papers_scheme_compensates_the_dead_zone_where_peb_cannot():
    """On the 2-DOF base the slave's actuator loses 15 N m: PEB's slave stays behind the
    dead band and the hand feels it; the adaptive scheme transmits the force (Section 5)."""
    peb = api.run(ARCH / "peb_2dof.yaml")
    ada = api.run(ARCH / "adaptive_4ch.yaml")
    assert peb.status == ada.status == "complete"
    for j in ("1", "2"):
        assert ada.metrics[f"rmse_tau{j}"] < 0.05 * peb.metrics[f"rmse_tau{j}"]
    assert "not move" in peb.run["transparency_error"]  # the dead-zone cuts the slave off
    assert ada.metrics["transparency_log10_rms[0]"] < 0.5
