"""teleop-cosim: co-simulation of bilateral teleoperation architectures.

The Python API (what the CLI is a thin layer over)::

    from cosim import load, validate, run
    sc = load("scenarios/demo/msd_pd.yaml", overrides=["plant.k=4"])
    dg = validate(sc)              # raises ScenarioError with every problem
    res = run(sc, out_dir="out")   # Results: res["plant.q[0]"], res.time, res.metrics
"""

import importlib
from typing import Any

from cosim._version import __version__

__all__ = ["__version__", "load", "run", "simulate", "validate"]


def __getattr__(name: str) -> Any:
    """``cosim.load`` and the rest of the API, imported on first use: importing a lower room
    (``cosim.errors``, ``cosim.engine``) does not load every room above it."""
    if name in ("load", "run", "simulate", "validate"):  # by name: the top room, on demand
        return getattr(importlib.import_module("cosim.api"), name)
    raise AttributeError(f"module 'cosim' has no attribute {name!r}")
