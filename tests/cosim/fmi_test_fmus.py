"""The hand-written test FMUs of data/fmi_types (FMI 2 and FMI 3, co-simulation), compiled
with gcc and fmpy's FMI headers and zipped with their model descriptions."""

from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

DATA = Path(__file__).parent / "data" / "fmi_types"


def build_test_fmu(
    folder: Path, name: str, source: str | None = None, defines: tuple[str, ...] = ()
) -> Path:
    """``folder/name.fmu`` from data/fmi_types/``name``.c (or ``source``.c, compiled with
    ``-D`` of each of ``defines``) and ``name``.xml (FMI version from the name's last digit:
    ``derivs2`` is FMI 2, ``arrays3`` FMI 3)."""
    import fmpy

    plat = fmpy.platform if name.endswith("2") else fmpy.platform_tuple
    inc = Path(fmpy.__file__).parent / "c-code"
    so = folder / f"{name}.so"
    c = DATA / f"{source or name}.c"
    cmd = [
        "gcc",
        "-shared",
        "-fPIC",
        "-O2",
        f"-I{inc}",
        *(f"-D{d}" for d in defines),
        str(c),
        "-lm",
    ]
    subprocess.run([*cmd, "-o", str(so)], check=True)
    fmu = folder / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", (DATA / f"{name}.xml").read_text())
        z.write(so, f"binaries/{plat}/{name}.so")
    return fmu
