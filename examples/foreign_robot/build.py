"""Build the TwoLinkArm FMU (FMI 2.0 co-simulation) from two_link_arm.c with gcc.

The FMU stands for one exported by another tool: it is built here with fmpy's FMI 2 headers
and nothing of teleop-cosim (not fmus/, not its runtime). Usage::

    python examples/foreign_robot/build.py [--out DIR]    # writes DIR/TwoLinkArm.fmu

The default DIR is this folder, where proposed_foreign.yaml looks for the FMU. The archive
holds ``modelDescription.xml`` and ``binaries/<platform>/TwoLinkArm<ext>`` for this machine
(fmpy's platform name and shared-library extension).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "two_link_arm.c"
MODEL_DESCRIPTION = HERE / "modelDescription.xml"
IDENTIFIER = "TwoLinkArm"  # modelIdentifier in modelDescription.xml
GCC_FLAGS = ("-shared", "-fPIC", "-O2", "-ffp-contract=off", "-std=c99", "-Wall", "-Wextra")


class BuildError(RuntimeError):
    """The FMU could not be built (no compiler, or the compiler failed)."""


def build(out_dir: Path | str | None = None, compiler: str = "gcc") -> Path:
    """Compile ``two_link_arm.c`` and zip ``out_dir/TwoLinkArm.fmu`` (default: this folder).

    Returns the FMU's path. Raises :class:`BuildError` with a one-line reason when
    ``compiler`` is missing or fails (its messages follow on the next lines).
    """
    import fmpy  # imported here: the module's docstring and --help work without it

    if shutil.which(compiler) is None:
        raise BuildError(f"compiler '{compiler}' not found on PATH: install gcc to build the FMU")
    headers = Path(fmpy.__file__).resolve().parent / "c-code"
    out = Path(out_dir) if out_dir is not None else HERE
    out.mkdir(parents=True, exist_ok=True)
    fmu = out / f"{IDENTIFIER}.fmu"
    with tempfile.TemporaryDirectory() as tmp:
        lib = Path(tmp) / f"{IDENTIFIER}{fmpy.sharedLibraryExtension}"
        cmd = [compiler, *GCC_FLAGS, f"-I{headers}", str(SOURCE), "-o", str(lib), "-lm"]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            raise BuildError(
                f"{compiler} failed to compile {SOURCE.name} (exit {done.returncode}):\n"
                + done.stderr.strip()
            )
        partial = fmu.with_suffix(".fmu.part")
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            z.write(MODEL_DESCRIPTION, "modelDescription.xml")
            z.write(lib, f"binaries/{fmpy.platform}/{lib.name}")
        partial.replace(fmu)
    return fmu


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="folder for TwoLinkArm.fmu")
    args = ap.parse_args(argv)
    try:
        path = build(args.out)
    except BuildError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
