"""Typed, array and output-derivative ports of co-simulation FMU blocks in the compiled
engine (:mod:`cosim.compiled.fmu_code` drives the calls; this module holds the conversions).

An FMU whose ports are not all ``Real`` / ``Float64`` scalars is called in C group by group,
as :class:`cosim.fmi.handle.FMUHandle` does with its ``_Typed`` groups: one typed setter
(``fmi2SetInteger``, ``fmi3SetUInt16``, ...) per FMI type among the inputs and one getter per
type among the outputs, in the handle's order, each with ``nValues`` = the group's total
element count (an FMI 3 array's elements set or read in the same call) and its ``n_vr`` value
references; the output derivative ports are read after the outputs with one call of
``fmi2GetRealOutputDerivatives`` / ``fmi3GetOutputDerivatives``, exactly when the handle's
``outputs()`` reads them.

The C code writes into and reads from the handle's own typed buffers (``_Typed.buf``) with
the rules of :func:`cosim.fmi.types.to_fmi` and ``_Typed.read``: Float32 rounded to nearest
(a finite value beyond float32's range refused), integer types an exact integer in the
type's range, Boolean 0 or 1, an Enumeration one of its listed items (a table per element),
outputs widened to double (Boolean 0/1; a 64-bit integer a double cannot hold exactly
refused). A refused value stops the C code (``ERR_FMU``, ``E[7]`` = 1) and
:func:`inner_error` runs the handle's own ``put`` / ``read`` on the same values with the FMI
call left out, so the message is Python's own.
"""

from __future__ import annotations

import ctypes
from typing import Any

from cosim.errors import FMUError
from cosim.fmi.handle import _checked
from cosim.fmi.types import NUMERIC_TYPES, enum_items

# ct_group.kind
F64, F32, INT, UINT, BOOL = range(5)
# FX slots of a typed FMU (fmu_code.SLOTS per FMU): 0 instance, 1 input groups, 2 output
# groups, 3 doStep, 4 counts, 5 derivatives getter, 6 last inputs | held outputs, 7 flags,
# 8 derivatives' value references, 9 their orders, 10 the inputs of a refused value
# what E[7] says of a failure: 0 a failing status, 1 a refused value, 2 the derivatives' call
STATUS, REFUSED, DERIVS = 0, 1, 2


def typed_capable(info: Any) -> bool:
    """Whether C can drive an FMU of ``info``: every port variable of a numeric FMI type."""
    return all(v.type in NUMERIC_TYPES for _, vs in [*info.inputs, *info.outputs] for v in vs)


C_TYPED = r"""
/* a typed group of cosim.fmi.handle._Typed: its FMI function, value references, element
   count, C type (kind, size in bytes), the handle's buffer, the elements' places in the flat
   inputs / outputs, and for an Enumeration the items each element may take */
typedef struct {
    void *fn;
    const void *vr;
    long n_vr, n, kind, size;
    void *buf;
    const long *pos;
    const long *iofs;
    const int64_t *items;
} ct_group;

typedef int (*ct2_t)(void *, const void *, size_t, void *);
typedef int (*ct3_t)(void *, const void *, size_t, void *, size_t);
typedef int (*ct2d_t)(void *, const void *, size_t, const void *, double *);
typedef int (*ct3d_t)(void *, const void *, size_t, const void *, double *, size_t);

static int ct_fail(double *E, long *EI, long j, int what, int status, double t, long k,
                   int sub) {
    cf_fail(E, EI, j, what, status, t, 0.0);
    E[6] = (double)k; E[7] = sub;
    return 1;
}

static int ct_call(void *inst, int v3, const ct_group *g) {
    return v3 ? ((ct3_t)g->fn)(inst, g->vr, (size_t)g->n_vr, g->buf, (size_t)g->n)
              : ((ct2_t)g->fn)(inst, g->vr, (size_t)g->n_vr, g->buf);
}

/* x as element i of the group's buffer (cosim.fmi.types.to_fmi); 0 where refused */
static int ct_put(const ct_group *g, long i, double x) {
    if (g->kind == CT_F64) { ((double *)g->buf)[i] = x; return 1; }
    if (g->kind == CT_F32) {
        float f = (float)x;
        if (isinf(f) && !isinf(x)) return 0;
        ((float *)g->buf)[i] = f;
        return 1;
    }
    if (g->kind == CT_BOOL) {
        if (!(x == 0.0 || x == 1.0)) return 0;
        if (g->size == 1) ((unsigned char *)g->buf)[i] = x != 0.0;
        else ((int *)g->buf)[i] = x != 0.0;
        return 1;
    }
    if (!isfinite(x) || x != floor(x)) return 0;
    double top = ldexp(1.0, (int)(8 * g->size) - (g->kind == CT_INT)); /* 2^(bits-1), 2^bits */
    if (!(x >= (g->kind == CT_INT ? -top : 0.0) && x < top)) return 0;
    if (g->kind == CT_UINT) {
        uint64_t n = (uint64_t)x;
        switch (g->size) {
        case 1: ((uint8_t *)g->buf)[i] = (uint8_t)n; break;
        case 2: ((uint16_t *)g->buf)[i] = (uint16_t)n; break;
        case 4: ((uint32_t *)g->buf)[i] = (uint32_t)n; break;
        default: ((uint64_t *)g->buf)[i] = n;
        }
        return 1;
    }
    int64_t n = (int64_t)x;
    if (g->iofs && g->iofs[i + 1] > g->iofs[i]) { /* an Enumeration's listed items */
        long k = g->iofs[i];
        while (k < g->iofs[i + 1] && g->items[k] != n) k++;
        if (k == g->iofs[i + 1]) return 0;
    }
    switch (g->size) {
    case 1: ((int8_t *)g->buf)[i] = (int8_t)n; break;
    case 2: ((int16_t *)g->buf)[i] = (int16_t)n; break;
    case 4: ((int32_t *)g->buf)[i] = (int32_t)n; break;
    default: ((int64_t *)g->buf)[i] = n;
    }
    return 1;
}

/* element i of the group's buffer as a double (_Typed.read); 0 where no double holds it */
static int ct_read(const ct_group *g, long i, double *y) {
    if (g->kind == CT_F64) { *y = ((double *)g->buf)[i]; return 1; }
    if (g->kind == CT_F32) { *y = (double)((float *)g->buf)[i]; return 1; }
    if (g->kind == CT_BOOL) {
        int b = g->size == 1 ? ((unsigned char *)g->buf)[i] != 0 : ((int *)g->buf)[i] != 0;
        *y = b ? 1.0 : 0.0;
        return 1;
    }
    if (g->kind == CT_UINT) {
        uint64_t n;
        switch (g->size) {
        case 1: n = ((uint8_t *)g->buf)[i]; break;
        case 2: n = ((uint16_t *)g->buf)[i]; break;
        case 4: n = ((uint32_t *)g->buf)[i]; break;
        default: n = ((uint64_t *)g->buf)[i];
        }
        double d = (double)n;
        if (n > 9007199254740992ULL && (d >= 18446744073709551616.0 || (uint64_t)d != n))
            return 0;
        *y = d;
        return 1;
    }
    int64_t n;
    switch (g->size) {
    case 1: n = ((int8_t *)g->buf)[i]; break;
    case 2: n = ((int16_t *)g->buf)[i]; break;
    case 4: n = ((int32_t *)g->buf)[i]; break;
    default: n = ((int64_t *)g->buf)[i];
    }
    double d = (double)n;
    if ((n > 9007199254740992LL || n < -9007199254740992LL)
        && (d >= 9223372036854775808.0 || (int64_t)d != n))
        return 0;
    *y = d;
    return 1;
}

/* FMUHandle.set_inputs: unchanged inputs skipped, else one typed setter per group */
static int ct_set(void **F, int v3, int n, const double *u, double t, int what, long j,
                  double *E, long *EI) {
    double *last = (double *)F[6];
    long *fl = (long *)F[7];
    const long *cnt = (const long *)F[4];
    if (((double *)F[13])[0] != 0.0) return 0; /* after a request to stop: getters only */
    if (fl[0]) {
        int i = 0;
        while (i < n && u[i] == last[i]) i++;
        if (i == n) return 0;
    }
    const ct_group *gs = (const ct_group *)F[1];
    for (long k = 0; k < cnt[0]; k++) {
        for (long i = 0; i < gs[k].n; i++) {
            if (!ct_put(gs + k, i, u[gs[k].pos[i]])) {
                memcpy(F[10], u, (size_t)n * sizeof(double));
                return ct_fail(E, EI, j, what, 0, t, k, CT_REFUSED);
            }
        }
        HB_IN(F, v3 ? HBC_TSET3 : HBC_TSET2, t);
        int s = ct_call(F[0], v3, gs + k);
        HB_OUT(F);
        if (s > 1) return ct_fail(E, EI, j, what, s, t, k, CT_STATUS);
    }
    memcpy(last, u, (size_t)n * sizeof(double));
    fl[0] = 1;
    fl[1] = 0;
    return 0;
}

/* FMUHandle.outputs: one typed getter per group, then the output derivatives */
static int ct_get(void **F, int v3, int n_in, int n, double *y, double t, long j, double *E,
                  long *EI) {
    double *held = (double *)F[6] + n_in;
    long *fl = (long *)F[7];
    const long *cnt = (const long *)F[4];
    if (!fl[1]) {
        const ct_group *gs = (const ct_group *)F[2];
        for (long k = 0; k < cnt[1]; k++) {
            HB_IN(F, v3 ? HBC_TGET3 : HBC_TGET2, t);
            int s = ct_call(F[0], v3, gs + k);
            HB_OUT(F);
            if (s > 1) return ct_fail(E, EI, j, 1, s, t, k, CT_STATUS);
            for (long i = 0; i < gs[k].n; i++)
                if (!ct_read(gs + k, i, held + gs[k].pos[i]))
                    return ct_fail(E, EI, j, 1, 0, t, k, CT_REFUSED);
        }
        if (cnt[2] > 0) {
            double *d = held + (n - cnt[3]);
            HB_IN(F, v3 ? HBC_DER3 : HBC_DER2, t);
            int s = v3 ? ((ct3d_t)F[5])(F[0], F[8], (size_t)cnt[2], F[9], d, (size_t)cnt[3])
                       : ((ct2d_t)F[5])(F[0], F[8], (size_t)cnt[2], F[9], d);
            HB_OUT(F);
            if (s > 1) return ct_fail(E, EI, j, 1, s, t, -1, CT_DERIVS);
        }
        fl[1] = 1;
    }
    memcpy(y, held, (size_t)n * sizeof(double));
    return 0;
}
"""
for _name, _value in (
    ("CT_F64", F64),
    ("CT_F32", F32),
    ("CT_INT", INT),
    ("CT_UINT", UINT),
    ("CT_BOOL", BOOL),
    ("CT_STATUS", STATUS),
    ("CT_REFUSED", REFUSED),
    ("CT_DERIVS", DERIVS),
):
    C_TYPED = C_TYPED.replace(_name, str(_value))


class _Group(ctypes.Structure):
    """ct_group of :data:`C_TYPED`."""

    _fields_ = [
        ("fn", ctypes.c_void_p),
        ("vr", ctypes.c_void_p),
        ("n_vr", ctypes.c_long),
        ("n", ctypes.c_long),
        ("kind", ctypes.c_long),
        ("size", ctypes.c_long),
        ("buf", ctypes.c_void_p),
        ("pos", ctypes.c_void_p),
        ("iofs", ctypes.c_void_p),
        ("items", ctypes.c_void_p),
    ]


def _kind(gr: Any) -> int:
    ct = gr.buf._type_
    if gr.typ == "Boolean":
        return BOOL
    if ct is ctypes.c_double:
        return F64
    if ct is ctypes.c_float:
        return F32
    return INT if ct(-1).value < 0 else UINT


def _groups(typed: list, fns: dict, keep: list) -> Any:
    """The ct_group array of the handle's typed groups (their own vr and buf)."""
    arr = (_Group * max(1, len(typed)))()
    for k, gr in enumerate(typed):
        pos = (ctypes.c_long * max(1, gr.n))(*gr.pos)
        keep += [pos]
        iofs = items = None
        if gr.typ == "Enumeration":
            lists = [[n for n, _ in enum_items(v)] for _, v, _ in gr.meta]
            ofs = [0]
            for lst in lists:
                ofs.append(ofs[-1] + len(lst))
            iofs = (ctypes.c_long * len(ofs))(*ofs)
            items = (ctypes.c_int64 * max(1, ofs[-1]))(*[n for lst in lists for n in lst])
            keep += [iofs, items]
        g = arr[k]
        g.fn = ctypes.cast(fns[gr.fname], ctypes.c_void_p).value
        g.vr, g.buf = ctypes.addressof(gr.vr), ctypes.addressof(gr.buf)
        g.n_vr, g.n = gr.n_vr, gr.n
        g.kind, g.size = _kind(gr), ctypes.sizeof(gr.buf._type_)
        g.pos = ctypes.addressof(pos)
        g.iofs = ctypes.addressof(iofs) if iofs is not None else None
        g.items = ctypes.addressof(items) if items is not None else None
    keep.append(arr)
    return arr


def bind_typed(g: Any, x: Any, FX: Any, a: int) -> list:
    """Fill the FX slots from ``a`` on of the typed FMU call ``g`` (its handle ``x``, an
    initialized :class:`cosim.fmi.handle.FMUHandle`); returns the buffers to keep alive."""
    d = x._derivs
    n_d = d.n if d is not None else 0
    if g.n_in != x.n_in or g.n_out != x.n_out + n_d:
        raise FMUError(
            f"FMU block '{g.block.name}': the C engine expected {g.n_in} input and "
            f"{g.n_out} output values, the FMU has {x.n_in} and {x.n_out + n_d}; "
            "run it with solver.engine: python"
        )
    f = x.fmu
    fns = f._functions
    keep: list = []
    ins, outs = _groups(x._in_typed, fns, keep), _groups(x._out_typed, fns, keep)
    cnt = (ctypes.c_long * 4)(len(x._in_typed), len(x._out_typed), d.n_vr if d else 0, n_d)
    buf = (ctypes.c_double * max(1, g.n_in + g.n_out))()
    scratch = g.scratch = (ctypes.c_double * max(1, g.n_in))()
    flags = (ctypes.c_long * 2)()
    keep += [cnt, buf, scratch, flags]
    FX[a] = f.component
    FX[a + 1], FX[a + 2] = ctypes.addressof(ins), ctypes.addressof(outs)
    FX[a + 3] = ctypes.cast(fns["fmi3DoStep" if g.v3 else "fmi2DoStep"], ctypes.c_void_p).value
    FX[a + 4] = ctypes.addressof(cnt)
    FX[a + 6], FX[a + 7], FX[a + 10] = (ctypes.addressof(o) for o in (buf, flags, scratch))
    if d is not None:
        FX[a + 5] = ctypes.cast(fns[d.fname], ctypes.c_void_p).value
        FX[a + 8], FX[a + 9] = ctypes.addressof(d.vr), ctypes.addressof(d.order)
    return keep


def _without_call(gr: Any, run: Any) -> None:
    """``run()`` (the group's own put / read) with its FMI call left out: the C code made it."""
    call = gr.call
    gr.call = lambda: None
    try:
        run()
    finally:
        gr.call = call


def inner_error(g: Any, x: Any, E: Any) -> FMUError:
    """The handle's own error for the failed set / get the C code stopped at (``E[2]``
    which, ``E[3]`` the status, ``E[6]`` the group, ``E[7]`` what failed)."""
    what, status, k, sub = int(E[2]), int(E[3]), int(E[6]), int(E[7])
    if sub == DERIVS:
        fname = x._derivs.fname
    else:
        gr = (x._out_typed if what == 1 else x._in_typed)[k]
        fname = gr.fname
    if sub == REFUSED:
        try:
            if what == 1:
                _without_call(gr, gr.read)
            else:
                flat = list(g.scratch)[: g.n_in]
                _without_call(gr, lambda: gr.put(flat))
        except FMUError as e:
            return e
        return FMUError(f"{fname}: the C engine refused a value Python takes (an engine bug)")
    try:
        _checked(fname, lambda: status)()  # the handle's own check and wording
    except FMUError as e:
        return e
    return FMUError(f"{fname} returned status {status}")  # pragma: no cover
