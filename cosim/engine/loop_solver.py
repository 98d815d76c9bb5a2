"""Algebraic loops of the output pass, solved by iteration (the interpreter's side of
``solver.loops``): each loop torn at a few outputs, a pass through it a function of their
values, solved by Newton with a finite-difference Jacobian kept and updated by Broyden, or by
relaxed fixed-point iteration. The generated code unrolls the same iteration
(:mod:`cosim.compiled.loop_code`) and calls :meth:`LoopSolver._loop_fail` and
:meth:`LoopSolver._loop_singular` on its failure paths."""

from __future__ import annotations

import math

from cosim.engine.linalg import broyden_update, fd_column, newton_point, solve_inverse
from cosim.engine.schedule import Loop
from cosim.engine.symbolic import dot
from cosim.errors import LoopConvergenceError


class LoopSolver:
    """The loop methods of :class:`~cosim.engine.master.Master` (which provides ``c``, the
    compiled diagram, and ``loop_cfg``, the scenario's ``solver.loops``)."""

    # -- loops --------------------------------------------------------------------------------
    def _eval_block(self, b: int, t: float, X: list) -> None:
        c = self.c
        ys = c.blocks[b].output(t, X[b], c.U[b], c.params[b])
        c.Y[b] = ys
        for o, tgt, i in c.simple_routes[b]:
            tgt[i] = ys[o]
        for tgt, i, fn in c.general_routes[b]:
            tgt[i] = fn()

    def _set_torn(self, loop: Loop, k: int, value: tuple) -> None:
        """Give torn output ``k`` the value ``value`` and route it to its consumers."""
        b, o, _ = loop.torn[k]
        Y = self.c.Y
        ys = Y[b]
        Y[b] = (*ys[:o], value, *ys[o + 1 :])
        simple, general = loop.routes[k]
        for tgt, i in simple:
            tgt[i] = value
        for tgt, i, fn in general:
            tgt[i] = fn()

    def _loop_G(self, loop: Loop, z: list[float], t: float, X: list) -> list[float]:
        """The torn outputs' values after one pass through the loop with them set to ``z``."""
        vals = [tuple(z[a:b]) for a, b in loop.slices]
        set_torn = self._set_torn
        for j, v in enumerate(vals):
            set_torn(loop, j, v)
        Y = self.c.Y
        for out, b, u, p, simple, general, pins in loop.passes:
            ys = out(t, X[b], u, p)
            Y[b] = ys
            for o, tgt, i in simple:
                tgt[i] = ys[o]
            for tgt, i, fn in general:
                tgt[i] = fn()
            for j in pins:
                set_torn(loop, j, vals[j])
        loop.evaluations += 1
        out_z: list[float] = []
        for b, o, _ in loop.torn:
            out_z.extend(Y[b][o])
        return out_z

    def _solve_loop(self, loop: Loop, t: float, X: list) -> None:
        cfg = self.loop_cfg
        hist = loop.history
        if len(hist) == 2:  # linear extrapolation of the last two solutions
            z = [2.0 * a - b for a, b in zip(hist[1], hist[0])]
        else:
            z = []
            for b, o, _ in loop.torn:
                z.extend(self.c.Y[b][o])
        tol = cfg.tolerance
        last_norm = math.inf
        norm = math.nan
        prev = None  # (z, r, dz) of the last quasi-Newton step, for Broyden's update
        for it in range(1, cfg.max_iterations + 1):
            g = self._loop_G(loop, z, t, X)
            r = [gi - zi for gi, zi in zip(g, z)]
            norm = max(map(abs, r), default=0.0)
            scale = 1.0 + max(map(abs, z), default=0.0)
            if norm <= tol * scale:
                hist.append(z)
                del hist[:-2]
                return
            if not math.isfinite(norm):
                break
            if cfg.method == "fixed_point":
                w = cfg.relaxation
                z = [zi + w * ri for zi, ri in zip(z, r)]
                continue
            if loop.jac_inv is None or norm > 0.5 * last_norm:
                # not contracting fast enough: a fresh finite-difference Jacobian
                loop.jac_inv = self._jacobian_inverse(loop, z, r, t, X, g)
                loop.jacobians += 1
                prev = None
                if loop.jac_inv is None:
                    raise LoopConvergenceError(
                        t,
                        loop.names,
                        norm,
                        it,
                        "The loop's Jacobian is singular; mark a connection in the loop "
                        "'delayed: true' or try solver.loops.method: fixed_point.",
                    )
            elif prev is not None:
                loop.jac_inv = broyden_update(
                    loop.jac_inv, prev[2], [a - b for a, b in zip(r, prev[1])]
                )
            last_norm = norm
            Ji = loop.jac_inv
            dz = [-dot(row, r) for row in Ji]
            prev = (z, r, dz)
            z = newton_point(Ji, z, dz, g)
        raise LoopConvergenceError(
            t,
            loop.names,
            norm,
            cfg.max_iterations,
            "Raise solver.loops.max_iterations or tolerance, reduce the step, or break the loop "
            "with a delayed connection.",
        )

    def _jacobian_inverse(self, loop, z, r, t, X, g):
        n = len(z)
        cols = []
        for j in range(n):
            dz = 1e-7 * max(1.0, abs(z[j]))
            zp = z[:]
            zp[j] += dz
            cols.append(fd_column(self._loop_G(loop, zp, t, X), zp, g, r, dz, j))
        J = [[cols[j][i] for j in range(n)] for i in range(n)]
        return solve_inverse(J)

    def _loop_fail(self, li: int, t: float, norm: float) -> None:
        raise LoopConvergenceError(
            t,
            self.c.loops[li].names,
            norm,
            self.loop_cfg.max_iterations,
            "Raise solver.loops.max_iterations or tolerance, reduce the step, or break the loop "
            "with a delayed connection.",
        )

    def _loop_singular(self, li: int, t: float, norm: float, it: int) -> None:
        raise LoopConvergenceError(
            t,
            self.c.loops[li].names,
            norm,
            it,
            "The loop's Jacobian is singular; mark a connection in the loop "
            "'delayed: true' or try solver.loops.method: fixed_point.",
        )
