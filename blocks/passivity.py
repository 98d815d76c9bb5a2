"""Time-domain passivity: a passivity observer and a passivity controller.

Hannaford and Ryu (2002), "Time-domain passivity control of haptic interfaces", IEEE Trans.
Robotics and Automation 18(1). A port's force ``f`` (N) and velocity ``v`` (m/s) are signed
so that ``f v`` is the power flowing *into* the network behind the port (W): ``f`` is the
force the network resists with, along ``v`` (a damper ``f = c v``, ``c > 0``, absorbs
``c v^2``). The observer sums that power over the samples, elementwise over ``n``::

    E(k) = sum_{j <= k} f(j) v(j) dT          (J; one-port)
    E(k) = sum_{j <= k} (f1 v1 + f2 v2)(j) dT  (J; two-port, both powers into the network)

``E(k) >= 0`` for every ``k`` is passivity of the network up to sample ``k`` (with no energy
stored at the start, the initial ``E``); ``E < 0``: it has produced energy.

Both blocks are sampled (:class:`~cosim.engine.block.DiscreteBlock`): the state is
``E(k - 1)``, the outputs at ``t_k`` add the sample of ``t_k`` (feedthrough from every input),
and the update at ``t_k`` stores what the outputs gave (the same operations, so the state is
the recorded ``E`` bit for bit). The energy needs the sample period ``dT`` in the outputs too,
where the step ``h`` is not given: ``sample_time`` is ``dT`` (s), must be positive and must equal
the communication step ``solver.step`` (one sample per step, as the observer of a sampled
loop takes it); a run with another step stops at the first step with both values, rather than
sum a wrong energy. ``sample_time: 0`` (every step, as ``unit_delay`` has it) is refused for
the same reason.
"""

from __future__ import annotations

from cosim.engine.block import (
    DiscreteBlock,
    Param,
    Params,
    ParamValueError,
    Port,
    State,
    as_vector,
)
from cosim.engine.registry import register
from cosim.engine.symbolic import select

_SAMPLE_TIME = Param(
    "sample_time",
    0.001,
    "sample period dT (s), > 0: must equal solver.step (the energy adds f v dT per step)",
)


class _Sampled(DiscreteBlock):
    """Shared: ``sample_time`` is the ``dT`` of the sums, one sample per communication step."""

    def check_params(self, p: Params) -> list[str]:
        if not p.sample_time > 0.0:
            return [
                f"parameter 'sample_time': expected the sample period dT > 0 (s), equal to "
                f"solver.step, got {p.sample_time!r}"
            ]
        return []

    def step(self, t, h, x, u, p):
        if p.sample_time != h:
            raise ValueError(
                f"sample_time = {p.sample_time!r} s differs from the communication step "
                f"solver.step = {h!r} s: set sample_time to the step (the energy adds f v "
                "sample_time once per step)"
            )
        return super().step(t, h, x, u, p)


def damping(energy: float, d: float) -> float:
    """The damping (N s/m) that takes back an energy deficit: ``-energy / d`` where
    ``energy < 0`` and ``d = v^2 dT > 0``, else 0 (the divisor is 1 where it is not used, so no
    branch divides by zero)."""
    moving = d > 0.0
    deficit = select(moving, energy, 0.0)  # none to remove when v^2 dT = 0
    return select(deficit < 0.0, -deficit / select(moving, d, 1.0), 0.0)


@register("passivity_observer")
class PassivityObserver(_Sampled):
    """Passivity observer (Hannaford-Ryu): the energy into the network through its ports.

    ``ports: 1``: inputs ``f`` (N), ``v`` (m/s); ``E(k) = E(k-1) + f(k) v(k) dT``.
    ``ports: 2``: inputs ``f1``, ``v1``, ``f2``, ``v2``; ``E(k) = E(k-1) + (f1 v1 + f2 v2) dT``.
    Output ``E`` (J), elementwise over ``n``, with feedthrough from every input; state ``E``
    (J, the energy up to the previous sample; initial 0: nothing stored at the start).
    """

    params = (
        Param("n", 1, "number of channels", "int", minimum=1),
        Param("ports", 1, "1 (inputs f, v) or 2 (inputs f1, v1, f2, v2)", "int"),
        _SAMPLE_TIME,
    )
    inputs = (
        Port("f", "n", "force of the port, along v (N)"),
        Port("v", "n", "velocity of the port (m/s)"),
    )
    outputs = (Port("E", "n", "energy into the network up to t_k (J)"),)  # feedthrough: all
    states = (State("E", "n", 0.0, "energy into the network up to t_(k-1) (J)"),)

    def check_params(self, p: Params) -> list[str]:
        if p.ports not in (1, 2):
            return [f"parameter 'ports': expected 1 or 2, got {p.ports!r}"]
        return super().check_params(p)

    def configure(self, name, p, base_dir):
        if p.ports == 2:
            self.inputs = (
                Port("f1", "n", "force of port 1, along v1 (N)"),
                Port("v1", "n", "velocity of port 1 (m/s)"),
                Port("f2", "n", "force of port 2, along v2 (N)"),
                Port("v2", "n", "velocity of port 2 (m/s)"),
            )
        return []

    def _energy(self, x, u, p):
        dT = p.sample_time
        if p.ports == 1:
            return [E + (f * v) * dT for E, f, v in zip(x, u[0], u[1])]  # E + f v dT
        return [
            E + (f1 * v1 + f2 * v2) * dT  # E + (f1 v1 + f2 v2) dT
            for E, f1, v1, f2, v2 in zip(x, u[0], u[1], u[2], u[3])
        ]

    def output(self, t, x, u, p):
        return (self._energy(x, u, p),)

    def update(self, t, x, u, p):
        return self._energy(x, u, p)  # E(k), as output at t_k


@register("passivity_controller")
class PassivityController(_Sampled):
    """Passivity controller (Hannaford-Ryu), one port of impedance causality (velocity ``v``
    in, force ``f`` out) with a variable damper ``alpha`` in series, elementwise::

        E_pre(k) = E(k-1) + f(k) v(k) dT                            observed energy (J)
        alpha(k) = -E_pre(k) / (dT v(k)^2)  if E_pre(k) < 0 and v(k)^2 dT > 0, else 0
                   (then at most alpha_max)                          damping (N s/m)
        f_out(k) = f(k) + alpha(k) v(k)                              force after the damper (N)
        E(k)     = E_pre(k) + alpha(k) v(k)^2 dT                     with its dissipation (J)

    Without ``alpha_max`` the damper takes exactly the deficit, ``E(k) = 0`` (to rounding) when
    it acts, so ``E >= 0`` and ``sum f_out v dT = E``: the port with the damper is passive.
    A small ``v`` gives a large ``alpha`` (and a force kick ``alpha v``); ``alpha_max``
    (N s/m, >= 0, a number or one per channel; null: none) bounds it, at the price of ``E < 0``.
    Outputs ``f_out``, ``alpha``, ``E``, each with feedthrough from ``f`` and ``v``; state ``E``.
    """

    params = (
        Param("n", 1, "number of channels", "int", minimum=1),
        _SAMPLE_TIME,
        Param("alpha_max", None, "upper limit of alpha (N s/m, >= 0); null: none", "any"),
    )
    inputs = (
        Port("f", "n", "force of the network, along v (N)"),
        Port("v", "n", "velocity of the port (m/s)"),
    )
    outputs = (
        Port("f_out", "n", "f + alpha v (N)", feedthrough=("f", "v")),
        Port("alpha", "n", "damping of the controller (N s/m)", feedthrough=("f", "v")),
        Port("E", "n", "observed energy with the damper's (J)", feedthrough=("f", "v")),
    )
    states = (State("E", "n", 0.0, "observed energy up to t_(k-1) (J)"),)

    def resolve_params(self, given):
        p, problems = super().resolve_params(given)
        amax = p.alpha_max
        try:
            amax = None if amax is None else as_vector(amax, p.n, "parameter 'alpha_max'")
        except ParamValueError as e:
            problems.append(f"{e} (omit it, or null, for no limit)")
            amax = None
        if amax is not None and not all(a >= 0.0 for a in amax):
            problems.append(f"parameter 'alpha_max': expected values >= 0 (N s/m), got {amax}")
        return p.replace(amax=amax or (None,) * p.n), problems

    def _law(self, x, u, p):
        """Per channel ``(f_out, alpha, E)`` at the sample of ``u``."""
        dT = p.sample_time
        out = []
        for E, f, v, amax in zip(x, u[0], u[1], p.amax):
            E_pre = E + (f * v) * dT  # E(k-1) + f v dT
            d = (v * v) * dT  # v^2 dT (m^2/s): alpha d is the damper's energy (J)
            alpha = damping(E_pre, d)  # -E_pre / (dT v^2) where E_pre < 0
            if amax is not None:
                alpha = select(alpha > amax, amax, alpha)  # at most alpha_max
            f_out = f + alpha * v  # f + alpha v
            E_k = E_pre + select(alpha > 0.0, alpha * d, 0.0)  # E_pre + alpha v^2 dT
            out.append((f_out, alpha, E_k))
        return out

    def output(self, t, x, u, p):
        law = self._law(x, u, p)
        return ([c[0] for c in law], [c[1] for c in law], [c[2] for c in law])

    def update(self, t, x, u, p):
        return [c[2] for c in self._law(x, u, p)]  # E(k), as output at t_k


@register("tdpn_controller")
class TDPNController(_Sampled):
    """Passivity controller of one port of a delayed two-port: the time-domain passivity
    network of Ryu, Artigas and Preusche (2010), "A passivity-based controller for bilateral
    teleoperation with time-varying delay" / "Passivity-based control of haptic teleoperation
    with time delay". Each port splits its power ``P = f v`` (into the network, W) into input
    and output energy and receives the other port's input energy ``E_ref`` through the
    channel; it never gives out more than the other side has put in::

        E_in(k)   = E_in(k-1) + max(P, 0) dT                 sent to the other port (J)
        E_pre(k)  = E_out(k-1) + max(-P, 0) dT               output energy before damping
        W(k)      = E_ref(k) - E_pre(k)                      what this port may still give
        alpha(k)  = -W / (dT v^2)  if W < 0 and v^2 dT > 0, else 0        (N s/m)
        f_out(k)  = f + alpha v
        E_out(k)  = E_pre - alpha v^2 dT               = E_ref where the damper acts

    so ``E_out <= E_ref`` at every sample (``E_ref`` is the other port's ``E_in`` of a delay
    ago, never more than now): the energy both ports give out never exceeds what both have put
    in, whatever the delay, and the two-port is passive. Signs as ``passivity_controller``'s:
    ``f v`` is power into the network at this port (impedance causality: velocity ``v`` in,
    force ``f_out`` out). States ``E_in``, ``E_out``; outputs with feedthrough from ``f``,
    ``v`` (and ``E_ref`` for ``f_out``, ``alpha``, ``E_out``).
    """

    params = (Param("n", 1, "number of channels", "int", minimum=1), _SAMPLE_TIME)
    inputs = (
        Port("f", "n", "force of the network, along v (N)"),
        Port("v", "n", "velocity of the port (m/s)"),
        Port("E_ref", "n", "the other port's input energy, as received (J)"),
    )
    outputs = (
        Port("f_out", "n", "f + alpha v (N)", feedthrough=("f", "v", "E_ref")),
        Port("alpha", "n", "damping of the controller (N s/m)", feedthrough=("f", "v", "E_ref")),
        Port("E_in", "n", "this port's input energy, to send (J)", feedthrough=("f", "v")),
        Port("E_out", "n", "this port's output energy (J)", feedthrough=("f", "v", "E_ref")),
    )
    states = (
        State("E_in", "n", 0.0, "input energy up to t_(k-1) (J)"),
        State("E_out", "n", 0.0, "output energy up to t_(k-1) (J)"),
    )

    def _law(self, x, u, p):
        """Per channel ``(f_out, alpha, E_in, E_out)`` at the sample of ``u``."""
        dT = p.sample_time
        n = p.n
        out = []
        for i in range(n):
            E_in, E_out = x[i], x[n + i]
            f, v, E_ref = u[0][i], u[1][i], u[2][i]
            P = f * v  # power into the network (W)
            E_in_k = E_in + select(P > 0.0, P, 0.0) * dT  # + max(P, 0) dT
            E_pre = E_out + select(P < 0.0, -P, 0.0) * dT  # + max(-P, 0) dT
            W = E_ref - E_pre  # what this port may still give out (J)
            d = (v * v) * dT  # v^2 dT
            alpha = damping(W, d)  # -W / (dT v^2) where W < 0
            f_out = f + alpha * v  # f + alpha v
            E_out_k = E_pre - select(alpha > 0.0, alpha * d, 0.0)  # the damper's share back
            out.append((f_out, alpha, E_in_k, E_out_k))
        return out

    def output(self, t, x, u, p):
        law = self._law(x, u, p)
        return tuple([c[j] for c in law] for j in range(4))

    def update(self, t, x, u, p):
        law = self._law(x, u, p)
        return [c[2] for c in law] + [c[3] for c in law]
