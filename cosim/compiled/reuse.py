"""One generated program per diagram structure, kept by the process for its next run.

A sweep runs one diagram many times with other numbers (seeds, gains, initial states). The
code generator traces each block with its float parameters as symbols (``_p<i>``, read from
the run-time list ``_RT``; the noise seeds' 64-bit hashes as ``_u<i>`` from ``_RTU``), so the
generated code holds none of their values; the initial states come in through ``X`` anyway.
A block whose trace needs a value (it branches on a parameter: ``Sym`` refuses ``bool``,
``==`` and ``float``) is traced with its values, which then belong to the structure.

:func:`structure_key` names what the code depends on besides those numbers: the blocks, their
other parameters and the shapes of the symbolic ones, the wiring and its initial values, the
schedule and the solver's settings. A later run whose key and values of the value-traced
blocks match reuses the program (:func:`lookup`): the Python code object or the loaded C
library, with the run's own numbers and its own master's objects bound in. Diagrams with FMUs
or with blocks called as methods whose objects the code names are not kept (an FMU's C code
holds none of its numbers, so the next run's gcc is a cache hit all the same).
"""

from __future__ import annotations

import contextlib
import hashlib
import inspect
import re
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

from cosim.engine.block import ExternalStateBlock, Params
from cosim.engine.symbolic import Sym

BIG_INT = 2**31  # integers from here up (hashes) are numbers, below they are structure
KEEP = 16  # structures a process keeps

#: names of the generated code's globals that belong to one master
PER_MASTER = ("_LOOPS", "_loop_fail", "_loop_singular", "_nonfinite", "_check_states", "_pace")
_METHOD_OBJECT = re.compile(r"^[BP]\d+$")  # a block called as a method, and its parameters


@dataclass
class Slots:
    """Where the run-time numbers come from: per ``_RT`` / ``_RTU`` index, (block index,
    parameter name, element path)."""

    floats: list[tuple[int, str, tuple[int, ...]]] = field(default_factory=list)
    ints: list[tuple[int, str, tuple[int, ...]]] = field(default_factory=list)

    def values(self, params: list[Params]) -> tuple[list[float], list[int]]:
        return (
            [_at(getattr(params[b], name), path) for b, name, path in self.floats],
            [_at(getattr(params[b], name), path) for b, name, path in self.ints],
        )


def _at(v: Any, path: tuple[int, ...]) -> Any:
    for i in path:
        v = v[i]
    return v


def _is_float(v: Any) -> bool:
    return v.__class__ is float


def _symbolic(v: Any, make, path: tuple[int, ...]) -> Any:
    """``v`` with its floats (and big integers) replaced by ``make(kind, path)``'s symbols,
    or None where it holds neither (a structural value)."""
    if _is_float(v):
        return make("f", path)
    if v.__class__ is int and v >= BIG_INT:
        return make("u", path)
    if isinstance(v, tuple) and v and all(_is_float(e) for e in v):
        return tuple(make("f", (*path, i)) for i in range(len(v)))
    if (
        isinstance(v, tuple)
        and v
        and all(isinstance(r, tuple) and r and all(_is_float(e) for e in r) for r in v)
    ):
        return tuple(
            tuple(make("f", (*path, i, j)) for j in range(len(r))) for i, r in enumerate(v)
        )
    return None


def symbolic_params(blocks, params: list[Params], tracer) -> tuple[list[Params | None], Slots]:
    """Per block, its parameters with the numbers as symbols of ``tracer`` (None for an FMU),
    and the slots they read."""
    slots = Slots()
    out: list[Params | None] = []
    for b, (blk, p) in enumerate(zip(blocks, params)):
        if isinstance(blk, ExternalStateBlock):
            out.append(None)
            continue
        values = {}
        fixed = blk.structural_params
        for name, v in p.as_dict().items():
            if name in fixed:
                values[name] = v
                continue

            def make(kind: str, path: tuple[int, ...], name=name, b=b) -> Sym:
                if kind == "f":
                    slots.floats.append((b, name, path))
                    return Sym(f"_p{len(slots.floats) - 1}", tracer)
                slots.ints.append((b, name, path))
                return Sym(f"_u{len(slots.ints) - 1}", tracer)

            s = _symbolic(v, make, ())
            values[name] = v if s is None else s
        out.append(Params(values))
    return out, slots


def _shape(v: Any) -> Any:
    if _is_float(v) or (v.__class__ is int and v >= BIG_INT):
        return "#"
    if isinstance(v, tuple) and v and all(_is_float(e) for e in v):
        return ("#",) * len(v)
    rows = isinstance(v, tuple) and v and all(isinstance(r, tuple) and r for r in v)
    if rows and all(_is_float(e) for r in v for e in r):
        return tuple(("#",) * len(r) for r in v)
    return v


def structure_key(master) -> str | None:
    """What a diagram's generated code depends on besides its numbers (None: not kept)."""
    c, dg = master.c, master.dg
    if any(isinstance(b, ExternalStateBlock) for b in c.blocks):
        return None
    s = master.dg.scenario.solver
    parts: list[Any] = [
        (
            "solver",
            master.h,
            master.t0,
            master.n_steps,
            master.record_every,
            master.algorithm,
            master.engine,
            master.coupling,
            repr(master.loop_cfg),
        ),
        ("max_output", s.max_output_bytes),
    ]
    for b, blk in enumerate(c.blocks):
        fixed = blk.structural_params
        shaped = tuple(
            sorted(
                (k, repr(v if k in fixed else _shape(v)))
                for k, v in blk.key_params(c.params[b]).items()
            )
        )
        if " at 0x" in repr(shaped):  # an object without a value's repr: not comparable
            return None
        parts.append(
            (
                c.names[b],
                type(blk).__module__,
                type(blk).__qualname__,
                shaped,
                len(c.x0[b]),
                repr(c.U[b]),
                tuple(len(y) for y in c.Y[b]),
            )
        )
    for w in dg.wires:
        parts.append(
            ("wire", w.src, w.src_port, tuple(w.src_idx), w.dst, w.dst_port,
             None if w.dst_idx is None else tuple(w.dst_idx), w.delayed, repr(w.initial))
        )  # fmt: skip
    parts.append(("record", tuple(c.rec_get), tuple(c.rec_names)))
    return hashlib.sha256(repr(parts).encode()).hexdigest()


@dataclass
class Kept:
    """A kept program: what a later run of its structure needs."""

    concrete: dict[int, str]  # value-traced block -> repr of its parameters
    run: Any  # the CompiledRun made for the first run
    slots: Slots
    code: Any = None  # the Python code object, compiled on first need
    c_parts: tuple | None = None  # (translation, library, init, final, rows, stats): C runner


_KEPT: OrderedDict[str, Kept] = OrderedDict()


def static_globals(glb: dict) -> bool:
    """Whether the generated code's globals are module-level functions and constants, the
    master's own names and method-called blocks (``B<b>``/``P<b>``), nothing else."""
    for k, v in glb.items():
        if k in PER_MASTER or k in ("_RT", "_RTU") or _METHOD_OBJECT.match(k):
            continue
        if v.__class__ in (float, int, str, bool):
            continue
        if inspect.isbuiltin(v) or inspect.isclass(v):
            continue
        if inspect.isfunction(v) and v.__closure__ is None and "<locals>" not in v.__qualname__:
            continue
        return False
    return True


def keep(key: str, master, concrete: set[int], run, slots: Slots) -> None:
    c = master.c
    if not run.glb or not static_globals(run.glb):
        return
    _KEPT[key] = Kept({b: repr(c.blocks[b].key_params(c.params[b])) for b in concrete}, run, slots)
    _KEPT.move_to_end(key)
    while len(_KEPT) > KEEP:
        _KEPT.popitem(last=False)


def lookup(key: str | None, master):
    """A CompiledRun for ``master`` from a kept program of its structure, or None."""
    kept = None if key is None else _KEPT.get(key)
    if kept is None:
        return None
    c = master.c
    if any(repr(c.blocks[b].key_params(c.params[b])) != r for b, r in kept.concrete.items()):
        return None
    with contextlib.suppress(KeyError):  # another thread may just have let it go
        _KEPT.move_to_end(key)
    old = kept.run
    glb = dict(old.glb)
    glb.update(
        _LOOPS=c.loops,
        _loop_fail=master._loop_fail,
        _loop_singular=master._loop_singular,
        _nonfinite=master._nonfinite_from,
        _check_states=master._check_states_from,
    )
    for k in list(glb):
        if _METHOD_OBJECT.match(k):
            glb[k] = (c.blocks if k[0] == "B" else c.params)[int(k[1:])]
    glb["_RT"], glb["_RTU"] = kept.slots.values(c.params)
    run = type(old)(None, old.source, old.filename, old.owners, old.traced, old.called)
    run.glb = glb
    run.c_note = old.c_note
    if old.c is not None:
        from cosim.compiled.c_runner import CRunner, upgrade

        parts = old.c.parts = upgrade(old.c.parts)  # -O2 once the structure is reused
        tr, lib, init, final, rows, _ = parts
        run.c = CRunner(tr, lib, init, final, glb, old.owners, rows)
        run.c.parts = parts
    else:
        if kept.code is None:
            kept.code = compile(old.source, old.filename, "exec")
        ns: dict[str, Any] = {}
        exec(kept.code, glb, ns)
        run.fn = ns["_run"]
    run.make_fn = None
    return run
