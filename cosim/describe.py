"""What the command line shows of blocks and diagrams: a block type described (ports, sizes,
feedthrough, parameters, states, and whether the compiled engine inlines it: ``cosim blocks
TYPE``) and a wired diagram as Graphviz DOT (``cosim graph``)."""

from __future__ import annotations

import contextlib

from cosim.errors import CosimError


def describe_block(name: str, cls) -> str:
    import inspect

    blk = cls()
    p, _ = blk.resolve_params({})
    with contextlib.suppress(CosimError):
        blk.configure(name, p, ".")
    lines = [f"{name} ({cls.kind}): {cls.__module__}.{cls.__name__}", ""]
    lines += ["  " + s for s in inspect.cleandoc(cls.__doc__ or "").splitlines()]

    def size(port):
        try:
            return str(blk.port_size(port, p))
        except (AttributeError, TypeError, ValueError):
            return str(port.size)

    lines += ["", "inputs:"]
    for port in blk.inputs:
        d = "" if port.default is None else f"  default {port.default}"
        lines.append(f"  {port.name}[{size(port)}]{d}  {port.doc}")
    if not blk.inputs:
        lines.append("  (none)")
    lines += ["outputs (feedthrough = inputs an output depends on directly):"]
    for port in blk.outputs:
        ft = ", ".join(blk.feedthrough_of(port)) or "none"
        lines.append(f"  {port.name}[{size(port)}]  feedthrough: {ft}  {port.doc}")
    lines += ["parameters:"]
    for s in blk.params:
        extra = f" one of {', '.join(s.choices)}" if s.choices else ""
        lines.append(f"  {s.name} = {s.default!r}  ({s.kind}{extra})  {s.doc}")
    if not blk.params:
        lines.append("  (none)")
    if blk.states:
        lines += ["states (initial: {name: value}):"]
        for s in blk.states:
            lines.append(f"  {s.name}[{s.size}] = {s.default!r}  {s.doc}")
    lines += ["compiled engine (with the default parameters):", "  " + _compiled_as(blk, p)]
    return "\n".join(lines)


def _compiled_as(blk, p) -> str:
    """Whether the compiled engine inlines the block's methods or calls them."""
    from cosim.compiled.trace import trace_block
    from cosim.engine.block import ExternalStateBlock

    if isinstance(blk, ExternalStateBlock):
        return "called (an FMU): the diagram runs as generated Python, not C"
    try:
        sizes = [blk.port_size(port, p) for port in blk.inputs]
        n_x = len(blk.initial_state(p, {})) if blk.has_state else 0
        tb = trace_block(blk, p, sizes, n_x, 1e-3)
    except Exception as e:  # a block whose defaults cannot be traced at all
        return f"not checked ({type(e).__name__})"
    parts = [
        f"{what} {'inlined' if fn is not None else 'called'}"
        for what, fn in (("output", tb.output), ("step", tb.step))
        if what == "output" or blk.has_state
    ]
    tail = (
        ""
        if all("inlined" in x for x in parts)
        else " (a called method keeps the diagram in Python)"
    )
    return ", ".join(parts) + tail


def to_dot(dg) -> str:
    """The wired diagram in Graphviz DOT: record nodes with ports, delayed wires dashed,
    wires inside algebraic loops red."""
    in_loop = {(b, p) for loop in dg.loops for b, p in loop}

    def esc(s: str) -> str:
        return s.replace('"', r"\"").replace("{", r"\{").replace("}", r"\}").replace("|", r"\|")

    lines = [
        "digraph cosim {",
        "  rankdir=LR;",
        "  node [shape=record, fontsize=10];",
        "  edge [fontsize=8];",
    ]
    for name, n in dg.nodes.items():
        ins = "|".join(f"<i_{p.name}> {p.name}" for p in n.block.inputs)
        outs = "|".join(f"<o_{p.name}> {p.name}" for p in n.block.outputs)
        label = f"{{{{{ins}}}|{esc(name)}\\n({n.block.type_name})|{{{outs}}}}}"
        lines.append(f'  "{name}" [label="{label}"];')
    for w in dg.wires:
        sn, dn = dg.nodes[w.src], dg.nodes[w.dst]
        sp, dp = sn.block.outputs[w.src_port].name, dn.block.inputs[w.dst_port].name
        attrs = []
        if w.delayed:
            attrs.append('style=dashed, label="z^-1"')
        if (w.src, sp) in in_loop:
            attrs.append("color=red")
        a = f" [{', '.join(attrs)}]" if attrs else ""
        lines.append(f'  "{w.src}":o_{sp} -> "{w.dst}":i_{dp}{a};')
    lines.append("}")
    return "\n".join(lines) + "\n"
