"""The hand-written test FMUs of data/fmi_types (FMI 2 and FMI 3, co-simulation), compiled
with gcc and fmpy's FMI headers and zipped with their model descriptions."""

from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

DATA = Path(__file__).parent / "data" / "fmi_types"


def compile_binary(source: Path, so: Path, flags: tuple[str, ...] = ()) -> Path:
    """``so``: the shared library of the C file ``source``, built by gcc against fmpy's FMI
    headers (``flags``: more gcc options, e.g. ``-DNAME``, ``-Ifolder``)."""
    import fmpy

    inc = Path(fmpy.__file__).parent / "c-code"
    cmd = ["gcc", "-shared", "-fPIC", "-O2", f"-I{inc}", *flags, str(source), "-lm"]
    subprocess.run([*cmd, "-o", str(so)], check=True)
    return so


def zip_fmu(
    fmu: Path, xml: str, so: Path, ident: str, fmi: int, extra: dict[str, Path] | None = None
) -> Path:
    """``fmu``: the model description text ``xml`` and the binary ``so`` as
    ``binaries/<platform of FMI fmi>/<ident>.so``, plus ``extra`` (archive name -> file)."""
    import fmpy

    plat = fmpy.platform if fmi == 2 else fmpy.platform_tuple
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", xml)
        z.write(so, f"binaries/{plat}/{ident}.so")
        for name, path in (extra or {}).items():
            z.write(path, name)
    return fmu


def build_fmu(folder: Path, src: Path, ident: str, fmi: int) -> Path:
    """``folder/ident.fmu`` from ``src/ident.c`` and ``src/ident.xml`` (FMI ``fmi``)."""
    so = compile_binary(src / f"{ident}.c", folder / f"{ident}.so")
    xml = (src / f"{ident}.xml").read_text()
    return zip_fmu(folder / f"{ident}.fmu", xml, so, ident, fmi)


def build_test_fmu(
    folder: Path, name: str, source: str | None = None, defines: tuple[str, ...] = ()
) -> Path:
    """``folder/name.fmu`` from data/fmi_types/``name``.c (or ``source``.c, compiled with
    ``-D`` of each of ``defines``) and ``name``.xml (FMI version from the name's last digit:
    ``derivs2`` is FMI 2, ``arrays3`` FMI 3)."""
    c = DATA / f"{source or name}.c"
    so = compile_binary(c, folder / f"{name}.so", tuple(f"-D{d}" for d in defines))
    fmi = 2 if name.endswith("2") else 3
    return zip_fmu(folder / f"{name}.fmu", (DATA / f"{name}.xml").read_text(), so, name, fmi)
