"""Each output's direct dependencies, derived from the block's code (Drake's
``SystemSymbolicInspector``), to check the declared feedthrough against.

:func:`output_dependencies` runs a block's ``output`` once on :class:`~cosim.engine.symbolic.Sym`
values, as the compiled engine traces it, with a tracer that records no statements but, for
every value, the input elements it was computed from: an operation, a ``select`` (its
condition included) or an ``apply`` call (every argument, every result) depends on everything
its operands depend on, except a product with the number zero (``0.0 * u``, a term a parameter
switches off), which depends on nothing, as in Drake's symbolic form: the value is 0 whatever
a finite ``u``, so reading ``u`` before it is computed changes nothing. Time and state are
symbols that depend on no input, so an output of the state alone depends on nothing. The
trace is of the block instance: its resolved parameters (a parameter may change which inputs
are read), its port sizes (each element of a vector port is its own symbol) and its ports as
:meth:`~cosim.engine.block.Block.configure` left them.

:func:`check_feedthrough` compares the result with each output's declaration: an input the
trace reads and the declaration leaves out is an error (a loop through it would close
unnoticed, and the output pass could read the input before it is computed); an input declared
and not read is conservative, allowed and reported as a note. A block whose ``output`` cannot
be traced (it branches on a value, calls ``math`` on an input, or ``traceable(p)`` is false)
is probed instead (:func:`probed_dependencies`): its ``output`` is evaluated at the initial
state with base inputs (each port's default, else 0) and with each input port moved to a few
other values; an output that changes when an input its declaration leaves out moves depends on
it, and that is an error too. A probe proves a dependency, never its absence (an input inside
a dead band moves nothing), so an untraced block's wider declaration is not noted.

This is build-time work (:func:`cosim.engine.diagram.build_diagram`); results are kept per
block class, ports, sizes and parameters, so copies of one block are traced once.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from cosim.engine.block import ALL_INPUTS, Block, ExternalStateBlock, Params
from cosim.engine.symbolic import Sym, Tracer

#: per output port, per element: the (input port index, element index) pairs it reads
Dependencies = tuple[tuple[frozenset[tuple[int, int]], ...], ...]

_NONE: frozenset[tuple[int, int]] = frozenset()


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float)


def _is_zero(v: Any) -> bool:
    """``v`` is the number zero (not a traced value)."""
    return v.__class__ in (float, int) and v == 0


class DependencyTracer(Tracer):
    """A tracer that keeps, for every traced value, the input elements it depends on.

    A value is a :class:`Sym` whose ``text`` is a fresh name; ``deps`` maps that name to a
    frozenset of ``(input port index, element index)``. Nothing is computed: a traced call
    of a function does not call it.
    """

    def __init__(self) -> None:
        self.deps: dict[str, frozenset[tuple[int, int]]] = {}

    def leaf(self, deps: frozenset[tuple[int, int]] = _NONE) -> Sym:
        """A new value depending on ``deps``."""
        s = Sym(f"d{len(self.deps)}", self)
        self.deps[s.text] = deps
        return s

    def of(self, v: Any) -> frozenset[tuple[int, int]]:
        """What ``v`` depends on: a value of this tracer, or a container of them (a list, a
        tuple, a dict's values, an array); any other object depends on nothing (a number, a
        parameter, a function)."""
        if v.__class__ is Sym:
            return self.deps.get(v.text, _NONE)
        if isinstance(v, str | bytes):
            return _NONE
        if isinstance(v, dict):
            v = list(v.values())
        elif not isinstance(v, list | tuple):
            if not hasattr(v, "__len__") or not hasattr(v, "__iter__"):
                return _NONE
            try:
                v = list(v)
            except Exception:  # a container that will not list: of nothing traced
                return _NONE
        out = _NONE
        for e in v:
            out = out | self.of(e)
        return out

    def binop(self, op: str, a: Any, b: Any) -> Sym:
        if op == "*" and (_is_zero(a) or _is_zero(b)):
            return self.leaf()  # 0 * u: no dependency on u, as Drake's symbolic form has it
        return self.leaf(self.of(a) | self.of(b))

    def unary(self, op: str, a: Sym) -> Sym:
        return self.leaf(self.of(a))

    def call(self, name: str, fn: Callable, args: tuple, n: int | None = None) -> Any:
        d = self.of(args)
        return self.leaf(d) if n is None else [self.leaf(d) for _ in range(n)]

    def select(self, c: Sym, a: Any, b: Any) -> Sym:
        return self.leaf(self.of(c) | self.of(a) | self.of(b))


def output_dependencies(
    block: Block, p: Params, in_sizes: Sequence[int], n_x: int
) -> Dependencies | None:
    """Per output port and element, the input elements ``block.output`` reads at the same
    instant, traced with parameters ``p``, inputs of ``in_sizes`` and ``n_x`` states;
    ``None`` where the output is not traced (``traceable(p)`` false, an FMU, code that
    cannot be traced, or values of other sizes than the ports')."""
    if isinstance(block, ExternalStateBlock):
        return None
    try:
        if not block.traceable(p):
            return None
        tr = DependencyTracer()
        t = tr.leaf()
        x = [tr.leaf() for _ in range(n_x)]
        u = [tuple(tr.leaf(frozenset({(i, j)})) for j in range(n)) for i, n in enumerate(in_sizes)]
        ys = block.output(t, x, u, p)
        sizes = [block.port_size(pt, p) for pt in block.outputs]
        if len(ys) != len(sizes):
            return None
        out = []
        for y, n in zip(ys, sizes):
            y = tuple(y)
            if len(y) != n or not all(e.__class__ is Sym or _is_number(e) for e in y):
                return None  # another size, or values the trace cannot see into
            out.append(tuple(tr.of(e) for e in y))
        return tuple(out)
    except Exception:  # not traced, whatever stopped it: the declaration stays
        return None


@dataclass(frozen=True)
class FeedthroughFinding:
    """One output whose declaration and trace differ: ``missing`` are inputs the trace reads
    and the declaration leaves out (an error), ``extra`` inputs declared and not read (a
    note); ``reads`` the traced inputs, ``elements`` per missing input the output elements
    that read it (for the message)."""

    output: str
    declared: tuple[str, ...] | None
    reads: tuple[str, ...]
    missing: tuple[str, ...]
    extra: tuple[str, ...]
    elements: dict[str, tuple[int, ...]]


_cache: dict[Any, Dependencies | None] = {}
_CACHE_MAX = 512


def _cache_key(block: Block, p: Params, in_sizes: Sequence[int], n_x: int) -> Any:
    """What the trace depends on, or ``None`` where that has no stable key (a parameter
    without a value's ``repr``)."""
    try:
        params = repr(sorted(block.key_params(p).items()))
    except Exception:  # no key: trace again
        return None
    if " at 0x" in params or "..." in params:  # an object's identity, a summarised array
        return None
    return (type(block), block.inputs, block.outputs, tuple(in_sizes), n_x, params)


def cached_output_dependencies(
    block: Block, p: Params, in_sizes: Sequence[int], n_x: int
) -> Dependencies | None:
    """:func:`output_dependencies`, traced once per block class, ports, sizes and
    parameters (a sweep validates many copies of one diagram)."""
    key = _cache_key(block, p, in_sizes, n_x)
    if key is None:
        return output_dependencies(block, p, in_sizes, n_x)
    try:
        return _cache[key]
    except KeyError:
        pass
    except TypeError:  # an unhashable port declaration
        return output_dependencies(block, p, in_sizes, n_x)
    deps = output_dependencies(block, p, in_sizes, n_x)
    if len(_cache) >= _CACHE_MAX:
        _cache.clear()
    _cache[key] = deps
    return deps


def check_feedthrough(
    block: Block, p: Params, in_sizes: Sequence[int], n_x: int
) -> list[FeedthroughFinding] | None:
    """Each output whose declared feedthrough differs from what its traced code reads;
    ``None`` where the output is not traced (the declarations are kept as they are)."""
    deps = cached_output_dependencies(block, p, in_sizes, n_x)
    if deps is None:
        return None
    names = [pt.name for pt in block.inputs]
    findings = []
    for port, elems in zip(block.outputs, deps):
        read = sorted({i for e in elems for i, _ in e})
        reads = tuple(names[i] for i in read)
        declared = block.feedthrough_of(port)
        missing = tuple(n for n in reads if n not in declared)
        extra = tuple(n for n in names if n in declared and n not in reads)
        if not missing and not extra:
            continue
        where = {
            names[i]: tuple(k for k, e in enumerate(elems) if any(a == i for a, _ in e))
            for i in read
            if names[i] in missing
        }
        findings.append(
            FeedthroughFinding(
                port.name,
                None if port.feedthrough is ALL_INPUTS else tuple(port.feedthrough),
                reads,
                missing,
                extra,
                where,
            )
        )
    return findings


#: the values each input port's elements are moved by in a probe (odd, of both signs and of
#: several sizes, so that a dead band or a saturation rarely hides all of them)
PROBE_STEPS = (0.731, -1.37, 3.3, -27.1)


def probed_dependencies(
    block: Block, p: Params, in_sizes: Sequence[int], x0: Sequence[float] | None, t0: float
) -> list[set[int]] | None:
    """Per output port, the input ports seen to change it when ``output`` is evaluated on
    floats at ``t0`` and the state ``x0``: once with base inputs (each port's default, else
    0), then with each input port's elements moved by each of :data:`PROBE_STEPS`. ``None``
    where the block cannot be evaluated so (an exception: nothing is concluded)."""
    x = list(x0) if x0 is not None else []
    base = [
        [float(pt.default) if isinstance(pt.default, int | float) else 0.0] * n
        for pt, n in zip(block.inputs, in_sizes)
    ]

    def evaluate(u: list[list[float]]) -> list[list[float]] | None:
        try:
            out = block.output(t0, list(x), [list(v) for v in u], p)
            return [[float(v) for v in port] for port in out]
        except Exception:  # a block that cannot run on these numbers: no conclusion
            return None

    ref = evaluate(base)
    if ref is None or len(ref) != len(block.outputs):
        return None
    seen: list[set[int]] = [set() for _ in block.outputs]
    for i in range(len(block.inputs)):
        for step in PROBE_STEPS:
            u = [list(v) for v in base]
            u[i] = [v + step for v in u[i]]
            out = evaluate(u)
            if out is None or len(out) != len(ref):
                continue
            for k, (a, b) in enumerate(zip(ref, out)):
                if len(a) != len(b) or any(va != vb and va == va for va, vb in zip(a, b)):
                    seen[k].add(i)
    return seen


def _probe_messages(
    head: str, block: Block, p: Params, sizes: Sequence[int], x0: Any, t0: float
) -> list[str]:
    """Errors for an untraced block whose probe shows an output moving with an input its
    declaration leaves out."""
    seen = probed_dependencies(block, p, sizes, x0, t0)
    names = [pt.name for pt in block.inputs]
    errors = []
    for port, inputs in zip(block.outputs, seen or ()):
        declared = block.feedthrough_of(port)
        missing = [names[i] for i in sorted(inputs) if names[i] not in declared]
        if not missing:
            continue
        fixed = tuple(n for n in names if n in declared or n in missing)
        cls = type(block)
        errors.append(
            f"{head}: output '{port.name}' changes when input"
            f"{'' if len(missing) == 1 else 's'} {_quoted(missing)} change"
            f"{'s' if len(missing) == 1 else ''} (its output evaluated at t={t0:g} with "
            f"other inputs; the code does not trace), but its Port declares "
            f"{_declared_text_of(port)}: an algebraic loop through "
            f"{'it' if len(missing) == 1 else 'them'} would go unnoticed. Fix the declaration "
            f"in {cls.__module__}.{cls.__qualname__} (or what its configure sets): "
            f"Port('{port.name}', ..., feedthrough={fixed!r}), or feedthrough=ALL_INPUTS"
        )
    return errors


def _declared_text_of(port: Any) -> str:
    if port.feedthrough is ALL_INPUTS:
        return "feedthrough=ALL_INPUTS"
    return f"feedthrough={tuple(port.feedthrough)!r}"


def feedthrough_messages(
    head: str,
    block: Block,
    p: Params,
    in_sizes: Mapping[str, int],
    x0: Sequence[float] | None = None,
    t0: float = 0.0,
) -> tuple[list[str], list[str]]:
    """``(errors, notes)`` of :func:`check_feedthrough` for a block with resolved parameters
    ``p`` and input sizes ``in_sizes`` (by port name), each message starting with ``head``
    (``block 'ctl' (type)``): an error per output whose declaration leaves out an input its
    traced code reads (with the fix), a note per output declared wider than it reads. An
    untraced block is probed at the initial state ``x0`` and time ``t0``
    (:func:`probed_dependencies`)."""
    errors: list[str] = []
    notes: list[str] = []
    inputs = [pt.name for pt in block.inputs]
    for port in block.outputs:  # a name that is no input: a typo that would read nothing
        unknown = [n for n in port.feedthrough or () if n not in inputs]
        if port.feedthrough is not ALL_INPUTS and unknown:
            errors.append(
                f"{head}: output '{port.name}' declares feedthrough from {_quoted(unknown)}, "
                f"which {'is' if len(unknown) == 1 else 'are'} not an input of the block "
                f"(its inputs: {_quoted(inputs) or 'none'}); correct the Port's feedthrough "
                f"in {type(block).__module__}.{type(block).__qualname__}"
            )
    if errors:
        return errors, notes
    try:
        n_x = sum(k for _, _, k in block.state_layout(p))
    except (AttributeError, TypeError, ValueError):
        return [], []  # a state size the parameters do not give: its own problem
    sizes = [in_sizes[pt.name] for pt in block.inputs]
    findings = check_feedthrough(block, p, sizes, n_x)
    if findings is None:  # the output does not trace: what evaluating it shows
        return _probe_messages(head, block, p, sizes, x0, t0), notes
    for f in findings:
        if f.missing:
            errors.append(_missing_message(head, block, p, f))
        elif f.extra:
            notes.append(_extra_message(head, f))
    return errors, notes


def _quoted(names: Sequence[str]) -> str:
    return ", ".join(f"'{s}'" for s in names)


def _declared_text(f: FeedthroughFinding) -> str:
    return "feedthrough=ALL_INPUTS" if f.declared is None else f"feedthrough={f.declared!r}"


def _missing_message(head: str, block: Block, p: Params, f: FeedthroughFinding) -> str:
    port = next(pt for pt in block.outputs if pt.name == f.output)
    declared = block.feedthrough_of(port)
    fixed = tuple(pt.name for pt in block.inputs if pt.name in declared or pt.name in f.reads)
    size = block.port_size(port, p)

    def elements(els: tuple[int, ...]) -> str:
        if size == 1:
            return f"{f.output} reads"
        return ", ".join(f"{f.output}[{k}]" for k in els) + (" reads" if len(els) == 1 else " read")

    reads = "; ".join(f"{elements(els)} '{i}'" for i, els in f.elements.items())
    it = "it" if len(f.missing) == 1 else "them"
    cls = type(block)
    return (
        f"{head}: output '{f.output}' depends directly on input"
        f"{'' if len(f.missing) == 1 else 's'} {_quoted(f.missing)} (its traced code: {reads}), "
        f"but its Port declares {_declared_text(f)}, which leaves {it} out: an algebraic loop "
        f"through {it} would go unnoticed and the output could be computed before its input. "
        f"Fix the declaration in {cls.__module__}.{cls.__qualname__} (or what its configure "
        "sets): "
        f"Port('{f.output}', ..., feedthrough={fixed!r}), or feedthrough=ALL_INPUTS"
    )


def _extra_message(head: str, f: FeedthroughFinding) -> str:
    it = "it" if len(f.extra) == 1 else "them"
    return (
        f"{head}: output '{f.output}' declares {_declared_text(f)}, but its traced code (with "
        f"these parameters) does not read input{'' if len(f.extra) == 1 else 's'} "
        f"{_quoted(f.extra)}; kept as declared (conservative: a loop through {it} is reported "
        f"or iterated although the output does not depend on {it} directly; the trace gives "
        f"feedthrough={f.reads!r})"
    )
