"""The FMI-LS-DAE check of fmu_model_exchange (cosim/fmi/model_exchange.py ``_dae_mode``): an
FMI 3 Model Exchange FMU with the layered standard's manifest
(extra/org.fmi-standard.fmi-ls-dae/fmi-ls-manifest.xml, ``<fmiDAEManifest>`` naming its
Boolean structural parameter by ``<EnableDAEParameter valueReference=...>``) is refused in
DAE mode with what to do, and runs as the ODE it is in ODE mode (the Robertson problem of
data/me_cvode, its parameter ``dae``)."""

from __future__ import annotations

import shutil
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.errors import CosimError

from .me_cvode_fmus import build

MANIFEST = "extra/org.fmi-standard.fmi-ls-dae/fmi-ls-manifest.xml"
pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


@pytest.fixture(scope="module")
def fmu(tmp_path_factory) -> Path:
    return build(tmp_path_factory.mktemp("me_dae"), "robertson", 3, manifest=True)


def run(fmu: Path, parameters: str = "", integrator: str = "cvode"):
    text = textwrap.dedent(
        f"""
        blocks:
          r: {{type: fmu_model_exchange,
               params: {{path: {fmu.name}, integrator: {integrator}{parameters}}}}}
        connections: []
        solver: {{step: 0.1, stop: 4.0}}
        """
    )
    return api.run(api.loads(text, filename="t.yaml", base_dir=str(fmu.parent)))


def test_dae_mode_on_is_refused_with_what_to_do(fmu):
    with pytest.raises(
        CosimError,
        match=r"FMI-LS-DAE .*DAE mode is on \(structural parameter "
        r"'dae' = True\).*run it in ODE mode \('dae: false' in parameters:\)",
    ):
        run(fmu, ", parameters: {dae: true}", "rk4")


@pytest.mark.parametrize("parameters", ["", ", parameters: {dae: false}"])
def test_ode_mode_runs_as_the_ode(fmu, parameters):
    """Its start (false) or dae: false: the Robertson ODE, y1 + y2 + y3 = 1."""
    res = run(fmu, parameters)
    assert res.status == "complete", res.run.get("error")
    total = res["r.y1[0]"] + res["r.y2[0]"] + res["r.y3[0]"]
    assert np.max(np.abs(total - 1.0)) < 1e-9
    assert 0.9 < res["r.y1[0]"][-1] < 0.91  # y1(4) = 0.9055


@pytest.mark.parametrize(
    "manifest, pattern",
    [
        ("<fmiDAEManifest/>", r"manifest names no <EnableDAEParameter"),
        ('<fmiDAEManifest><EnableDAEParameter valueReference="7"/></fmiDAEManifest>',
         r"EnableDAEParameter \(value reference 7\) is no structural parameter"),
        ("<fmiDAEManifest", r"manifest is no XML"),
    ],
)  # fmt: skip
def test_a_manifest_that_names_no_dae_parameter_is_refused(fmu, tmp_path, manifest, pattern):
    bad = tmp_path / fmu.name
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.namelist():
            data = manifest.encode() if item == MANIFEST else src.read(item)
            dst.writestr(item, data)
    with pytest.raises(CosimError, match=pattern):
        run(bad, integrator="rk4")
