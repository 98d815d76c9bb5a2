"""teleop-cosim: co-simulation of bilateral teleoperation architectures.

The Python API (what the CLI is a thin layer over)::

    from cosim import load, validate, run
    sc = load("scenarios/demo/msd_pd.yaml", overrides=["plant.k=4"])
    dg = validate(sc)              # raises ScenarioError with every problem
    res = run(sc, out_dir="out")   # Results: res["plant.q[0]"], res.time, res.metrics
"""

from cosim._version import __version__
from cosim.api import load, run, simulate, validate

__all__ = ["__version__", "load", "run", "simulate", "validate"]
