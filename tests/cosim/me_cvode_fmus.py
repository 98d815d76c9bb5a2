"""The test FMUs of data/me_cvode: ``build(folder, "robertson", 3)`` compiles shell3.c
around robertson.h into ``folder/robertson3.fmu`` with robertson3.xml (and, ``manifest``,
its FMI-LS-DAE manifest under extra/)."""

from __future__ import annotations

from pathlib import Path

from tests.cosim.fmi_test_fmus import compile_binary, zip_fmu

HERE = Path(__file__).parent / "data" / "me_cvode"
DAE_MANIFEST = "extra/org.fmi-standard.fmi-ls-dae/fmi-ls-manifest.xml"


def build(folder: Path, model: str, fmi: int, manifest: bool = False) -> Path:
    """``folder/<model><fmi>.fmu`` (gcc, fmpy's FMI headers)."""
    ident = f"{model}{fmi}"
    tail = "_dae" if manifest else ""
    flags = (f"-I{HERE}", f'-DMODEL="{model}.h"')
    so = compile_binary(HERE / f"shell{fmi}.c", folder / f"{ident}{tail}.so", flags)
    extra = {DAE_MANIFEST: HERE / "fmi-ls-manifest.xml"} if manifest else None
    xml = (HERE / f"{ident}.xml").read_text()
    return zip_fmu(folder / f"{ident}{tail}.fmu", xml, so, ident, fmi, extra)
