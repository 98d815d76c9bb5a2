"""The hand-written loops of :mod:`bench_paper`: the paper's noisy scenario
(``benchmarks/paper_noise.yaml``) in plain Python floats, one function per coupling, written the
way one would write a fast simulation of this one model by hand: one function, the states in
local variables, every block's equations inlined, what depends on the states only computed
once per evaluation, the 4 x 4 inverse Jacobian and its Broyden update unrolled in locals.

"The same equations" includes the same numerical method as the engine
(cosim/engine/master.py, cosim/engine/coupling.py), so that a loop and the engine agree bit for
bit (:mod:`bench_paper` checks metrics, trajectories and loop statistics):

* the algebraic loop is torn at the engine's outputs ``environment.tau`` and ``master.qdd``
  (4 unknowns ``z``); one evaluation ``G(z)`` is a pass through the loop's blocks in the engine's
  order with those two outputs set to ``z``, ending with the environment and the master robot,
  whose new values are ``G(z)``;
* it is solved by Newton iteration on ``r = G(z) - z``: a finite-difference inverse Jacobian
  (4 extra evaluations) built when there is none or the residual did not at least halve,
  otherwise reused with Broyden's "good" update after each step ``dz = -Ji r``; the start
  value extrapolated from the last two solutions (for the first two solves: the torn outputs'
  current values); tolerance ``max|r| <= 1e-10 (1 + max|z|)``; the inverse Jacobian and the
  history carry over from one solve to the next;
* :func:`hand_written` (``coupling: cosimulation``): one solve per communication point, then
  Gauss-Seidel stepping in the engine's order: master and slave robots by RK4 with their inputs
  held, their q, qd passed on at ``t + h`` (their accelerations, inside the algebraic loop, keep
  the loop's solution at ``t_k``), the noise samples drawn, and the two adaptive controllers,
  whose derivatives depend on their inputs alone, by the exact step ``x + h f(u)`` with the
  robots' values at ``t + h``;
* :func:`hand_written_monolithic` (``coupling: monolithic``): the robots and controllers (the
  engine's joined blocks) advance together by one RK4 step; each of its four stages is an
  evaluation of the diagram at the stage's time with the stage's states (the first: the output
  pass of ``t_k``), the loop solved there (four solves per step, each advancing the history),
  then the four derivatives in the engine's order (master, slave, master_ctrl, slave_ctrl) from
  the inputs that pass left; the noise blocks take their sample at ``t_k`` and their outputs
  keep the sample of ``t_(k-1)`` over the stages.

The arithmetic is kept in the blocks' order (and rewritten only by exact identities such as
``x - (-y) == x + y`` or ``x + 0.0 * y == x``), so the results agree with the engine's bit for
bit; what a hand-written loop saves is the per-block overhead (calls, tuples, routing) and
repeated work. It records only the signals the metrics use (the engine records all 61 outputs,
as the scenario asks). Bit-for-bit agreement assumes CPython <= 3.11 ``sum()`` (plain
left-to-right addition; 3.12 compensates float sums, which the engine's ``sum`` calls would
then do and these inlined sums not).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

from blocks.discrete import splitmix64
from cosim.engine import coupling
from cosim.engine.master import Master
from cosim.engine.schedule import Loop

SCENARIO = Path(__file__).resolve().parent / "paper_noise.yaml"

# The model's values (paper_noise.yaml: proposed.yaml and fragments/force_noise.yaml of
# scenarios/paper, pinned); _check_scenario compares them with the validated diagram so that an
# edited scenario fails loudly instead of silently comparing different models.
ALPHA = (0.06256, 0.00289, 0.04194)  # both robots, kg m^2
Q_M0, Q_S0 = (0.5, 1.5), (1.0, 1.0)  # initial joint positions (rad); velocities 0
OPERATOR = {"m": (0.2, 0.2), "b": (50.0, 50.0), "k": (1000.0, 1000.0), "x_rest": (0.5, 1.5)}
ENVIRONMENT = {"m": (0.1, 0.1), "b": (20.0, 20.0), "k": (1000.0, 1000.0), "x_rest": (1.0, 1.0)}
K_M, GAMMA_M, THETA_M0 = 0.01, 0.1, (0.03128, 0.001445, 0.02097)  # Lambda_m = 1, C2 = 1
K_S, K_S_STAR, GAMMA_S, ETA, EPS, M_HAT0 = 10.0, 10.0, 10.0, 5.0, 0.1, 0.5  # C3 = 1
B_R, B_L = 15.0, -15.0  # dead-zone break-points, slopes 1
SIGMA, SEED_H, SEED_E = 0.1, 1, 2  # force-sensor noise, sample time = h
# The engine's compiled structure that the hand-written loops mirror
# (cosim.engine.schedule.compile_diagram).
SCHEDULE = ["master", "slave", "tau_e_star", "tau_h_star", "<loop>", "master_ctrl", "slave_ctrl"]
TORN = [("environment", "tau", 2), ("master", "qdd", 2)]  # (block, output, size)
SEQUENCE = [
    ("operator", []),
    ("slave_ctrl", []),
    ("deadzone", []),
    ("tau_e_sensor", []),
    ("C5", []),
    ("tau_h_sensor", []),
    ("C2", []),
    ("C3", []),
    ("C6", []),
    ("slave_torque", []),
    ("slave", []),
    ("master_ctrl", []),
    ("master_torque", []),
    ("environment", []),
    ("master", []),
]  # (block, torn outputs pinned after it)
GS_ORDER = [
    ("tau_h_sensor", True, False, None),  # sampled blocks step first, on the inputs of t_k
    ("tau_e_sensor", True, False, None),
    ("master", True, True, ("q", "qd")),
    ("slave", True, True, ("q", "qd")),
    ("slave_ctrl", True, False, None),
    ("master_ctrl", True, False, None),
]
# (block, steps, re-evaluated at t + h, the outputs passed on: None = all; a loop member passes
# on only its state-only outputs, its accelerations keep the loop's solution at t_k)
EXACT_STEP = {"master": False, "slave": False, "master_ctrl": True, "slave_ctrl": True}
# coupling: monolithic (cosim.engine.coupling.plan): the joined blocks in the order of their
# derivatives, the sampled ones, and the stages' output pass (SCHEDULE: no block is held)
JOINED = ["master", "slave", "master_ctrl", "slave_ctrl"]
SAMPLED = ["tau_h_sensor", "tau_e_sensor"]


def _check_scenario(dg) -> None:
    """Fail if the diagram is not the model :func:`hand_written` and
    :func:`hand_written_monolithic` implement (under either coupling)."""
    blocks = {*SCHEDULE, *(b for b, _ in SEQUENCE)} - {"<loop>"}
    if set(dg.nodes) != blocks:
        raise SystemExit(
            f"the scenario is not the model the hand-written loops implement: blocks "
            f"{sorted(dg.nodes)}, expected {sorted(blocks)}"
        )
    P = {n: nd.params for n, nd in dg.nodes.items()}
    x0 = {n: nd.x0 for n, nd in dg.nodes.items()}
    s = dg.scenario.solver
    checks = [
        (s.step, 0.001),
        (s.stop, 20.0),
        (s.start, 0.0),
        (s.algorithm, "gauss-seidel"),
        (s.loops.mode, "iterate"),
        (s.loops.method, "newton"),
        (s.loops.tolerance, 1e-10),
        (s.loops.max_iterations, 50),
        (s.record_every, 1),
        (P["tau_h_star"].expr, ("sin(t)", "sin(t)")),
        (P["tau_e_star"].value, (0.0, 0.0)),
    ]
    for r, q0, sign in (("master", Q_M0, 1.0), ("slave", Q_S0, -1.0)):
        p = P[r]
        checks += [
            ((p.alpha1, p.alpha2, p.alpha3), ALPHA),
            (p.b, (0.0, 0.0)),
            (p.ext_sign, sign),
            (p.coriolis, "derived"),
            (p.substeps, 1),
            (x0[r], [*q0, 0.0, 0.0]),
        ]
    for b, vals, role in (
        ("operator", OPERATOR, "operator"),
        ("environment", ENVIRONMENT, "environment"),
    ):
        checks += [(getattr(P[b], k), v) for k, v in vals.items()]
        checks += [(P[b].role, role), (P[b].mass_term, "acceleration")]
    pm, ps = P["master_ctrl"], P["slave_ctrl"]
    checks += [
        (pm.K_m, (K_M,) * 2),
        (pm.Gamma_m, (GAMMA_M,) * 3),
        (pm.Lambda_m, (1.0, 1.0)),
        (pm.C2, 1.0),
        (pm.adaptation_regressor, "Y_mr"),
        (pm.coriolis, "derived"),
        (pm.substeps, 1),
        (x0["master_ctrl"], list(THETA_M0)),
        (ps.K_s, (K_S,) * 2),
        (ps.K_s_star, (K_S_STAR,) * 2),
        (ps.Gamma_s, (GAMMA_S,) * 3),
        (ps.eta, ETA),
        (ps.eps, EPS),
        (ps.E_s_term, "printed"),
        (ps.coriolis, "derived"),
        (ps.Lambda_ts, ((1.0, 1.0, 1.0, 0.0), (1.0, 1.0, 0.0, 1.0))),
        (ps.Lambda_s, ((0.0, 0.0, 1.0, 1.0), (0.0, 0.0, 1.0, 1.0))),
        (ps.substeps, 1),
        (x0["slave_ctrl"], [th / M_HAT0 for th in THETA_M0] + [1.0 / M_HAT0]),
        (P["deadzone"].m_r, (1.0, 1.0)),
        (P["deadzone"].m_l, (1.0, 1.0)),
        (P["deadzone"].b_r, (B_R,) * 2),
        (P["deadzone"].b_l, (B_L,) * 2),
        (P["C2"].C, (1.0, 1.0)),
        (P["C3"].C, (1.0, 1.0)),
        (P["C6"].gain, (-1.0, -1.0)),
        (P["C5"].gain, (1.0, 1.0)),
        (P["master_torque"].signs, "+++"),
        (P["slave_torque"].signs, "+++"),
    ]
    for b, seed in (("tau_h_sensor", SEED_H), ("tau_e_sensor", SEED_E)):
        checks += [
            (P[b].sigma, (SIGMA, SIGMA)),
            (P[b].mean, (0.0, 0.0)),
            (P[b].seed, seed),
            (P[b].sample_time, 0.001),
        ]
    bad = [(got, want) for got, want in checks if got != want]
    # the engine's compiled structure: schedule, tear, loop pass, Gauss-Seidel order, steps
    c = Master(dg).c
    loops = [it for it in c.schedule if isinstance(it, Loop)]
    sched = ["<loop>" if isinstance(it, Loop) else c.names[it] for it in c.schedule]
    lp = loops[0] if len(loops) == 1 else Loop([], [], [])
    torn = [(c.names[b], c.blocks[b].outputs[o].name, n) for b, o, n in lp.torn]
    seq = [(c.names[b], list(pins)) for b, pins in lp.sequence]
    gs = [
        (
            c.names[b],
            st,
            re,
            None if part is None else tuple(c.blocks[b].outputs[o].name for o in part[0]),
        )
        for b, st, re, part in c.gs_order
    ]
    exact = {n: c.blocks[c.names.index(n)].derivative_of_inputs_only for n in EXACT_STEP}
    mono = coupling.plan(c.blocks, c.params, c.stepping, c.schedule)
    plan = (
        [c.names[b] for b in mono.joined],
        [c.names[b] for b in mono.sampled],
        sorted(c.names[b] for b in mono.held),
        ["<loop>" if isinstance(it, Loop) else c.names[it] for it in mono.stage_schedule],
        mono.substeps,
    )
    if (
        bad
        or len(loops) != 1
        or sched != SCHEDULE
        or torn != TORN
        or seq != SEQUENCE
        or gs != GS_ORDER
        or exact != EXACT_STEP
        or plan != (JOINED, SAMPLED, [], SCHEDULE, 1)
    ):
        raise SystemExit(
            f"the scenario is not the model the hand-written loops implement: {bad} "
            f"schedule={sched} torn={torn} sequence={seq} gs_order={gs} "
            f"exact_step={exact} monolithic plan={plan}"
        )


def _inverse(J: list[list[float]]) -> list[list[float]]:
    """Inverse by Gauss-Jordan with partial pivoting (the same arithmetic as the engine's)."""
    n = len(J)
    A = [row[:] + [1.0 if i == j else 0.0 for j in range(n)] for i, row in enumerate(J)]
    scale = max(abs(v) for row in J for v in row) or 1.0
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(A[r][c]))
        if abs(A[p][c]) <= 1e-14 * scale:
            raise ArithmeticError("singular loop Jacobian")
        A[c], A[p] = A[p], A[c]
        piv = A[c][c]
        A[c] = [v / piv for v in A[c]]
        Ac = A[c]
        for r in range(n):
            if r != c and A[r][c] != 0.0:
                f = A[r][c]
                A[r] = [a - f * b for a, b in zip(A[r], Ac)]
    return [row[n:] for row in A]


def _noise_fn():
    """(noise, seed hash of tau_h_sensor, of tau_e_sensor): ``noise(seed_hash, index)`` is
    blocks.discrete.noise_values for elements 0, 1 (mean 0, splitmix64 inlined)."""
    sqrt, log, cos = math.sqrt, math.log, math.cos
    mask = (1 << 64) - 1
    two_m53, two_pi = 2.0**-53, 2.0 * math.pi
    seed_h, seed_e = splitmix64(SEED_H & mask), splitmix64(SEED_E & mask)

    def noise(seed_hash: int, index: int) -> tuple[float, float]:
        """blocks.discrete.standard_normal for elements 0, 1, times sigma (splitmix64
        inlined)."""
        x = ((seed_hash ^ (index & mask)) + 0x9E3779B97F4A7C15) & mask
        x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & mask
        x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & mask
        hi = x ^ (x >> 31)
        out = []
        for i in (0, 1):
            x = ((hi ^ i) + 0x9E3779B97F4A7C15) & mask
            x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & mask
            x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & mask
            hh = x ^ (x >> 31)
            x = (hh + 0x9E3779B97F4A7C15) & mask
            x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & mask
            x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & mask
            u1 = ((hh >> 11) + 1) * two_m53
            u2 = ((x ^ (x >> 31)) >> 11) * two_m53
            out.append(SIGMA * (sqrt(-2.0 * log(u1)) * cos(two_pi * u2)))
        return out[0], out[1]

    return noise, seed_h, seed_e


def hand_written(
    h: float = 0.001, stop: float = 20.0, tol: float = 1e-10, max_iterations: int = 50
) -> tuple[float, list[tuple], int, int]:
    """Simulate the scenario under ``coupling: cosimulation``; returns (wall s of the loop,
    recorded rows ``(t, q_m1, q_m2, q_s1, q_s2, tau_h1, tau_h2, tau_e1, tau_e2)``, loop
    evaluations, Jacobians)."""
    sin, cos, isfinite = math.sin, math.cos, math.isfinite
    a1, a2, a3 = ALPHA
    g = 0.5 * a2
    a1a3 = a1 * a3
    mh0, mh1 = OPERATOR["m"]
    bh0, bh1 = OPERATOR["b"]
    kh0, kh1 = OPERATOR["k"]
    xh0, xh1 = OPERATOR["x_rest"]
    me0, me1 = ENVIRONMENT["m"]
    be0, be1 = ENVIRONMENT["b"]
    ke0, ke1 = ENVIRONMENT["k"]
    xe0, xe1 = ENVIRONMENT["x_rest"]
    nKm, nGm = -K_M, -GAMMA_M
    nKs, nGs, nEta, eps = -K_S, -GAMMA_S, -ETA, EPS
    n_steps = round(stop / h)
    half, sixth = 0.5 * h, h / 6.0  # RK4 with one substep
    noise, seed_h, seed_e = _noise_fn()

    # states: robots (q, qd), controllers' estimates, held noise samples
    mq1, mq2 = Q_M0
    mv1 = mv2 = 0.0
    sq1, sq2 = Q_S0
    sv1 = sv2 = 0.0
    thm0, thm1, thm2 = THETA_M0
    ths1 = THETA_M0[1] / M_HAT0  # theta_hat_s[0] and [2] have zero derivative (Y_s columns 0)
    phi = 1.0 / M_HAT0
    wh0, wh1 = noise(seed_h, -1)
    we0, we1 = noise(seed_e, -1)

    # the loop: unknowns z = (environment.tau, master.qdd), residual q = G(z) - z; the last
    # two solutions (o*: older, n*: newer); the inverse Jacobian j.. (kept across steps)
    o0 = o1 = o2 = o3 = n0 = n1 = n2 = n3 = 0.0
    have_J = False
    j00 = j01 = j02 = j03 = j10 = j11 = j12 = j13 = 0.0
    j20 = j21 = j22 = j23 = j30 = j31 = j32 = j33 = 0.0
    zb: tuple = ()  # Jacobian: base point, its residual and norm, columns, perturbation
    rb: tuple = ()
    cols: list[tuple] = []
    normb = dzj = 0.0
    pq0 = pq1 = pq2 = pq3 = pd0 = pd1 = pd2 = pd3 = 0.0  # last step's residual and dz
    n_eval = n_jac = 0
    rec: list[tuple] = []
    append = rec.append
    # the robots' held inputs tau + ext_sign tau_ext (the engine's defaults before t_0), the
    # last pass's master torque and environment.tau (the start value at t_1)
    Fm1 = Fm2 = Fs1 = Fs2 = 0.0
    mt0 = mt1 = te0 = te1 = 0.0
    Lm1 = Lm2 = Ls1 = Ls2 = 0.0  # the robots' accelerations of the last loop solution
    k = 0
    wall0 = time.perf_counter()
    while True:
        t = k * h
        # ---- what depends on the states only (at t_k) ----
        dm = mq1 - mq2
        sm = sin(dm)
        cm = cos(dm)
        gsm, gcm = g * sm, g * cm
        detm = a1a3 - gsm * gsm  # det M_m
        cm1 = (gcm * mv2) * mv2  # C_m qd_m, row 1 (derived C: C12 qd2)
        cm2 = (gcm * mv1) * mv1  # minus row 2 (C21 qd1 = -g c qd1 qd1)
        ds = sq1 - sq2
        ss = sin(ds)
        cs = cos(ds)
        gss, gcs = g * ss, g * cs
        dets = a1a3 - gss * gss
        cs1 = (gcs * sv2) * sv2
        cs2 = (gcs * sv1) * sv1
        # slave controller (14), Y_s; master controller (8)
        dx0, dx1, dx2, dx3 = sq1 - mq1, sq2 - mq2, sv1 - mv1, sv2 - mv2
        dx01 = dx0 + dx1
        s_s0 = dx01 + dx2  # Lambda_ts dx_s
        s_s1 = dx01 + dx3
        Lsdx = dx2 + dx3  # Lambda_s dx_s (both rows)
        y12s = 0.5 * ((cs * sv2) * sv2)  # Y_s(q_s, qd_s), alpha2 column
        y22s = -0.5 * ((cs * sv1) * sv1)
        qdmr1 = sv1 - (mq1 - sq1)  # qd_mr
        qdmr2 = sv2 - (mq2 - sq2)
        s_m0 = mv1 - qdmr1  # s_m = qd_m - qd_mr
        s_m1 = mv2 - qdmr2
        dv1, dv2 = mv1 - sv1, mv2 - sv2  # qdd_mr = qdd_s - dv
        P1 = (cm * mv2) * qdmr2  # Y_mr: c qd_m2 qd_mr2
        P2 = (cm * mv1) * qdmr1
        # the operator's and environment's state parts; tau_h* = sin(t)
        tau_h_star = sin(t)
        bvh0, bvh1 = bh0 * mv1, bh1 * mv2
        kqh0, kqh1 = kh0 * (mq1 - xh0), kh1 * (mq2 - xh1)
        bve0, bve1 = be0 * sv1, be1 * sv2
        kqe0, kqe1 = ke0 * (sq1 - xe0), ke1 * (sq2 - xe1)

        if k > 0:
            # ---- finish the Gauss-Seidel step t_(k-1) -> t_k ----
            # the robots' accelerations: the loop's solution at t_(k-1) (the sweep passes on
            # only their q, qd at t_k)
            qddm1, qddm2, qdds1, qdds2 = Lm1, Lm2, Ls1, Ls2
            # slave controller (21), (22): exact step x + h f(u)
            se0 = s_s0 - eps if s_s0 > eps else (s_s0 + eps if s_s0 < -eps else 0.0)
            se1 = s_s1 - eps if s_s1 > eps else (s_s1 + eps if s_s1 < -eps else 0.0)
            ths1 = ths1 + h * (nGs * (y12s * se0 + y22s * se1))
            phi = phi + h * (nEta * ((qddm1 - Lsdx) * se0 + (qddm2 - Lsdx) * se1))
            # noise samples at t_(k-1), index k - 1
            we0, we1 = noise(seed_e, k - 1)
            wh0, wh1 = noise(seed_h, k - 1)
            # master controller (12) with Y_mr: exact step
            qddmr1 = qdds1 - dv1
            qddmr2 = qdds2 - dv2
            y12 = 0.5 * (P1 - sm * qddmr2)
            y22 = -0.5 * (P2 + sm * qddmr1)
            thm0 = thm0 + h * (nGm * (qddmr1 * s_m0))
            thm1 = thm1 + h * (nGm * (y12 * s_m0 + y22 * s_m1))
            thm2 = thm2 + h * (nGm * (qddmr2 * s_m1))

        # ---- the loop's start value ----
        if k >= 2:  # linear extrapolation of the last two solutions
            z0, z1, z2, z3 = 2.0 * n0 - o0, 2.0 * n1 - o1, 2.0 * n2 - o2, 2.0 * n3 - o3
        else:  # the torn outputs' current values: environment.tau of the last pass (0 before
            # t_0) and master.qdd of the output pass before the loop, with its inputs held
            r1, r2 = Fm1 - cm1, Fm2 + cm2
            z0, z1 = te0, te1
            z2 = (a3 * r1 + gsm * r2) / detm
            z3 = (gsm * r1 + a1 * r2) / detm

        # ---- the loop's constant parts at t_k ----
        A0 = nKs * s_s0  # -K_s s_s
        A1 = nKs * s_s1
        Ys0, Ys1 = y12s * ths1, y22s * ths1  # Y_s theta_hat_s
        B0 = K_S_STAR * (1.0 if s_s0 > eps else (-1.0 if s_s0 < -eps else s_s0 / eps))
        B1 = K_S_STAR * (1.0 if s_s1 > eps else (-1.0 if s_s1 < -eps else s_s1 / eps))
        Am0, Am1 = nKm * s_m0, nKm * s_m1  # -K_m s_m

        # ---- the algebraic loop: Newton / Broyden on z = (environment.tau, master.qdd) ----
        last = math.inf
        prev = False  # a step (pq, pd) to update the inverse Jacobian with
        it = 0
        col = -1  # >= 0: evaluating Jacobian column col
        while True:
            # operator: qdd = z2, z3
            th0 = tau_h_star - ((mh0 * z2 + bvh0) + kqh0)
            th1 = tau_h_star - ((mh1 * z3 + bvh1) + kqh1)
            # slave controller (20), dead-zone (3); force sensors; C5, C2, C3, C6; tau_s (19)
            v = ((A0 + phi * (z2 - Lsdx)) + Ys0) - B0
            dzv0 = v - B_R if v >= B_R else (v - B_L if v <= B_L else 0.0)
            v = ((A1 + phi * (z3 - Lsdx)) + Ys1) - B1
            dzv1 = v - B_R if v >= B_R else (v - B_L if v <= B_L else 0.0)
            ye0, ye1 = z0 + we0, z1 + we1  # tau_e = z0, z1
            yh0, yh1 = th0 + wh0, th1 + wh1
            c20, c21 = yh0 - ye0, yh1 - ye1  # C2 = C3 (tau_h - tau_e)
            st0 = (dzv0 + c20) + ye0
            st1 = (dzv1 + c21) + ye1
            # slave robot (2): tau = st, tau_e = z0, z1
            r1, r2 = (st0 - z0) - cs1, (st1 - z1) + cs2
            qdds1 = (a3 * r1 + gss * r2) / dets
            qdds2 = (gss * r1 + a1 * r2) / dets
            # master controller (11): -K_m s_m + Y_mr theta_hat_m, + C2 (..) - tau_h
            qddmr1 = qdds1 - dv1
            qddmr2 = qdds2 - dv2
            y12 = 0.5 * (P1 - sm * qddmr2)
            y22 = -0.5 * (P2 + sm * qddmr1)
            mt0 = ((Am0 + (qddmr1 * thm0 + y12 * thm1)) + c20) - yh0
            mt1 = ((Am1 + (y22 * thm1 + qddmr2 * thm2)) + c21) - yh1
            # environment, then the master robot (1): G(z)
            te0 = (me0 * qdds1 + bve0) + kqe0
            te1 = (me1 * qdds2 + bve1) + kqe1
            r1, r2 = (mt0 + th0) - cm1, (mt1 + th1) + cm2
            q0, q1 = te0 - z0, te1 - z1
            am1 = (a3 * r1 + gsm * r2) / detm
            am2 = (gsm * r1 + a1 * r2) / detm
            q2 = am1 - z2
            q3 = am2 - z3
            n_eval += 1
            if col >= 0:  # a Jacobian column
                cols.append(
                    ((q0 - rb[0]) / dzj, (q1 - rb[1]) / dzj, (q2 - rb[2]) / dzj, (q3 - rb[3]) / dzj)
                )
                col += 1
                if col < 4:
                    z0, z1, z2, z3 = zb
                    dzj = 1e-7 * max(1.0, abs(zb[col]))
                    if col == 1:
                        z1 += dzj
                    elif col == 2:
                        z2 += dzj
                    else:
                        z3 += dzj
                    continue
                (
                    (j00, j01, j02, j03),
                    (j10, j11, j12, j13),
                    (j20, j21, j22, j23),
                    (j30, j31, j32, j33),
                ) = _inverse([list(r) for r in zip(*cols)])
                have_J = True
                n_jac += 1
                col = -1
                z0, z1, z2, z3 = zb
                q0, q1, q2, q3 = rb
                norm = normb
            else:
                it += 1
                norm = max(abs(q0), abs(q1), abs(q2), abs(q3))
                if norm <= tol * (1.0 + max(abs(z0), abs(z1), abs(z2), abs(z3))):
                    break
                if not isfinite(norm) or it >= max_iterations:
                    raise ArithmeticError(f"loop did not converge at t={t}")
                if not have_J or norm > 0.5 * last:  # a fresh finite-difference Jacobian
                    zb, rb, normb, cols, col = (z0, z1, z2, z3), (q0, q1, q2, q3), norm, [], 0
                    dzj = 1e-7 * max(1.0, abs(z0))
                    z0 += dzj
                    continue
                if prev:  # Broyden's good update with the last step pd and dr = q - pq
                    e0, e1, e2, e3 = q0 - pq0, q1 - pq1, q2 - pq2, q3 - pq3
                    u0 = j00 * e0 + j01 * e1 + j02 * e2 + j03 * e3  # Ji dr
                    u1 = j10 * e0 + j11 * e1 + j12 * e2 + j13 * e3
                    u2 = j20 * e0 + j21 * e1 + j22 * e2 + j23 * e3
                    u3 = j30 * e0 + j31 * e1 + j32 * e2 + j33 * e3
                    den = pd0 * u0 + pd1 * u1 + pd2 * u2 + pd3 * u3
                    if den != 0.0 and isfinite(den):
                        w0 = pd0 * j00 + pd1 * j10 + pd2 * j20 + pd3 * j30  # dz' Ji
                        w1 = pd0 * j01 + pd1 * j11 + pd2 * j21 + pd3 * j31
                        w2 = pd0 * j02 + pd1 * j12 + pd2 * j22 + pd3 * j32
                        w3 = pd0 * j03 + pd1 * j13 + pd2 * j23 + pd3 * j33
                        u = (pd0 - u0) / den
                        j00, j01, j02, j03 = j00 + u * w0, j01 + u * w1, j02 + u * w2, j03 + u * w3
                        u = (pd1 - u1) / den
                        j10, j11, j12, j13 = j10 + u * w0, j11 + u * w1, j12 + u * w2, j13 + u * w3
                        u = (pd2 - u2) / den
                        j20, j21, j22, j23 = j20 + u * w0, j21 + u * w1, j22 + u * w2, j23 + u * w3
                        u = (pd3 - u3) / den
                        j30, j31, j32, j33 = j30 + u * w0, j31 + u * w1, j32 + u * w2, j33 + u * w3
            last = norm
            pq0, pq1, pq2, pq3 = q0, q1, q2, q3
            pd0 = -(j00 * q0 + j01 * q1 + j02 * q2 + j03 * q3)
            pd1 = -(j10 * q0 + j11 * q1 + j12 * q2 + j13 * q3)
            pd2 = -(j20 * q0 + j21 * q1 + j22 * q2 + j23 * q3)
            pd3 = -(j30 * q0 + j31 * q1 + j32 * q2 + j33 * q3)
            prev = True
            z0, z1, z2, z3 = z0 + pd0, z1 + pd1, z2 + pd2, z3 + pd3
        o0, o1, o2, o3 = n0, n1, n2, n3
        n0, n1, n2, n3 = z0, z1, z2, z3
        Lm1, Lm2, Ls1, Ls2 = am1, am2, qdds1, qdds2  # the robots' accelerations at t_k

        append((t, mq1, mq2, sq1, sq2, th0, th1, te0, te1))
        if k == n_steps:
            break

        # ---- Gauss-Seidel step: robots by RK4 with tau, tau_ext held ----
        Fm1, Fm2 = mt0 + th0, mt1 + th1  # tau_m + tau_h
        Fs1, Fs2 = st0 - te0, st1 - te1  # tau_s - tau_e (tau_e = G(z), routed last)
        p1, p2, pv1, pv2 = mq1, mq2, mv1, mv2
        oq1, oq2, ov1, ov2 = sq1, sq2, sv1, sv2
        m0 = m1 = m2 = m3 = s0 = s1 = s2 = s3 = 0.0  # RK4's k1 + 2 k2 + 2 k3 + k4
        for w, nxt in ((1.0, half), (2.0, half), (2.0, h), (1.0, 0.0)):
            d = p1 - p2
            gsn = g * sin(d)
            gcn = g * cos(d)
            r1, r2 = Fm1 - (gcn * pv2) * pv2, Fm2 + (gcn * pv1) * pv1
            det = a1a3 - gsn * gsn
            am1 = (a3 * r1 + gsn * r2) / det
            am2 = (gsn * r1 + a1 * r2) / det
            d = oq1 - oq2
            gsn = g * sin(d)
            gcn = g * cos(d)
            r1, r2 = Fs1 - (gcn * ov2) * ov2, Fs2 + (gcn * ov1) * ov1
            det = a1a3 - gsn * gsn
            as1 = (a3 * r1 + gsn * r2) / det
            as2 = (gsn * r1 + a1 * r2) / det
            m0 += w * pv1
            m1 += w * pv2
            m2 += w * am1
            m3 += w * am2
            s0 += w * ov1
            s1 += w * ov2
            s2 += w * as1
            s3 += w * as2
            if nxt:  # the next stage point, from the state at t_k
                p1, p2, pv1, pv2 = (
                    mq1 + nxt * pv1,
                    mq2 + nxt * pv2,
                    mv1 + nxt * am1,
                    mv2 + nxt * am2,
                )
                oq1, oq2, ov1, ov2 = (
                    sq1 + nxt * ov1,
                    sq2 + nxt * ov2,
                    sv1 + nxt * as1,
                    sv2 + nxt * as2,
                )
        mq1, mq2, mv1, mv2 = mq1 + sixth * m0, mq2 + sixth * m1, mv1 + sixth * m2, mv2 + sixth * m3
        sq1, sq2, sv1, sv2 = sq1 + sixth * s0, sq2 + sixth * s1, sv1 + sixth * s2, sv2 + sixth * s3
        k += 1
    wall = time.perf_counter() - wall0
    return wall, rec, n_eval, n_jac


def hand_written_monolithic(
    h: float = 0.001, stop: float = 20.0, tol: float = 1e-10, max_iterations: int = 50
) -> tuple[float, list[tuple], int, int]:
    """Simulate the scenario under ``coupling: monolithic``; returns what :func:`hand_written`
    returns.

    One RK4 step of the robots and controllers together per communication step; each of its
    four stages evaluates the diagram at the stage's time and states (stage 1: the output pass
    of ``t_k``, recorded), the algebraic loop solved there, then the four derivatives."""
    sin, cos, isfinite = math.sin, math.cos, math.isfinite
    a1, a2, a3 = ALPHA
    g = 0.5 * a2
    a1a3 = a1 * a3
    mh0, mh1 = OPERATOR["m"]
    bh0, bh1 = OPERATOR["b"]
    kh0, kh1 = OPERATOR["k"]
    xh0, xh1 = OPERATOR["x_rest"]
    me0, me1 = ENVIRONMENT["m"]
    be0, be1 = ENVIRONMENT["b"]
    ke0, ke1 = ENVIRONMENT["k"]
    xe0, xe1 = ENVIRONMENT["x_rest"]
    nKm, nGm = -K_M, -GAMMA_M
    nKs, nGs, nEta, eps = -K_S, -GAMMA_S, -ETA, EPS
    n_steps = round(stop / h)
    half, sixth = 0.5 * h, h / 6.0  # RK4 with one substep
    noise, seed_h, seed_e = _noise_fn()

    # the joined states at t_k: robots (q, qd), controllers' estimates (theta_hat_s[0], [2]
    # have zero derivative: Y_s columns 0); the noise samples held over the step
    mq1, mq2 = Q_M0
    mv1 = mv2 = 0.0
    sq1, sq2 = Q_S0
    sv1 = sv2 = 0.0
    thm0, thm1, thm2 = THETA_M0
    ths1 = THETA_M0[1] / M_HAT0
    phi = 1.0 / M_HAT0
    wh0, wh1 = noise(seed_h, -1)
    we0, we1 = noise(seed_e, -1)

    # the loop, as in hand_written; its history advances at every solve (4 per step)
    o0 = o1 = o2 = o3 = n0 = n1 = n2 = n3 = 0.0
    n_solved = 0
    have_J = False
    j00 = j01 = j02 = j03 = j10 = j11 = j12 = j13 = 0.0
    j20 = j21 = j22 = j23 = j30 = j31 = j32 = j33 = 0.0
    zb: tuple = ()
    rb: tuple = ()
    cols: list[tuple] = []
    normb = dzj = 0.0
    lq0 = lq1 = lq2 = lq3 = pd0 = pd1 = pd2 = pd3 = 0.0  # last residual, dz
    n_eval = n_jac = 0
    rec: list[tuple] = []
    append = rec.append
    # the last pass's master torque, operator and environment torques (0 before t_0): the
    # master's held inputs and environment.tau, the start value of the first two solves
    mt0 = mt1 = th0 = th1 = te0 = te1 = 0.0
    k = 0
    wall0 = time.perf_counter()
    while True:
        t = k * h
        if k > 0:  # the noise blocks sampled at t_(k-1): index k - 1, held over this step
            wh0, wh1 = noise(seed_h, k - 1)
            we0, we1 = noise(seed_e, k - 1)
        # the stage's states (stage 1: those of t_k) and time
        pq1, pq2, pv1, pv2 = mq1, mq2, mv1, mv2
        oq1, oq2, ov1, ov2 = sq1, sq2, sv1, sv2
        Tm0, Tm1, Tm2, Ts1, Ph = thm0, thm1, thm2, ths1, phi
        ti = t
        for stage in range(4):
            # ---- what depends on the stage's states only ----
            dm = pq1 - pq2
            sm = sin(dm)
            cm = cos(dm)
            gsm, gcm = g * sm, g * cm
            detm = a1a3 - gsm * gsm
            cm1 = (gcm * pv2) * pv2
            cm2 = (gcm * pv1) * pv1
            ds = oq1 - oq2
            ss = sin(ds)
            cs = cos(ds)
            gss, gcs = g * ss, g * cs
            dets = a1a3 - gss * gss
            cs1 = (gcs * ov2) * ov2
            cs2 = (gcs * ov1) * ov1
            dx0, dx1, dx2, dx3 = oq1 - pq1, oq2 - pq2, ov1 - pv1, ov2 - pv2
            dx01 = dx0 + dx1
            s_s0 = dx01 + dx2
            s_s1 = dx01 + dx3
            Lsdx = dx2 + dx3
            y12s = 0.5 * ((cs * ov2) * ov2)
            y22s = -0.5 * ((cs * ov1) * ov1)
            qdmr1 = ov1 - (pq1 - oq1)
            qdmr2 = ov2 - (pq2 - oq2)
            s_m0 = pv1 - qdmr1
            s_m1 = pv2 - qdmr2
            dv1, dv2 = pv1 - ov1, pv2 - ov2
            P1 = (cm * pv2) * qdmr2
            P2 = (cm * pv1) * qdmr1
            tau_h_star = sin(ti)
            bvh0, bvh1 = bh0 * pv1, bh1 * pv2
            kqh0, kqh1 = kh0 * (pq1 - xh0), kh1 * (pq2 - xh1)
            bve0, bve1 = be0 * ov1, be1 * ov2
            kqe0, kqe1 = ke0 * (oq1 - xe0), ke1 * (oq2 - xe1)

            # ---- the loop's start value ----
            if n_solved >= 2:
                z0, z1, z2, z3 = 2.0 * n0 - o0, 2.0 * n1 - o1, 2.0 * n2 - o2, 2.0 * n3 - o3
            else:  # the torn outputs' current values: environment.tau of the last pass and
                # master.qdd of the stage's output pass, its inputs held from the last pass
                r1, r2 = (mt0 + th0) - cm1, (mt1 + th1) + cm2
                z0, z1 = te0, te1
                z2 = (a3 * r1 + gsm * r2) / detm
                z3 = (gsm * r1 + a1 * r2) / detm

            # ---- the loop's constant parts ----
            A0 = nKs * s_s0
            A1 = nKs * s_s1
            Ys0, Ys1 = y12s * Ts1, y22s * Ts1
            B0 = K_S_STAR * (1.0 if s_s0 > eps else (-1.0 if s_s0 < -eps else s_s0 / eps))
            B1 = K_S_STAR * (1.0 if s_s1 > eps else (-1.0 if s_s1 < -eps else s_s1 / eps))
            Am0, Am1 = nKm * s_m0, nKm * s_m1

            # ---- the algebraic loop (hand_written's iteration) ----
            last = math.inf
            prev = False
            it = 0
            col = -1
            while True:
                th0 = tau_h_star - ((mh0 * z2 + bvh0) + kqh0)
                th1 = tau_h_star - ((mh1 * z3 + bvh1) + kqh1)
                v = ((A0 + Ph * (z2 - Lsdx)) + Ys0) - B0
                dzv0 = v - B_R if v >= B_R else (v - B_L if v <= B_L else 0.0)
                v = ((A1 + Ph * (z3 - Lsdx)) + Ys1) - B1
                dzv1 = v - B_R if v >= B_R else (v - B_L if v <= B_L else 0.0)
                ye0, ye1 = z0 + we0, z1 + we1
                yh0, yh1 = th0 + wh0, th1 + wh1
                c20, c21 = yh0 - ye0, yh1 - ye1
                st0 = (dzv0 + c20) + ye0
                st1 = (dzv1 + c21) + ye1
                r1, r2 = (st0 - z0) - cs1, (st1 - z1) + cs2
                qdds1 = (a3 * r1 + gss * r2) / dets
                qdds2 = (gss * r1 + a1 * r2) / dets
                qddmr1 = qdds1 - dv1
                qddmr2 = qdds2 - dv2
                y12 = 0.5 * (P1 - sm * qddmr2)
                y22 = -0.5 * (P2 + sm * qddmr1)
                mt0 = ((Am0 + (qddmr1 * Tm0 + y12 * Tm1)) + c20) - yh0
                mt1 = ((Am1 + (y22 * Tm1 + qddmr2 * Tm2)) + c21) - yh1
                te0 = (me0 * qdds1 + bve0) + kqe0
                te1 = (me1 * qdds2 + bve1) + kqe1
                r1, r2 = (mt0 + th0) - cm1, (mt1 + th1) + cm2
                q0, q1 = te0 - z0, te1 - z1
                am1 = (a3 * r1 + gsm * r2) / detm
                am2 = (gsm * r1 + a1 * r2) / detm
                q2 = am1 - z2
                q3 = am2 - z3
                n_eval += 1
                if col >= 0:
                    cols.append(
                        (
                            (q0 - rb[0]) / dzj,
                            (q1 - rb[1]) / dzj,
                            (q2 - rb[2]) / dzj,
                            (q3 - rb[3]) / dzj,
                        )
                    )
                    col += 1
                    if col < 4:
                        z0, z1, z2, z3 = zb
                        dzj = 1e-7 * max(1.0, abs(zb[col]))
                        if col == 1:
                            z1 += dzj
                        elif col == 2:
                            z2 += dzj
                        else:
                            z3 += dzj
                        continue
                    (
                        (j00, j01, j02, j03),
                        (j10, j11, j12, j13),
                        (j20, j21, j22, j23),
                        (j30, j31, j32, j33),
                    ) = _inverse([list(r) for r in zip(*cols)])
                    have_J = True
                    n_jac += 1
                    col = -1
                    z0, z1, z2, z3 = zb
                    q0, q1, q2, q3 = rb
                    norm = normb
                else:
                    it += 1
                    norm = max(abs(q0), abs(q1), abs(q2), abs(q3))
                    if norm <= tol * (1.0 + max(abs(z0), abs(z1), abs(z2), abs(z3))):
                        break
                    if not isfinite(norm) or it >= max_iterations:
                        raise ArithmeticError(f"loop did not converge at t={ti}")
                    if not have_J or norm > 0.5 * last:
                        zb, rb, normb, cols, col = (z0, z1, z2, z3), (q0, q1, q2, q3), norm, [], 0
                        dzj = 1e-7 * max(1.0, abs(z0))
                        z0 += dzj
                        continue
                    if prev:
                        e0, e1, e2, e3 = q0 - lq0, q1 - lq1, q2 - lq2, q3 - lq3
                        u0 = j00 * e0 + j01 * e1 + j02 * e2 + j03 * e3
                        u1 = j10 * e0 + j11 * e1 + j12 * e2 + j13 * e3
                        u2 = j20 * e0 + j21 * e1 + j22 * e2 + j23 * e3
                        u3 = j30 * e0 + j31 * e1 + j32 * e2 + j33 * e3
                        den = pd0 * u0 + pd1 * u1 + pd2 * u2 + pd3 * u3
                        if den != 0.0 and isfinite(den):
                            w0 = pd0 * j00 + pd1 * j10 + pd2 * j20 + pd3 * j30
                            w1 = pd0 * j01 + pd1 * j11 + pd2 * j21 + pd3 * j31
                            w2 = pd0 * j02 + pd1 * j12 + pd2 * j22 + pd3 * j32
                            w3 = pd0 * j03 + pd1 * j13 + pd2 * j23 + pd3 * j33
                            u = (pd0 - u0) / den
                            j00, j01, j02, j03 = (
                                j00 + u * w0,
                                j01 + u * w1,
                                j02 + u * w2,
                                j03 + u * w3,
                            )
                            u = (pd1 - u1) / den
                            j10, j11, j12, j13 = (
                                j10 + u * w0,
                                j11 + u * w1,
                                j12 + u * w2,
                                j13 + u * w3,
                            )
                            u = (pd2 - u2) / den
                            j20, j21, j22, j23 = (
                                j20 + u * w0,
                                j21 + u * w1,
                                j22 + u * w2,
                                j23 + u * w3,
                            )
                            u = (pd3 - u3) / den
                            j30, j31, j32, j33 = (
                                j30 + u * w0,
                                j31 + u * w1,
                                j32 + u * w2,
                                j33 + u * w3,
                            )
                last = norm
                lq0, lq1, lq2, lq3 = q0, q1, q2, q3
                pd0 = -(j00 * q0 + j01 * q1 + j02 * q2 + j03 * q3)
                pd1 = -(j10 * q0 + j11 * q1 + j12 * q2 + j13 * q3)
                pd2 = -(j20 * q0 + j21 * q1 + j22 * q2 + j23 * q3)
                pd3 = -(j30 * q0 + j31 * q1 + j32 * q2 + j33 * q3)
                prev = True
                z0, z1, z2, z3 = z0 + pd0, z1 + pd1, z2 + pd2, z3 + pd3
            o0, o1, o2, o3 = n0, n1, n2, n3
            n0, n1, n2, n3 = z0, z1, z2, z3
            n_solved += 1

            if stage == 0:  # the output pass of t_k
                append((t, mq1, mq2, sq1, sq2, th0, th1, te0, te1))
                if k == n_steps:
                    break

            # ---- the derivatives, in the engine's order ----
            # master robot: its qdd is the loop's last pass (the same inputs)
            # slave robot: tau_s of the pass, tau_e = G(z) (routed to it after its pass)
            r1, r2 = (st0 - te0) - cs1, (st1 - te1) + cs2
            as1 = (a3 * r1 + gss * r2) / dets
            as2 = (gss * r1 + a1 * r2) / dets
            # master controller (12) with Y_mr: the pass's qdd_s (hence qdd_mr, y12, y22)
            f0 = nGm * (qddmr1 * s_m0)
            f1 = nGm * (y12 * s_m0 + y22 * s_m1)
            f2 = nGm * (qddmr2 * s_m1)
            # slave controller (21), (22): qdd_m = G(z), the master's qdd of the pass
            se0 = s_s0 - eps if s_s0 > eps else (s_s0 + eps if s_s0 < -eps else 0.0)
            se1 = s_s1 - eps if s_s1 > eps else (s_s1 + eps if s_s1 < -eps else 0.0)
            f3 = nGs * (y12s * se0 + y22s * se1)
            f4 = nEta * ((am1 - Lsdx) * se0 + (am2 - Lsdx) * se1)

            # ---- RK4: k1 + 2 k2 + 2 k3 + k4 (in that order), the next stage's states ----
            if stage == 0:
                Mq1, Mq2, Mv1, Mv2 = pv1, pv2, am1, am2
                Sq1, Sq2, Sv1, Sv2 = ov1, ov2, as1, as2
                F0, F1, F2, F3, F4 = f0, f1, f2, f3, f4
                c = half
                ti = t + half
            elif stage == 3:
                Mq1, Mq2, Mv1, Mv2 = Mq1 + pv1, Mq2 + pv2, Mv1 + am1, Mv2 + am2
                Sq1, Sq2, Sv1, Sv2 = Sq1 + ov1, Sq2 + ov2, Sv1 + as1, Sv2 + as2
                F0, F1, F2, F3, F4 = F0 + f0, F1 + f1, F2 + f2, F3 + f3, F4 + f4
                break
            else:
                Mq1, Mq2 = Mq1 + 2.0 * pv1, Mq2 + 2.0 * pv2
                Mv1, Mv2 = Mv1 + 2.0 * am1, Mv2 + 2.0 * am2
                Sq1, Sq2 = Sq1 + 2.0 * ov1, Sq2 + 2.0 * ov2
                Sv1, Sv2 = Sv1 + 2.0 * as1, Sv2 + 2.0 * as2
                F0, F1, F2 = F0 + 2.0 * f0, F1 + 2.0 * f1, F2 + 2.0 * f2
                F3, F4 = F3 + 2.0 * f3, F4 + 2.0 * f4
                c = half if stage == 1 else h
                ti = t + c
            pq1, pq2, pv1, pv2 = mq1 + c * pv1, mq2 + c * pv2, mv1 + c * am1, mv2 + c * am2
            oq1, oq2, ov1, ov2 = sq1 + c * ov1, sq2 + c * ov2, sv1 + c * as1, sv2 + c * as2
            Tm0, Tm1, Tm2 = thm0 + c * f0, thm1 + c * f1, thm2 + c * f2
            Ts1, Ph = ths1 + c * f3, phi + c * f4
        if k == n_steps:
            break
        mq1, mq2 = mq1 + sixth * Mq1, mq2 + sixth * Mq2
        mv1, mv2 = mv1 + sixth * Mv1, mv2 + sixth * Mv2
        sq1, sq2 = sq1 + sixth * Sq1, sq2 + sixth * Sq2
        sv1, sv2 = sv1 + sixth * Sv1, sv2 + sixth * Sv2
        thm0, thm1, thm2 = thm0 + sixth * F0, thm1 + sixth * F1, thm2 + sixth * F2
        ths1, phi = ths1 + sixth * F3, phi + sixth * F4
        k += 1
    wall = time.perf_counter() - wall0
    return wall, rec, n_eval, n_jac
