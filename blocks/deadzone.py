"""Actuator dead-zone of the slave joints, eqs. (3)-(5).

Per joint ``i`` with break-points ``b_l <= b_r`` and slopes ``m_r, m_l > 0`` (eq. 3)::

    DZ(v) = m_r (v - b_r)   if v >= b_r
          = 0               if b_l < v < b_r
          = m_l (v - b_l)   if v <= b_l

With equal slopes ``m_r = m_l = m`` the paper rewrites it as ``DZ(v) = m v + dz(v)`` (eq. 4) with
the bounded ``dz`` of eq. (5), ``|dz(v)| <= alpha = m max(|b_r|, |b_l|)``.
Section 5 uses ``m = 1``, ``b_r = 15``, ``b_l = -15`` (N m).
"""

from __future__ import annotations

from cosim.engine.block import Param, Params, Port, StaticBlock
from cosim.engine.registry import register
from cosim.engine.symbolic import select


def deadzone(v: float, m_r: float, m_l: float, b_r: float, b_l: float) -> float:
    """Dead-zone output ``DZ(v)`` (N m) of eq. (3) for input ``v`` (N m)."""
    return select(
        v >= b_r,
        m_r * (v - b_r),  # eq. (3), right branch
        select(
            v <= b_l,
            m_l * (v - b_l),  # eq. (3), left branch
            0.0,  # eq. (3), inside the dead band
        ),
    )


def dz(v: float, m: float, b_r: float, b_l: float) -> float:
    """The bounded part ``dz(v)`` of eq. (5), so that ``DZ(v) = m v + dz(v)`` (eq. 4)."""
    if v >= b_r:
        return -m * b_r  # eq. (5), v >= b_r
    if v <= b_l:
        return -m * b_l  # eq. (5), v <= b_l
    return -m * v  # eq. (5), b_l < v < b_r


def dz_bound(m: float, b_r: float, b_l: float) -> float:
    """``alpha``: the least upper bound of ``|dz(v)|`` over all ``v`` (Section 2.2)."""
    return m * max(abs(b_r), abs(b_l))  # sup |dz| from eq. (5)


def check_deadzone(m_r, m_l, b_r, b_l) -> list[str]:
    """Problems with dead-zone parameters (vectors of equal length)."""
    problems = []
    for name, slopes in (("m_r", m_r), ("m_l", m_l)):
        bad = [f"{name}[{i}] = {v:g}" for i, v in enumerate(slopes) if v <= 0.0]
        if bad:
            problems.append(
                f"parameter '{name}': dead-zone slopes must be positive, got {', '.join(bad)}"
            )
    bad = [
        f"b_l[{i}] = {lo:g} > b_r[{i}] = {hi:g}"
        for i, (lo, hi) in enumerate(zip(b_l, b_r))
        if lo > hi
    ]
    if bad:
        problems.append(
            "parameters 'b_l', 'b_r': the left break-point must not exceed the right one, got "
            + ", ".join(bad)
        )
    return problems


@register("deadzone")
class DeadZone(StaticBlock):
    """Elementwise dead-zone ``tau = DZ(v)`` of eq. (3); ``tau`` has feedthrough from ``v``."""

    params = (
        Param("n", 2, "number of joints", "int", minimum=1),
        Param(
            "m_r", 1.0, "right slope m_r (dimensionless; a number is broadcast)", "vector", size="n"
        ),
        Param("m_l", 1.0, "left slope m_l (dimensionless)", "vector", size="n"),
        Param("b_r", 15.0, "right break-point b_r (N m)", "vector", size="n"),
        Param("b_l", -15.0, "left break-point b_l (N m)", "vector", size="n"),
    )
    inputs = (Port("v", "n", "dead-zone input, the controller's command (N m)"),)
    outputs = (
        Port("tau", "n", "dead-zone output, torque applied to the joint (N m)", feedthrough=("v",)),
    )

    def check_params(self, p: Params) -> list[str]:
        return check_deadzone(p.m_r, p.m_l, p.b_r, p.b_l)

    def output(self, t, x, u, p):
        return (
            [
                deadzone(v, mr, ml, br, bl)
                for v, mr, ml, br, bl in zip(u[0], p.m_r, p.m_l, p.b_r, p.b_l)
            ],
        )
