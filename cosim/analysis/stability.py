"""Stability of the linearized closed loop, delays included, and where a parameter ends it.

**The loop.** :func:`cosim.analysis.linearize.linearize` cuts every delayed channel: the cut
system ``x' = A x + B y_d``, ``u_c = C x + D y_d`` (``y_d`` the channels' outputs, ``u_c``
their inputs, m elements) is closed by ``y_d(s) = E(s) u_c(s)``, ``E = diag(exp(-s T_i))``
(times the hold ``(1 - exp(-s h)) / (s h)`` of the packets with ``hold``: a sampled channel
acts about ``T + h/2``). With ``G(s) = C (sI - A)^-1 B + D``,

    det(sI - A_cl(s)) = det(sI - A) det(I - G(s) E(s)) / det(I - D E(s)),

so the closed loop's characteristic roots are the zeros of ``det(sI - A) F(s)``, ``F(s) =
det(I - G(s) E(s))`` (the return difference of the delay loop).

**Without delays** (m = 0, or every T = 0): the eigenvalues of ``A + B (I - D)^-1 C``.

**With delays: the Nyquist criterion** on the contour ``s = sigma + jw`` (``sigma`` a small
margin, so that integrators and a rigid-body mode at 0 count as stable), w from 0 to inf by
conjugate symmetry (``F(conj s) = conj F(s)``). By the argument principle the closed loop has

    Z = P + (phi(0) + psi(w_max) - phi(w_max)) / pi

roots with ``Re s > sigma``: P the eigenvalues of A there (the cut system's own unstable
poles), ``phi`` the continuous phase of ``F(sigma + jw)`` from ``phi(0)`` = 0 (F(sigma) > 0)
or pi (< 0) up to ``w_max``, and ``psi(w_max) = sum_i arg(1 - mu_i)`` over the eigenvalues
``mu_i`` of ``G E`` there. Beyond ``w_max`` (and on the large half circle closing the contour
in the right half-plane) ``||G E|| < 1`` is proven from the modal bound ``||G(s) - D|| <=
sum_i ||c_i|| ||b_i|| / |s - lambda_i|`` (``||A||``-based if A is not diagonalizable), so
every factor ``1 - mu_i`` has a positive real part there and the phase is ``psi``, with no
turns left to count. The grid on ``[0, w_max]`` is refined until the phase moves by less than
pi/4 between neighbours (and around every dip of ``|F|``): an adaptive grid with at least 8
points per turn of the longest delay, 50 per decade, and points around every pole of A.

**As the engine steps it** (:func:`sampled_verdict`): the continuous part's RK4 step (its
substeps) with the packets held, each channel a shift register of whole steps, stable where
the step map's eigenvalues lie inside the unit circle: the linearized diagram exactly as the
engine runs it, against which the held continuous model (``hold``) is an approximation (no
aliasing). It also has what the continuous loop has not: RK4's own stability limit on the
loop's fastest mode (``omega h <= 2 sqrt 2`` for an undamped one), the limit a stiff wall
meets first where its damping keeps the continuous loop stable at every stiffness.

**Neutral loops.** A delay loop with a direct feedthrough D (an acceleration or force sent
through a channel and straight back) is of neutral type: its high-frequency roots follow the
difference equation ``y_d = D E y_d``. With ``||D|| < 1`` the criterion above holds as it
stands. Otherwise the answer is ``stable: None`` with the spectral radii, not a guess:
``rho(D) >= 1`` is a difference equation with roots at or right of ``Re s = ln rho(D) / T``
for a single delay, and for several incommensurate delays an essential spectrum that can
cross the axis when a delay moves (Hale and Verduyn Lunel 1993, ch. 9).

**The boundary.** A parameter is scanned over a range (``cosim stability``: the current
value times ``10^-DEFAULT_DECADES`` to ``10^DEFAULT_DECADES`` unless given; log-spaced for a
positive range,
``SCAN_PER_DECADE`` points a decade), and every change of the verdict between neighbours is
bisected to a relative ``REL_TOL`` (geometric bisection). ``boundary`` is the first change
from stable to unstable in the search direction (``up``: the smallest value above which the
loop is unstable; ``down``: the largest below which it is), ``None`` where there is none in
the range. The same search on a passivity predicate gives the passivity boundary
(:mod:`cosim.analysis.zwidth`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from cosim.errors import CosimError

SCAN_PER_DECADE = 6  # scan points a decade (a linear range: SCAN_LINEAR points in all)
SCAN_LINEAR = 41
REL_TOL = 1e-6  # the bisection's relative width
DEFAULT_DECADES = 4.0  # default range: the current value times 10^-4 .. 10^4
SAMPLED_MAX_STATES = 2000  # the step map's states at most (dense eigenvalues)
MAX_POINTS = 400_000  # frequency points at most in one Nyquist test
PHASE_STEP = math.pi / 4  # the largest phase move allowed between two grid points


class StabilityError(CosimError):
    """The test cannot be done here (a bad range, a parameter that is not a number...)."""


class NoStepMap(StabilityError):
    """The engine's step map cannot be built for this diagram (delays not whole steps, a
    packet period other than the step, the co-simulation coupling, too many states): the
    ``sampled`` model does not apply, the held continuous model (``zoh``) does."""


@dataclass
class DelayLoop:
    """A linear system closed through delays: ``x' = A x + B y``, ``u = C x + D y``,
    ``y_i(s) = exp(-s T_i) H_i(s) u_i(s)``, ``H_i`` the hold ``(1 - exp(-s h_i)) / (s h_i)``
    where ``hold[i] > 0`` (s), else 1. Shapes: A (n, n), B (n, m), C (m, n), D (m, m)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    T: np.ndarray
    hold: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        self.A = np.atleast_2d(np.asarray(self.A, float))
        n = self.A.shape[0] if self.A.size else 0
        self.A = self.A.reshape(n, n)
        self.T = np.atleast_1d(np.asarray(self.T, float))
        m = len(self.T)
        self.B = np.asarray(self.B, float).reshape(n, m)
        self.C = np.asarray(self.C, float).reshape(m, n)
        self.D = np.asarray(self.D, float).reshape(m, m)
        self.hold = np.zeros(m) if not np.size(self.hold) else np.asarray(self.hold, float)
        if self.hold.shape != (m,) or np.any(self.T < 0) or np.any(self.hold < 0):
            raise StabilityError("delay loop: T and hold are m non-negative values (s)")

    @classmethod
    def of(cls, lin, *, hold: bool = False) -> DelayLoop:
        """The delay loop of a :class:`~cosim.analysis.linearize.Linearization`: its cut
        system's rows and columns of the channels (``hold``: each channel's packet hold
        ``DelayLink.h`` too)."""
        delays = list(getattr(lin, "delays", []) or [])
        p, q = lin.C.shape[0], lin.B.shape[1]
        m = sum(d.n for d in delays)
        T = [d.T for d in delays for _ in range(d.n)]
        h = [getattr(d, "h", 0.0) if hold else 0.0 for d in delays for _ in range(d.n)]
        return cls(lin.A, lin.B[:, q - m :], lin.C[p - m :, :], lin.D[p - m :, q - m :], T, h)

    @property
    def n(self) -> int:
        return self.A.shape[0]

    @property
    def m(self) -> int:
        return len(self.T)

    def E(self, s: np.ndarray) -> np.ndarray:
        """The delays' diagonal at the points ``s`` (complex, shape (k,)): shape (k, m)."""
        s = np.asarray(s, complex)[:, None]
        out = np.exp(-s * self.T[None, :])
        h = self.hold[None, :]
        x = s * h
        small = np.abs(x) < 1e-8
        with np.errstate(invalid="ignore", divide="ignore"):
            zoh = np.where(small, 1.0 - x / 2, -np.expm1(-x) / np.where(small, 1.0, x))
        return out * np.where(h > 0, zoh, 1.0)

    def G(self, s: np.ndarray) -> np.ndarray:
        """``C (sI - A)^-1 B + D`` at the points ``s``: shape (k, m, m)."""
        s = np.asarray(s, complex)
        out = np.empty((len(s), self.m, self.m), complex)
        if not self.n:
            out[:] = self.D
            return out
        eye = np.eye(self.n)
        for a in range(0, len(s), 4096):
            ss = s[a : a + 4096]
            M = ss[:, None, None] * eye[None] - self.A[None]
            X = np.linalg.solve(M, np.broadcast_to(self.B, (len(ss), self.n, self.m)))
            out[a : a + 4096] = self.C[None] @ X + self.D[None]
        return out

    def F(self, s: np.ndarray) -> np.ndarray:
        """The return difference ``det(I - G(s) E(s))`` at the points ``s``."""
        GE = self.G(s) * self.E(s)[:, None, :]
        return np.linalg.det(np.eye(self.m)[None] - GE)

    def undelayed(self) -> np.ndarray:
        """``A + B (I - D)^-1 C``: the loop closed with every delay 0 (and no hold)."""
        if not self.m:
            return self.A
        from cosim.analysis.linearize import solve_equilibrated

        try:
            return self.A + self.B @ solve_equilibrated(np.eye(self.m) - self.D, self.C)
        except np.linalg.LinAlgError:
            raise StabilityError(
                "the loop closed without delay has no solution (I - D singular)"
            ) from None


@dataclass
class Verdict:
    """Whether the closed loop is asymptotically stable (all roots with Re s < ``sigma``);
    ``None`` where the test cannot say (a neutral loop, a root on the contour)."""

    stable: bool | None
    unstable_roots: int | None  # closed-loop roots with Re s > sigma
    method: str  # 'eigenvalues', 'nyquist', 'sampled' (the step map); 'none': no model
    sigma: float  # 1/s: the contour's abscissa
    open_loop_unstable: int = 0  # P: the cut system's eigenvalues with Re > sigma
    points: int = 0  # frequency points of the Nyquist test
    w_max: float = 0.0  # rad/s: where the proven tail begins
    note: str = ""
    radius: float | None = None  # 'sampled': the step map's spectral radius (stable: < 1)

    def as_dict(self) -> dict:
        return {
            "stable": self.stable,
            "unstable_roots": self.unstable_roots,
            "method": self.method,
            "sigma": self.sigma,
            "open_loop_unstable": self.open_loop_unstable,
            "frequency_points": self.points,
            "w_max_rad_s": self.w_max,
            "note": self.note,
            **({} if self.radius is None else {"step_map_radius": self.radius}),
        }


def _scale(A: np.ndarray) -> float:
    """A frequency scale of A (rad/s): its largest eigenvalue modulus, at least 1."""
    if not A.size:
        return 1.0
    return max(1.0, float(np.max(np.abs(np.linalg.eigvals(A)))))


def default_sigma(loop: DelayLoop) -> float:
    """The contour's abscissa: 1e-7 of the frequency scale (1/s), so that a closed-loop root
    at 0 (a rigid-body mode, an integrator) rounds to stable, not to unstable."""
    try:
        closed = _scale(loop.undelayed())
    except StabilityError:  # I - D singular: a neutral loop, refused by the test itself
        closed = 1.0
    return 1e-7 * max(_scale(loop.A), closed)


def verdict(loop: DelayLoop, sigma: float | None = None) -> Verdict:
    """The closed loop's stability: eigenvalues without delays, else the Nyquist test of the
    module's text (exact delays, no Pade approximation)."""
    sig = default_sigma(loop) if sigma is None else float(sigma)
    delayed = loop.m and (np.any(loop.T > 0) or np.any(loop.hold > 0))
    if not delayed:
        lam = np.linalg.eigvals(loop.undelayed()) if loop.n else np.zeros(0)
        z = int(np.sum(lam.real > sig))
        return Verdict(z == 0, z, "eigenvalues", sig)
    return _nyquist(loop, sig)


def _tail_start(loop: DelayLoop, sig: float, D_norm: float) -> float:
    """w_max (rad/s) beyond which ``||G(sigma + jw) - D|| < (1 - ||D||) / 2`` is proven."""
    A, B, C = loop.A, loop.B, loop.C
    want = (1.0 - D_norm) / 2.0
    if not loop.n or not (B.any() and C.any()):
        return 1.0
    lam, V = np.linalg.eig(A)
    cond = np.linalg.cond(V)
    if np.isfinite(cond) and cond < 1e10:
        W = np.linalg.inv(V)
        r = np.linalg.norm(C @ V, axis=0) * np.linalg.norm(W @ B, axis=1)  # ||c_i|| ||b_i||
        w = max(1.0, float(np.max(np.abs(lam.imag))))

        def bound(w: float) -> float:
            return float(np.sum(r / np.hypot(sig - lam.real, w - lam.imag)))
    else:  # ||(sI - A)^-1|| <= 1 / (|s| - ||A||)
        a = float(np.linalg.norm(A, 2))
        r0 = float(np.linalg.norm(C, 2) * np.linalg.norm(B, 2))
        w = a * 1.01 + 1.0

        def bound(w: float) -> float:
            return r0 / (w - a)

    for _ in range(200):
        if bound(w) < want:
            return w
        w *= 1.5
    raise StabilityError("the delay loop's gain does not fall off with frequency (no tail)")


def _initial_grid(loop: DelayLoop, sig: float, w_max: float) -> np.ndarray:
    lam = np.linalg.eigvals(loop.A) if loop.n else np.zeros(0)
    lo = max(1e-6, 1e-3 * min([abs(v) for v in lam if abs(v) > 0] or [1.0]))
    parts = [
        [0.0],
        np.logspace(math.log10(lo), math.log10(w_max), 50 * max(1, int(math.log10(w_max / lo)))),
    ]
    span = float(np.max(loop.T + loop.hold))
    if span > 0:
        k = int(min(MAX_POINTS // 2, w_max * span * 8 / (2 * math.pi) + 2))
        parts.append(np.linspace(0.0, w_max, k))
    for v in lam:  # around the poles of A: their resonances
        if v.imag >= 0:
            wid = max(abs(v.real - sig), 1e-9 * max(1.0, abs(v)))
            parts.append(v.imag + wid * np.linspace(-6, 6, 25))
    w = np.unique(np.concatenate([np.asarray(p, float) for p in parts]))
    return w[(w >= 0) & (w <= w_max)]


def _nyquist(loop: DelayLoop, sig: float) -> Verdict:
    D = loop.D.copy()
    D[np.abs(D) < 1e-12 * max(1.0, float(np.max(np.abs(D), initial=0.0)))] = 0.0
    D_norm = float(np.linalg.norm(D, 2)) if D.any() else 0.0
    if D_norm >= 1.0 - 1e-9:
        rho = float(np.max(np.abs(np.linalg.eigvals(D))))
        rho_abs = float(np.max(np.abs(np.linalg.eigvals(np.abs(D)))))
        why = (
            f"a neutral delay loop: its direct feedthrough D (channels' outputs straight to "
            f"their inputs) has ||D|| = {D_norm:.4g}, spectral radius {rho:.4g} "
            f"(of |D|: {rho_abs:.4g})"
        )
        if rho >= 1.0:
            why += (
                "; rho(D) >= 1: the difference equation y = D E y has roots at or right of the "
                "imaginary axis (for one delay T, at Re s = ln rho / T): not asymptotically "
                "stable, and not decided further here"
            )
        else:
            why += (
                "; ||D|| >= 1 > rho(D): whether the difference equation stays stable for every "
                "delay ratio is not decided here"
            )
        return Verdict(None, None, "nyquist", sig, note=why)
    lam = np.linalg.eigvals(loop.A) if loop.n else np.zeros(0)
    P = int(np.sum(lam.real > sig))
    w_max = _tail_start(loop, sig, D_norm)
    w = _initial_grid(loop, sig, w_max)
    Fv = loop.F(sig + 1j * w)
    note = ""
    for _ in range(60):
        step = np.angle(Fv[1:] / Fv[:-1])
        mag = np.abs(Fv)
        dip = np.zeros(len(w) - 1, bool)  # |F| at a local minimum: refine both sides
        if len(w) > 2:
            low = (mag[1:-1] < 0.5 * mag[:-2]) & (mag[1:-1] < 0.5 * mag[2:])
            dip[:-1] |= low
            dip[1:] |= low
        bad = (np.abs(step) > PHASE_STEP) | dip
        tiny = (w[1:] - w[:-1]) <= 1e-12 * np.maximum(1.0, w[1:])
        bad &= ~tiny
        if not bad.any():
            if np.any((np.abs(step) > PHASE_STEP) & tiny) or np.any(mag == 0):
                note = "a root on the contour (at the margin): phase jumps at a point"
            break
        mids = (w[:-1][bad] + w[1:][bad]) / 2
        if len(w) + len(mids) > MAX_POINTS:
            return Verdict(None, None, "nyquist", sig, P, len(w), w_max,
                           f"the phase did not settle within {MAX_POINTS} points")  # fmt: skip
        w = np.concatenate([w, mids])
        order = np.argsort(w)
        w = w[order]
        Fv = np.concatenate([Fv, loop.F(sig + 1j * mids)])[order]
    else:
        return Verdict(None, None, "nyquist", sig, P, len(w), w_max, "refinement did not end")
    if note:
        return Verdict(None, None, "nyquist", sig, P, len(w), w_max, note)
    phi0 = 0.0 if Fv[0].real > 0 else math.pi
    phi = phi0 + np.concatenate([[0.0], np.cumsum(np.angle(Fv[1:] / Fv[:-1]))])
    s_end = np.array([sig + 1j * w[-1]])
    mu = np.linalg.eigvals(loop.G(s_end)[0] * loop.E(s_end)[0][None, :])
    psi = float(np.sum(np.angle(1.0 - mu)))
    N = (phi0 + psi - phi[-1]) / math.pi
    if abs(N - round(N)) > 0.05:
        return Verdict(None, None, "nyquist", sig, P, len(w), w_max,
                       f"the winding count is not an integer ({N:.3f})")  # fmt: skip
    Z = P + round(N)
    if Z < 0:
        return Verdict(None, None, "nyquist", sig, P, len(w), w_max,
                       f"a negative root count ({Z}): the test failed")  # fmt: skip
    return Verdict(Z == 0, Z, "nyquist", sig, P, len(w), w_max)


def rk4_step(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """One classical RK4 step of ``x' = A x + B y``, y held over the step: ``x+ = Phi x + Gam
    y``, ``Phi = sum_{k<=4} (hA)^k / k!``, ``Gam = h sum_{k<=3} (hA)^k / (k+1)! B``."""
    n = A.shape[0]
    hA = h * A
    I = np.eye(n)
    P2 = hA @ hA
    P3 = P2 @ hA
    Phi = I + hA + P2 / 2 + P3 / 6 + P3 @ hA / 24
    Gam = h * (I + hA / 2 + P2 / 6 + P3 / 24) @ B
    return Phi, Gam


def sampled_verdict(
    loop: DelayLoop, h: float, sigma: float | None = None, substeps: int = 1
) -> Verdict:
    """The loop as the engine steps it (``delay_model: sampled``): the continuous part
    ``substeps`` RK4 steps of ``h / substeps`` with the channels' outputs held over the step
    (the monolithic coupling: every stage sees the held packet), ``x+ = Phi^n x + sum_{j<n}
    Phi^j Gam y``, each channel element a shift register of ``N_i = T_i / h`` samples,
    ``y_i[k] = u_i[k - N_i]``, ``u[k] = C x[k] + D y[k]``. Stable where every eigenvalue of
    the step map has modulus below ``exp(sigma h)`` (``sigma`` as for :func:`verdict`). Exact
    for the linearized diagram under the engine, RK4's own error and stability limit
    included (for an undamped mode of ``omega``: ``omega h / substeps <= 2 sqrt 2``). Raises
    :class:`NoStepMap` where the delays are not whole numbers of steps, a packet period is
    not the step, or the map has more than ``SAMPLED_MAX_STATES`` states."""
    sig = default_sigma(loop) if sigma is None else float(sigma)
    N = np.rint(loop.T / h).astype(int)
    if loop.m and (np.any(np.abs(loop.T / h - N) > 1e-6) or np.any(N < 1)):
        raise NoStepMap(
            "delay model 'sampled': every delay must be a whole number (>= 1) of steps "
            f"h = {h:g} s; got {', '.join(f'{t:g}' for t in loop.T)} s (use zoh)"
        )
    if loop.m and np.any(loop.hold > 0) and np.any(np.abs(loop.hold - h) > 1e-12 * h):
        raise NoStepMap(
            "delay model 'sampled': a channel's packet period is not the step (use zoh)"
        )
    n, m = loop.n, loop.m
    total = n + int(N.sum())
    if total > SAMPLED_MAX_STATES:
        raise NoStepMap(
            f"delay model 'sampled': the step map has {total} states (the delays as shift "
            f"registers of {int(N.sum())} samples), more than {SAMPLED_MAX_STATES} (use zoh)"
        )
    if int(substeps) < 1:
        raise StabilityError(f"substeps {substeps!r}: expected an integer >= 1")
    A = loop.undelayed() if not m else loop.A
    P1, G1 = rk4_step(A, loop.B if m else np.zeros((n, 0)), h / int(substeps))
    Phi, Gam = P1, G1
    for _ in range(int(substeps) - 1):  # the input held over the step: x+ = P1 x + G1 y
        Phi, Gam = P1 @ Phi, P1 @ Gam + G1
    M = np.zeros((total, total))
    M[:n, :n] = Phi
    S = np.zeros((m, total))  # y[k] = S z[k]: each element's oldest sample
    newest = []
    at = n
    for i in range(m):
        newest.append(at)
        for j in range(1, N[i]):
            M[at + j, at + j - 1] = 1.0  # z_i,j[k+1] = z_i,j-1[k]
        S[i, at + N[i] - 1] = 1.0
        at += N[i]
    if m:
        M[:n] += Gam @ S
        M[newest, :n] += loop.C  # z_i,0[k+1] = u_i[k] = C x[k] + D y[k]
        M[newest] += loop.D @ S
    lam = np.linalg.eigvals(M) if total else np.zeros(0)
    z = int(np.sum(np.abs(lam) > math.exp(sig * h)))
    rho = float(np.max(np.abs(lam), initial=0.0))
    return Verdict(z == 0, z, "sampled", sig, radius=rho)


# -- the search along a parameter -------------------------------------------------------------
@dataclass
class Boundary:
    """Where a predicate (stable, passive) changes along a parameter: ``value`` the first
    change from True to False in the search ``direction``, ``None`` where there is none;
    ``changes`` every change found (value, verdict below, verdict above); ``scan`` the
    scanned (value, verdict) pairs; ``holds`` whether the predicate held at every decided
    scan value, at none, or partly (a None boundary of a predicate that holds nowhere is
    not one that holds everywhere)."""

    param: str
    value: float | None
    range: tuple[float, float]
    direction: str
    changes: list[tuple[float, bool | None, bool | None]]
    scan: list[tuple[float, bool | None]]
    note: str = ""
    #: changes whose bisection met an undecided value: (lo, hi, below, above, reason)
    undecided: list[tuple[float, float, bool, bool, str]] = field(default_factory=list)

    @property
    def holds(self) -> str:
        """'everywhere', 'nowhere' or 'partly': the predicate over the decided scan values."""
        ok = [v for _, v in self.scan if v is not None]
        if not ok:
            return "undecided"
        return "everywhere" if all(ok) else "nowhere" if not any(ok) else "partly"

    def as_dict(self) -> dict:
        return {
            "param": self.param,
            "value": self.value,
            "holds": self.holds,
            "range": list(self.range),
            "direction": self.direction,
            "changes": [{"value": v, "below": a, "above": b} for v, a, b in self.changes],
            "scan": [{"value": v, "ok": ok} for v, ok in self.scan],
            "undecided_brackets": [
                {"low": a, "high": b, "below": x, "above": y, "reason": r}
                for a, b, x, y, r in self.undecided
            ],
            "note": self.note,
        }


def scan_values(lo: float, hi: float, points: int | None = None) -> np.ndarray:
    """The scan grid: log-spaced for ``0 < lo``, linear otherwise."""
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise StabilityError(f"range {lo:g}:{hi:g}: expected finite LO < HI")
    if lo > 0:
        k = points or max(8, math.ceil(SCAN_PER_DECADE * math.log10(hi / lo)) + 1)
        return np.geomspace(lo, hi, k)
    return np.linspace(lo, hi, points or SCAN_LINEAR)


def search(
    predicate: Callable[[float], bool | None],
    param: str,
    lo: float,
    hi: float,
    *,
    direction: str = "up",
    points: int | None = None,
    rel_tol: float = REL_TOL,
    reason: Callable[[float], str] | None = None,
) -> Boundary:
    """Scan ``predicate`` (True: stable or passive) over ``[lo, hi]`` and bisect every change
    between neighbours to ``rel_tol`` (relative to the value; absolute near 0). ``None``
    verdicts (the test could not say) are skipped in the scan: a change is bisected between
    decided neighbours only. A bisection whose midpoint is undecided stops there: that change
    is an undecided bracket (:attr:`Boundary.undecided`, with ``reason(mid)``), never a
    boundary; where the first change in the search direction is undecided, ``value`` is None
    and the note gives the bracket and the reason."""
    if direction not in ("up", "down"):
        raise StabilityError(f"direction {direction!r}: expected up or down")
    vals = scan_values(lo, hi, points)
    got = [(float(v), predicate(float(v))) for v in vals]
    changes: list[tuple[float, bool | None, bool | None]] = []
    brackets: list[tuple[float, float, bool, bool, str]] = []
    found: list[tuple[float, bool, bool, bool]] = []  # (value, below, above, decided)
    undecided = [v for v, ok in got if ok is None]
    decided = [(v, ok) for v, ok in got if ok is not None]
    why = reason or (lambda v: "")
    for (a, fa), (b, fb) in zip(decided[:-1], decided[1:]):
        if fa == fb:
            continue
        stuck = None
        while b - a > rel_tol * max(abs(a), abs(b), 1e-300):
            mid = math.sqrt(a * b) if a > 0 else (a + b) / 2
            fm = predicate(mid)
            if fm is None:  # the change lies in [a, b], but the test cannot go on
                undecided.append(mid)
                stuck = mid
                break
            if fm == fa:
                a = mid
            else:
                b = mid
        if stuck is None:
            changes.append(((a + b) / 2, fa, fb))
            found.append(((a + b) / 2, bool(fa), bool(fb), True))
        else:
            brackets.append((a, b, bool(fa), bool(fb), why(stuck) or "the test could not say"))
            found.append(((a + b) / 2, bool(fa), bool(fb), False))
    want = [f for f in found if (f[1] and not f[2]) == (direction == "up") and f[1] != f[2]]
    first = (want[0] if direction == "up" else want[-1]) if want else None
    value = first[0] if first is not None and first[3] else None
    notes = []
    if first is not None and not first[3]:
        a, b, *_, r = next(br for br in brackets if br[0] <= first[0] <= br[1])
        notes.append(
            f"undecided: the change lies between {a:.6g} and {b:.6g}, but the test cannot "
            f"decide inside it ({r}); no boundary reported"
        )
    if undecided:
        rs = sorted({why(v) for v in undecided} - {""})
        notes.append(
            f"undecided at {len(undecided)} value(s), {min(undecided):.6g} to "
            f"{max(undecided):.6g}: skipped (see the scan)"
            + (f"; because: {'; '.join(rs[:3])}" if rs else "")
        )
    rng = (float(lo), float(hi))
    return Boundary(param, value, rng, direction, changes, got, "; ".join(notes), brackets)
