"""The scattering (wave-variable) transformation of a delayed teleoperation channel.

Anderson and Spong (1989), "Bilateral control of teleoperators with time delay", IEEE TAC
34(5); Niemeyer and Slotine (1991), "Stable adaptive teleoperation", IEEE JOE 16(1). With a
characteristic impedance ``b > 0`` (N s/m), a force ``F`` (N) and a velocity ``v`` (m/s) at
one end of the channel are sent as waves (units sqrt(W): N / sqrt(N s/m)), elementwise::

    u = (F + b v) / sqrt(2b)     forward wave, master -> slave
    w = (F - b v) / sqrt(2b)     backward wave, slave -> master
    F = sqrt(b/2) (u + w),   v = (u - w) / sqrt(2b)                         (the inverse)
    F v = (u^2 - w^2) / 2        power into the channel at that end (W)

Signs, the same at both ends: ``F v`` is the power flowing *into* the channel at the master
end and *out of* it at the slave end. At the master ``F = F_m`` is the force the master
exerts on the channel; at the slave ``F = f_s`` is the force the slave side (its controller,
its environment) takes from it, along the commanded velocity ``v_d``.

* ``wave_master``: from the master's velocity ``v_m`` and the backward wave ``w`` it receives,
  ``F_m = b v_m + sqrt(2b) w`` and ``u = sqrt(2b) v_m + w``; it outputs ``f = -F_m``, the
  force the teleoperator applies to the master, to be added to the operator's (the
  architectures' ``Z_m v_m = f_h + tau_m``): ``-b v_m`` is a damper on the master, and with the
  slave blocked (``v_d -> 0`` while ``f_s`` grows along the push) ``f -> -f_s`` opposes the
  operator, as direct force reflection's ``tau_m = -f_e`` does.
* ``wave_slave``: from the forward wave ``u`` it receives and ``f_s``, ``v_d = (sqrt(2b) u -
  f_s) / b`` (the slave's velocity command) and ``w = sqrt(2/b) f_s - u`` (both from ``u = (f_s
  + b v_d) / sqrt(2b)``, ``w = (f_s - b v_d) / sqrt(2b)``).

Power balance: the power into the two-port (master end, channel, slave end) is ``P_in = F_m
v_m - f_s v_d = (u_m^2 - w_m^2)/2 - (u_s^2 - w_s^2)/2``. With any delays between the ends
(``u_s(t) = u_m(t - T_1)``, ``w_m(t) = w_s(t - T_2)``), its integral is ``(1/2) [int_{t-T_1}^t
u_m^2 + int_{t-T_2}^t w_s^2]``: exactly the energy of the waves in flight, never negative, so
the delayed channel stores energy and never creates it (sampled: the sums over the samples in
flight, times the step: with ``D`` unit delays each way, ``sum_{k<=K} P_in(k) dT = (dT/2)
sum_{K-D<j<=K} (u_m(j)^2 + w_s(j)^2)``). Both blocks are static, with feedthrough from both
inputs to both outputs; a channel closes its loop through the delay (``unit_delay``: no
feedthrough).

The channel is passive; the sampled ends need not be. A wave bounces between the ends, so
the ends need damping (matching ``b`` at one end takes the reflection away): a slave that
is a bare spring integrated over the step, ``f_s = k x``, ``x' = v_d``, reflects ``w/u =
(1 + a - z)/(z - 1 + a)``, ``a = h k / b``, of magnitude above 1, and between undamped ends
the run diverges (``tests/blocks/test_wave.py`` adds a damper matched to ``b`` to its wall).
"""

from __future__ import annotations

import math

from cosim.engine.block import Param, Params, Port, StaticBlock
from cosim.engine.registry import register

_B = Param(
    "b",
    1.0,
    "characteristic impedance b > 0 (N s/m; a number is broadcast)",
    "vector",
    size="n",
)


class _Wave(StaticBlock):
    """Shared parameters: ``n`` channels, impedance ``b`` and its square roots."""

    params = (Param("n", 1, "number of channels", "int", minimum=1), _B)

    def check_params(self, p: Params) -> list[str]:
        bad = [f"b[{i}] = {v:g}" for i, v in enumerate(p.b) if not v > 0.0]
        if bad:
            return ["parameter 'b': expected positive impedances (N s/m), got " + ", ".join(bad)]
        return []

    def resolve_params(self, given):
        p, problems = super().resolve_params(given)
        ok = not problems
        r2b = tuple(math.sqrt(2.0 * b) if ok else 1.0 for b in p.b)  # sqrt(2b)
        r2_b = tuple(math.sqrt(2.0 / b) if ok else 1.0 for b in p.b)  # sqrt(2/b)
        return p.replace(r2b=r2b, r2_b=r2_b), problems


@register("wave_master")
class WaveMaster(_Wave):
    """Wave transformation at the master end (Niemeyer-Slotine), elementwise::

        F_m = b v_m + sqrt(2b) w     force of the master on the channel (N)
        f   = -F_m                   force applied to the master (N), added to the operator's
        u   = sqrt(2b) v_m + w       forward wave to send (= (F_m + b v_m) / sqrt(2b))

    ``F_m v_m = (u^2 - w^2)/2`` is the power into the channel. Inputs ``v_m`` (m/s) and ``w``
    (the backward wave as received, sqrt(W)); ``f`` and ``u`` have feedthrough from both.
    """

    inputs = (
        Port("v_m", "n", "master velocity (m/s)"),
        Port("w", "n", "backward wave as received from the channel (sqrt(W))"),
    )
    outputs = (
        Port("f", "n", "force applied to the master, -F_m (N)", feedthrough=("v_m", "w")),
        Port("u", "n", "forward wave to send (sqrt(W))", feedthrough=("v_m", "w")),
    )

    def output(self, t, x, u, p):
        f, uf = [], []
        for v, w, b, r in zip(u[0], u[1], p.b, p.r2b):
            F_m = b * v + r * w  # F_m = b v_m + sqrt(2b) w
            f.append(-F_m)  # the reaction on the master
            uf.append(r * v + w)  # u = sqrt(2b) v_m + w
        return (f, uf)


@register("wave_slave")
class WaveSlave(_Wave):
    """Wave transformation at the slave end (Niemeyer-Slotine), elementwise::

        v_d = (sqrt(2b) u - f_s) / b     velocity command for the slave (m/s)
        w   = sqrt(2/b) f_s - u          backward wave to send (= (f_s - b v_d) / sqrt(2b))

    ``f_s v_d = (u^2 - w^2)/2`` is the power out of the channel. Inputs ``u`` (the forward
    wave as received, sqrt(W)) and ``f_s`` (N: the force the slave side takes along ``v_d``,
    e.g. the slave controller's output or the environment force); ``v_d`` and ``w`` have
    feedthrough from both (a velocity controller fed back into ``f_s`` closes an algebraic
    loop: iterate it or delay a connection).
    """

    inputs = (
        Port("u", "n", "forward wave as received from the channel (sqrt(W))"),
        Port("f_s", "n", "force measured at the slave side, along v_d (N)"),
    )
    outputs = (
        Port("v_d", "n", "velocity command for the slave (m/s)", feedthrough=("u", "f_s")),
        Port("w", "n", "backward wave to send (sqrt(W))", feedthrough=("u", "f_s")),
    )

    def output(self, t, x, u, p):
        v_d, w = [], []
        for uf, f_s, b, r, q in zip(u[0], u[1], p.b, p.r2b, p.r2_b):
            v_d.append((r * uf - f_s) / b)  # v_d = (sqrt(2b) u - f_s) / b
            w.append(q * f_s - uf)  # w = sqrt(2/b) f_s - u
        return (v_d, w)
