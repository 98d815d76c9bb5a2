"""The C the compiled engine's translated run function is built with: the helpers that give
Python's results and errors, bit for bit (:mod:`cosim.compiled.c_translate` emits calls of
them): division and sin/cos/tan that stop where Python raises, Python's ``max(1.0, x)``, the C
forms of the blocks' helpers (:func:`blocks.discrete.sample_index`,
:func:`cosim.engine.block.only_instant`, :func:`blocks.discrete.noise_values`, the packet
channel's counter-based draws and its buffer test: :mod:`blocks.channel`, 64-bit unsigned
integer arithmetic as Python's masked integers) and the loops' Gauss-Jordan inverse
(:func:`cosim.engine.linalg.solve_inverse`).

A failing helper sets ``err_kind`` (1), ``err_id`` (the operation, whose Python repeats it)
and ``err_args`` (its arguments); the run function then stops and Python raises its own error.
"""

from __future__ import annotations

import math

HEADER = r"""
#include <math.h>
#include <stdint.h>
#include <string.h>

/* per thread: runs of one library in several threads do not share their failure */
static __thread int err_kind;
static __thread long err_id;
static __thread double err_args[4];

static double py_div(double a, double b, long id) {
    if (b == 0.0) { err_kind = 1; err_id = id; err_args[0] = a; err_args[1] = b; return 0.0; }
    return a / b;
}
#define PY_MATH1(name, fn, bad)                                              \
    static double name(double x, long id) {                                  \
        if (bad) { err_kind = 1; err_id = id; err_args[0] = x; return 0.0; } \
        return fn(x);                                                        \
    }
PY_MATH1(py_sin, sin, isinf(x))
PY_MATH1(py_cos, cos, isinf(x))
PY_MATH1(py_tan, tan, isinf(x))
/* Python's float ** float: ZeroDivisionError for 0 ** negative, OverflowError for a finite
   power that overflows; a negative base to a fraction (complex in Python) stops too */
static double py_pow(double a, double b, long id) {
    double r = pow(a, b);
    if ((a == 0.0 && b < 0.0 && isfinite(b)) ||
        (a < 0.0 && isfinite(a) && isfinite(b) && b != floor(b)) ||
        (isfinite(a) && isfinite(b) && isinf(r))) {
        err_kind = 1; err_id = id; err_args[0] = a; err_args[1] = b; return 0.0;
    }
    return r;
}
static double py_max2(double a, double b) { return b > a ? b : a; }

/* blocks.discrete.sample_index */
static double c_sample_index(double t, double ts, double k_last, long id) {
    if (ts > 0.0) {
        double q = t / ts;
        if (!isfinite(q)) { err_kind = 1; err_id = id; err_args[0] = t; err_args[1] = ts;
                            err_args[2] = k_last; return 0.0; }
        return nearbyint(q) + 0.0; /* round() gives an int: never -0 */
    }
    if (!isfinite(k_last)) { err_kind = 1; err_id = id; err_args[0] = t; err_args[1] = ts;
                             err_args[2] = k_last; return 0.0; }
    return (double)((int64_t)k_last + 1);
}

/* cosim.engine.block.only_instant */
static double c_only_instant(double t, double h, double ts, long id) {
    double eps = 1e-9 * (ts > h ? ts : h);
    double q = (t - eps) / ts;
    double end = t + h - eps;
    double k0 = isfinite(q) ? ceil(q) + 0.0 : NAN; /* + 0.0: Python's int has no -0 */
    if (!(isfinite(q) && k0 * ts < end && end <= (k0 + 1) * ts)) {
        err_kind = 1; err_id = id; err_args[0] = t; err_args[1] = h; err_args[2] = ts;
        return 0.0;
    }
    return k0 * ts;
}

/* blocks.discrete.noise_values */
static void c_noise_values(uint64_t seed_hash, double k, const double *mean,
                           const double *sigma, int n, double *out, long id) {
    if (!isfinite(k)) { err_kind = 1; err_id = id; err_args[0] = k; return; }
    uint64_t z = (seed_hash ^ (uint64_t)(int64_t)k) + 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    uint64_t hk = z ^ (z >> 31);
    for (int i = 0; i < n; i++) {
        z = (hk ^ (uint64_t)i) + 0x9E3779B97F4A7C15ULL;
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
        uint64_t h = z ^ (z >> 31);
        z = h + 0x9E3779B97F4A7C15ULL;
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
        double u1 = (double)((h >> 11) + 1) * 0x1p-53;
        double u2 = (double)((z ^ (z >> 31)) >> 11) * 0x1p-53;
        double w = sqrt(-2.0 * log(u1)) * cos(TWO_PI * u2);
        out[i] = mean[i] + sigma[i] * w;
    }
}

/* blocks.channel: splitmix64 and the packets' draws, the same 64-bit integer operations
   (unsigned: arithmetic mod 2^64 as Python's & (2^64 - 1)) */
static uint64_t c_splitmix64(uint64_t x) {
    uint64_t z = x + 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}
static int c_bad_counter(double k, long id) {
    if (isfinite(k) && fabs(k) < 9.2e18) return 0;
    err_kind = 1; err_id = id; err_args[0] = k; return 1;
}
/* blocks.channel.packet_uniform */
static double c_packet_uniform(uint64_t seed, double k, uint64_t stream, long id) {
    if (c_bad_counter(k, id)) return 0.0;
    uint64_t h = c_splitmix64(c_splitmix64(c_splitmix64(seed) ^ (uint64_t)(int64_t)k) ^ stream);
    return (double)(h >> 11) * 0x1p-53;
}
/* blocks.channel.packet_normal (blocks.discrete.standard_normal: Box-Muller) */
static double c_packet_normal(uint64_t seed, double k, uint64_t element, long id) {
    if (c_bad_counter(k, id)) return 0.0;
    uint64_t ih = c_splitmix64(c_splitmix64(seed) ^ (uint64_t)(int64_t)k);
    uint64_t h = c_splitmix64(ih ^ element);
    double u1 = (double)((h >> 11) + 1) * 0x1p-53;
    double u2 = (double)(c_splitmix64(h) >> 11) * 0x1p-53;
    return sqrt(-2.0 * log(u1)) * cos(TWO_PI * u2);
}
/* blocks.channel.packets_in_flight */
static double c_in_flight(double full, double old, double buffer, long id) {
    if (full != 0.0) { err_kind = 1; err_id = id; err_args[0] = full; err_args[1] = old;
                       err_args[2] = buffer; }
    return 0.0;
}

/* cosim.engine.linalg.solve_inverse: Gauss-Jordan with partial pivoting, the same operations;
   cols[j][i] is J[i][j]. Returns 1 if singular. */
static int c_inverse(int n, const double *cols, double *Ji) {
    double A[16][32];
    double scale = 0.0;
    int first = 1;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            double v = fabs(cols[j * n + i]);
            if (first || v > scale) { scale = v; first = 0; }
        }
    if (scale == 0.0) scale = 1.0;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < 2 * n; j++)
            A[i][j] = j < n ? cols[j * n + i] : (j - n == i ? 1.0 : 0.0);
    for (int c = 0; c < n; c++) {
        int p = c;
        double best = fabs(A[c][c]);
        for (int r = c + 1; r < n; r++) {
            double v = fabs(A[r][c]);
            if (v > best) { best = v; p = r; }
        }
        if (fabs(A[p][c]) <= 1e-14 * scale) return 1;
        if (p != c)
            for (int j = 0; j < 2 * n; j++) { double s = A[c][j]; A[c][j] = A[p][j]; A[p][j] = s; }
        double piv = A[c][c];
        for (int j = 0; j < 2 * n; j++) A[c][j] = A[c][j] / piv;
        for (int r = 0; r < n; r++) {
            if (r != c && A[r][c] != 0.0) {
                double f = A[r][c];
                for (int j = 0; j < 2 * n; j++) A[r][j] = A[r][j] - f * A[c][j];
            }
        }
    }
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) Ji[i * n + j] = A[i][n + j];
    return 0;
}
"""

# Python's pi, as Python prints it (the C literal then holds the same double)
HEADER = HEADER.replace("TWO_PI", f"(2.0 * {math.pi!r})")
