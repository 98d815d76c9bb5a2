"""Plant FMUs built from C sources with gcc (FMI 2.0 / FMI 3.0, Model Exchange + Co-Simulation).

The C runtime shared by all plants lives in ``fmus/src``; each plant folder (for example
``fmus/robot2dof``) holds only its equations (``model.c``) and its variable table
(``plant.toml``).  :mod:`fmus.build` generates the model description and the C variable
table, compiles, packages and caches the ``.fmu``.

``fmus.build`` is the build module; its :func:`fmus.build.build` returns a
:class:`BuildResult` (path plus whether it was recompiled), :func:`build_fmu` just the path.
"""

from fmus.build import (
    BuildResult,
    CompilerNotFoundError,
    FMUBuildError,
    FMUParameterError,
    build_fmu,
    list_plants,
    plant_parameters,
)

__all__ = [
    "BuildResult",
    "CompilerNotFoundError",
    "FMUBuildError",
    "FMUParameterError",
    "build_fmu",
    "list_plants",
    "plant_parameters",
]
