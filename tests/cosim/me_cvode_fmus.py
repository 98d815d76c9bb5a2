"""The test FMUs of data/me_cvode: ``build(folder, "robertson", 3)`` compiles shell3.c
around robertson.h into ``folder/robertson3.fmu`` with robertson3.xml (and, ``manifest``,
its FMI-LS-DAE manifest under extra/)."""

from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

HERE = Path(__file__).parent / "data" / "me_cvode"


def build(folder: Path, model: str, fmi: int, manifest: bool = False) -> Path:
    """``folder/<model><fmi>.fmu`` (gcc, fmpy's FMI headers)."""
    import fmpy

    ident = f"{model}{fmi}"
    so = folder / f"{ident}{'_dae' if manifest else ''}.so"
    inc = Path(fmpy.__file__).parent / "c-code"
    cmd = ["gcc", "-shared", "-fPIC", "-O2", f"-I{inc}", f"-I{HERE}"]
    cmd += [f'-DMODEL="{model}.h"', str(HERE / f"shell{fmi}.c"), "-lm", "-o", str(so)]
    subprocess.run(cmd, check=True)
    fmu = folder / f"{ident}{'_dae' if manifest else ''}.fmu"
    plat = fmpy.platform_tuple if fmi == 3 else fmpy.platform
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", (HERE / f"{ident}.xml").read_text())
        z.write(so, f"binaries/{plat}/{ident}.so")
        if manifest:
            z.write(
                HERE / "fmi-ls-manifest.xml",
                "extra/org.fmi-standard.fmi-ls-dae/fmi-ls-manifest.xml",
            )
    return fmu
