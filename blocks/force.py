"""Force channels of the 4-channel architecture (Section 3.1, Fig. 2), and a saturation.

* ``force_channel``: the force-tracking channels C2 (master, eq. 11) and C3 (slave, eq. 19),
  ``y = C (tau_h - tau_e)``.
* ``local_force_feedback``: C5/C6, ``y = gain * tau``. The paper's laws use
  ``C6 = -1`` on ``tau_h`` at the master (the ``- tau_h`` of eq. 11) and ``C5 = +1`` on
  ``tau_e`` at the slave (the ``+ tau_e`` of eq. 19); the block's ``gain`` carries that sign.
* ``saturation``: elementwise clamp to ``[lo, hi]``.

All static, elementwise over ``n`` joints, torques in N m.
"""

from __future__ import annotations

from cosim.engine.block import Param, Params, Port, StaticBlock
from cosim.engine.registry import register
from cosim.engine.symbolic import select


@register("force_channel")
class ForceChannel(StaticBlock):
    """``y = C (tau_h - tau_e)``: the C2 (eq. 11) or C3 (eq. 19) force-tracking channel."""

    params = (
        Param("n", 2, "number of joints", "int", minimum=1),
        Param(
            "C",
            1.0,
            "channel gain C2 or C3 (dimensionless; a number is broadcast)",
            "vector",
            size="n",
        ),
    )
    inputs = (
        Port("tau_h", "n", "operator torque (N m)"),
        Port("tau_e", "n", "environment torque (N m)"),
    )
    outputs = (Port("y", "n", "C (tau_h - tau_e) (N m)", feedthrough=("tau_h", "tau_e")),)

    def output(self, t, x, u, p):
        return ([c * (h - e) for c, h, e in zip(p.C, u[0], u[1])],)  # C2/C3 (tau_h - tau_e)


@register("local_force_feedback")
class LocalForceFeedback(StaticBlock):
    """``y = gain * tau``: local force feedback C5 (slave, ``+tau_e``) or C6 (master,
    ``-tau_h``); set ``gain`` to +1 or -1 to reproduce eqs. (19) and (11)."""

    params = (
        Param("n", 2, "number of joints", "int", minimum=1),
        Param(
            "gain",
            1.0,
            "C5 or C6 (dimensionless, signed; a number is broadcast)",
            "vector",
            size="n",
        ),
    )
    inputs = (Port("tau", "n", "measured interaction torque (N m)"),)
    outputs = (Port("y", "n", "gain * tau (N m)", feedthrough=("tau",)),)

    def output(self, t, x, u, p):
        return ([g * v for g, v in zip(p.gain, u[0])],)  # C5 tau_e or C6 tau_h


@register("saturation")
class Saturation(StaticBlock):
    """``y = min(max(u, lo), hi)`` elementwise."""

    params = (
        Param("n", 2, "size", "int", minimum=1),
        Param("lo", -1.0, "lower limit (units of u)", "vector", size="n"),
        Param("hi", 1.0, "upper limit (units of u)", "vector", size="n"),
    )
    inputs = (Port("u", "n"),)
    outputs = (Port("y", "n", feedthrough=("u",)),)

    def check_params(self, p: Params) -> list[str]:
        bad = [
            f"lo[{i}] = {a:g} > hi[{i}] = {b:g}"
            for i, (a, b) in enumerate(zip(p.lo, p.hi))
            if a > b
        ]
        if bad:
            return ["parameters 'lo', 'hi': lower limit above upper limit, " + ", ".join(bad)]
        return []

    def output(self, t, x, u, p):
        out = []
        for v, a, b in zip(u[0], p.lo, p.hi):
            m = select(a > v, a, v)  # max(v, a): v unless a is greater (NaN stays)
            out.append(select(b < m, b, m))  # min(m, b)
        return (out,)
