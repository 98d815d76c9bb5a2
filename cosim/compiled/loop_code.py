"""An algebraic loop as generated code: the interpreter's Newton/Broyden iteration
(:meth:`cosim.engine.master.Master._solve_loop`: the same start value extrapolated from the last
two steps, the same finite-difference Jacobian, the same Broyden update and the same tests)
unrolled for the loop's unknowns, with the loop's blocks inlined in the iteration and what does
not depend on the unknowns hoisted out of it.
"""

from __future__ import annotations

from cosim.compiled.program import NAME_RE
from cosim.engine.symbolic import Sym


def emit_loop(gen, li: int, loop, t: Sym) -> None:
    """Emit loop ``li`` (a :class:`cosim.engine.schedule.Loop`) at time ``t`` into the program
    of ``gen`` (a :class:`cosim.compiled.generator.Generator`). Afterwards the environment holds
    G(z) of the last pass: the interpreter's Y."""
    P, m = gen.P, gen.m
    cfg = m.loop_cfg
    pre = f"L{li}_"
    n = sum(size for _, _, size in loop.torn)
    elems = [(b, o, k) for b, o, size in loop.torn for k in range(size)]
    Z = [f"{pre}z{i}" for i in range(n)]
    R = [f"{pre}r{i}" for i in range(n)]
    rs = ", ".join(R)
    J = [[f"{pre}j{i}_{j}" for j in range(n)] for i in range(n)]

    def dot(a: list[str], b: list[str]) -> str:
        """cosim.engine.symbolic.dot as text: ``0.0 + a0 * b0 + a1 * b1 ...``."""
        return " + ".join(["0.0", *(f"{x} * {y}" for x, y in zip(a, b))])

    def tup(names):
        return ", ".join(names) + ","

    def max_abs(target: str, names: list[str]) -> None:
        """``target = max(abs(n) for n in names)`` as conditional expressions: the same
        comparisons (NaN included: max keeps the first NaN and skips later ones), only the
        sign of a zero may differ, which no use of a norm sees; no builtin calls."""
        v = names[0]
        L(f"{target} = {v} if {v} >= 0.0 else -{v}")
        for v in names[1:]:
            L(f"{pre}a = {v} if {v} >= 0.0 else -{v}")
            L(f"if {pre}a > {target}:")
            L(f"{target} = {pre}a", P.indent + 1)

    L = P.line
    cur = [P.fmt(gen.Y[e]) for e in elems]
    L(f"if {pre}nh >= 2:")
    L(f"{tup(Z)} = {tup([f'2.0 * {pre}n{i} - {pre}o{i}' for i in range(n)])}", P.indent + 1)
    L("else:")
    L(f"{tup(Z)} = {tup(cur)}", P.indent + 1)
    # the loop's pass, captured: what does not depend on z is hoisted
    gen.regions += 1
    rid = gen.regions
    P.region, P.capture = rid, []
    zsym = [gen.sym(z, rid) for z in Z]

    def set_torn(j: int) -> None:
        b, o, size = loop.torn[j]
        a = sum(s for _, _, s in loop.torn[:j])
        for k in range(size):
            gen.Y[(b, o, k)] = zsym[a + k]
        gen.route(b, o)

    for j in range(len(loop.torn)):
        set_torn(j)
    for b, pins in loop.sequence:
        gen.emit_output(b, t, gen.pass_phase)
        for j in pins:
            set_torn(j)
    g = [P.fmt(gen.Y[e]) for e in elems]
    captured = P.capture
    P.region, P.capture = 0, None
    base = P.indent
    for st in captured:
        if st.region < rid:
            P.items.append((base, st))
    # what the residual does not need (values only recorded) is computed once, after
    # the iteration, from its final values
    body = [st for st in captured if st.region >= rid]
    need = set(NAME_RE.findall(" ".join(g)))
    inside = []
    for st in reversed(body):
        if not st.pure or st.fallible or any(nm in need for nm in st.targets):
            inside.append(st)
            need.update(NAME_RE.findall(st.text))
    inside.reverse()
    keep = set(map(id, inside))
    after = [st for st in body if id(st) not in keep]
    tol, maxit = cfg.tolerance, cfg.max_iterations
    L(f"{pre}it = 0")
    L(f"{pre}last = _inf")
    L(f"{pre}prev = False")
    L(f"{pre}col = -1")
    L("while True:")
    P.indent = base + 1
    for st in inside:
        P.items.append((base + 1, st))
    for i in range(n):
        L(f"{R[i]} = {g[i]} - {Z[i]}")
    L(f"{pre}nev += 1")
    L(f"if {pre}col >= 0:")
    P.indent = base + 2
    # engine.linalg.fd_column: where G did not move at all, the column of -I exactly
    L(f"if {' and '.join(f'{g[i]} == {pre}gb{i}' for i in range(n))}:")
    unit = ", ".join(f"-1.0 if {pre}col == {i} else 0.0" for i in range(n))
    L(f"{pre}cols.append(({unit},))", base + 3)
    L("else:")
    col = ", ".join(f"({R[i]} - {pre}rb{i}) / {pre}dzj" for i in range(n))
    L(f"{pre}cols.append(({col},))", base + 3)
    L(f"{pre}col += 1")
    L(f"if {pre}col < {n}:")
    zb = [f"{pre}zb{i}" for i in range(n)]
    L(f"{pre}zl = [{', '.join(zb)}]", base + 3)
    L(f"{pre}dzj = 1e-07 * max(1.0, abs({pre}zl[{pre}col]))", base + 3)
    L(f"{pre}zl[{pre}col] += {pre}dzj", base + 3)
    L(f"{tup(Z)} = {pre}zl", base + 3)
    L("continue", base + 3)
    L(f"{pre}Ji = _solve_inverse([list(_row) for _row in zip(*{pre}cols)])")
    L(f"{pre}njac += 1")
    L(f"if {pre}Ji is None:")
    L(f"{pre}hasJ = False", base + 3)  # the interpreter keeps no Jacobian either
    L(f"_loop_singular({li}, t, {pre}normb, {pre}it)", base + 3)
    L(f"{', '.join('(' + tup(row) + ')' for row in J)}, = {pre}Ji")
    L(f"{pre}hasJ = True")
    L(f"{pre}col = -1")
    L(f"{tup(Z)} = {tup(zb)}")
    L(f"{tup(R)} = {tup([f'{pre}rb{i}' for i in range(n)])}")
    L(f"{pre}norm = {pre}normb")
    P.indent = base + 1
    L("else:")
    P.indent = base + 2
    L(f"{pre}it += 1")
    max_abs(f"{pre}norm", R)
    max_abs(f"{pre}zmax", Z)
    L(f"if {pre}norm <= {tol!r} * (1.0 + {pre}zmax):")
    L("break", base + 3)
    L(f"if not isfinite({pre}norm):")
    L(f"_loop_fail({li}, t, {pre}norm)", base + 3)
    if cfg.method == "fixed_point":
        w = cfg.relaxation
        L(f"{tup(Z)} = {tup([f'{Z[i]} + {w!r} * {R[i]}' for i in range(n)])}")
        L(f"if {pre}it >= {maxit}:")
        L(f"_loop_fail({li}, t, {pre}norm)", base + 3)
        L("continue")
    else:
        L(f"if not {pre}hasJ or {pre}norm > 0.5 * {pre}last:")
        P.indent = base + 3
        L(f"{tup(zb)} = {tup(Z)}")
        L(f"{', '.join(f'{pre}rb{i}' for i in range(n))}, = {rs},")
        L(f"{pre}normb = {pre}norm")
        L(f"{tup([f'{pre}gb{i}' for i in range(n)])} = {tup(g)}")
        L(f"{pre}cols = []")
        L(f"{pre}col = 0")
        L(f"{pre}dzj = 1e-07 * max(1.0, abs({Z[0]}))")
        L(f"{Z[0]} = {Z[0]} + {pre}dzj")
        L("continue")
        P.indent = base + 2
        L(f"if {pre}prev:")
        P.indent = base + 3
        # Broyden's good update, the interpreter's arithmetic (engine.linalg.broyden_update)
        for i in range(n):
            L(f"{pre}e{i} = {R[i]} - {pre}pr{i}")
        for i in range(n):
            L(f"{pre}u{i} = {dot(J[i], [f'{pre}e{j}' for j in range(n)])}")
        for j in range(n):
            L(f"{pre}w{j} = {dot([f'{pre}pd{i}' for i in range(n)], [r[j] for r in J])}")
        pd = [f"{pre}pd{i}" for i in range(n)]
        L(f"{pre}den = {dot(pd, [f'{pre}u{i}' for i in range(n)])}")
        L(f"if not ({pre}den == 0.0 or not isfinite({pre}den)):")
        for i in range(n):
            L(f"{pre}q = ({pre}pd{i} - {pre}u{i}) / {pre}den", base + 4)
            row = tup([f"{J[i][j]} + {pre}q * {pre}w{j}" for j in range(n)])
            L(f"{tup(J[i])} = {row}", base + 4)
    P.indent = base + 1
    L(f"{pre}last = {pre}norm")
    L(f"{', '.join(f'{pre}pr{i}' for i in range(n))}, = {rs},")
    for i in range(n):
        L(f"{pre}pd{i} = -({dot(J[i], R)})")
    L(f"{pre}prev = True")
    # engine.linalg.newton_point: with Ji exactly -I, G(z) itself
    minus_i = [f"{J[i][k]} == {-1.0 if i == k else 0.0!r}" for i in range(n) for k in range(n)]
    L(f"if {' and '.join(minus_i)}:")
    L(f"{tup(Z)} = {tup(g)}", base + 2)
    L("else:")
    L(f"{tup(Z)} = {tup([f'{Z[i]} + {pre}pd{i}' for i in range(n)])}", base + 2)
    L(f"if {pre}it >= {maxit}:")
    L(f"_loop_fail({li}, t, {pre}norm)", base + 2)
    P.indent = base
    o = [f"{pre}o{i}" for i in range(n)]
    nn = [f"{pre}n{i}" for i in range(n)]
    L(f"{tup(o)} = {tup(nn)}")
    L(f"{tup(nn)} = {tup(Z)}")
    L(f"{pre}nh += 1")
    for st in after:
        P.items.append((base, st))
    # the loop's variables are the same names at every emission of the loop (monolithic
    # coupling solves it at each RK stage): what depends on them is not shared with a later one
    for text in [k for k, v in P.cse.items() if _region(v) >= rid]:
        del P.cse[text]


def _region(v) -> int:
    """The region of a value the tracer shares (a symbol, or the symbols of a call)."""
    if isinstance(v, list | tuple):
        return max((e.region for e in v), default=0)
    return v.region


def emit_loop_state_load(P, loops) -> None:
    """Before the run loop: each loop's history (the last two solutions), statistics and
    Jacobian inverse read from its :class:`cosim.engine.loop_solver.LoopSolver` (``_LOOPS``)."""
    L = P.line
    for li, lp in enumerate(loops):
        n = sum(s for _, _, s in lp.torn)
        pre = f"L{li}_"
        L(f"{pre}nh = len(_LOOPS[{li}].history)")
        L(f"{pre}nev = _LOOPS[{li}].evaluations")
        L(f"{pre}njac = _LOOPS[{li}].jacobians")
        L(f"if {pre}nh >= 2:")
        L(f"({', '.join(f'{pre}o{i}' for i in range(n))},) = _LOOPS[{li}].history[-2]", 2)
        L(f"({', '.join(f'{pre}n{i}' for i in range(n))},) = _LOOPS[{li}].history[-1]", 2)
        L("else:")
        L(
            " = ".join(
                [*(f"{pre}o{i}" for i in range(n)), *(f"{pre}n{i}" for i in range(n)), "0.0"]
            ),
            2,
        )
        L(f"{pre}hasJ = _LOOPS[{li}].jac_inv is not None")
        L(f"if {pre}hasJ:")
        L(
            ", ".join("(" + ", ".join(f"{pre}j{i}_{j}" for j in range(n)) + ",)" for i in range(n))
            + f", = _LOOPS[{li}].jac_inv",
            2,
        )
        L("else:")
        L(" = ".join([*(f"{pre}j{i}_{j}" for i in range(n) for j in range(n)), "0.0"]), 2)
        L(
            " = ".join(
                [*(f"{pre}pr{i}" for i in range(n)), *(f"{pre}pd{i}" for i in range(n)), "0.0"]
            )
        )


def emit_loop_state_store(P, loops) -> None:
    """In the run's ``finally``: what :func:`emit_loop_state_load` read, written back."""
    L = P.line
    for li, lp in enumerate(loops):
        n = sum(s for _, _, s in lp.torn)
        pre = f"L{li}_"
        L(f"_LOOPS[{li}].evaluations = {pre}nev", 2)
        L(f"_LOOPS[{li}].jacobians = {pre}njac", 2)
        L(f"if {pre}hasJ:", 2)
        L(
            f"_LOOPS[{li}].jac_inv = ["
            + ", ".join("[" + ", ".join(f"{pre}j{i}_{j}" for j in range(n)) + "]" for i in range(n))
            + "]",
            3,
        )
        L(f"if {pre}nh >= 2:", 2)
        L(
            f"_LOOPS[{li}].history = [[{', '.join(f'{pre}o{i}' for i in range(n))}], "
            f"[{', '.join(f'{pre}n{i}' for i in range(n))}]]",
            3,
        )
        L(f"elif {pre}nh == 1:", 2)
        L(f"_LOOPS[{li}].history = [[{', '.join(f'{pre}n{i}' for i in range(n))}]]", 3)
