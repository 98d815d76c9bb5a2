"""Output dependencies that a block assumes rather than declares: an FMU whose model
description leaves ``<ModelStructure>`` output dependencies out is taken as "every output
depends on every input" (``cosim.fmi.block``: such ports are listed in its ``assumed``).

That assumption is safe for the output pass but not for the run: the schedule follows the
feedthrough graph, and an output taken as feedthrough that is not changes it. A false
algebraic loop is iterated to the exact values (the master's loop solver takes ``G(z)``
itself where the loop's outputs do not move with its unknowns), but under Gauss-Seidel
coupling a block in a loop passes on after its step only the outputs that depend on its state
alone (``engine/schedule.py``): the FMU's fresh outputs then reach the blocks stepping after
it one step late, and the run is not the run with the dependencies declared (the flagship with
a swapped slave diverges at t = 6.5 ms). So, before a loop is iterated (:func:`settle`):

- a block with ``probe_feedthrough: true`` takes its probe's result as the declaration;
- a loop through assumed dependencies is probed (the FMU's ``probe``: a short-lived instance
  at the first communication point): where the probe confirms every assumed dependency, the
  loop is real and is iterated; where it refutes one, or the FMU cannot be probed, the
  scenario is refused naming ``feedthrough:`` with what the probe found.

The blocks' hooks are looked up by name (``assumed``, ``probe``, ``declare``): the engine
knows no FMU.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from cosim.errors import AlgebraicLoopError, CosimError, Problem, ScenarioError


def _fmu_name(node: Any) -> str:
    info = getattr(node.block, "info", None)
    path = getattr(info, "path", None)
    return f"FMU {path.name}" if path is not None else node.block.type_name


def _declaration(deps: dict[str, tuple[str, ...]], ports: tuple[str, ...]) -> str:
    return "{" + ", ".join(f"{o}: [{', '.join(deps.get(o, ()))}]" for o in ports) + "}"


def _assumed_in(node: Any, loop: list[tuple[str, str]]) -> tuple[str, ...]:
    """The outputs of ``node`` in ``loop`` with assumed dependencies, in port order."""
    inside = {p for b, p in loop if b == node.name}
    return tuple(
        o.name
        for o in node.block.outputs
        if o.name in inside and o.name in getattr(node.block, "assumed", ())
    )


def loop_hint(dg: Any, loop: list[tuple[str, str]]) -> str:
    """The fix for an FMU in ``loop`` whose outputs there have no declared dependencies
    (empty if none): the ``feedthrough:`` override, which the loop error appends."""
    hints = []
    for name in dict.fromkeys(b for b, _ in loop):
        node = dg.nodes[name]
        ports = _assumed_in(node, loop)
        if ports:
            hints.append(
                f"block '{name}' ({_fmu_name(node)}) declares no dependencies for "
                f"{', '.join(ports)}, so {'it is' if len(ports) == 1 else 'they are'} taken "
                "as depending on every input; if that is not so, give them beside its ports: "
                f"feedthrough: {_declaration({}, ports)} (the inputs each depends on, [] for "
                "none), or probe_feedthrough: true to probe them"
            )
    return (". " + "; ".join(hints)) if hints else ""


def _probe(node: Any, t0: float) -> dict[str, tuple[str, ...]]:
    return node.block.probe(node.params, node.x0 or {}, t0)


def settle(dg: Any, find_loops: Callable[[Any], list]) -> list:
    """The diagram's algebraic loops once assumed dependencies are dealt with (see the
    module's docstring); raises :class:`~cosim.errors.ScenarioError` for a block whose
    probe was asked for and failed, :class:`~cosim.errors.AlgebraicLoopError` for a loop
    to iterate whose assumed dependencies the probe refutes or cannot check."""
    sc = dg.scenario
    t0 = float(sc.solver.start or 0.0)
    problems: list[Problem] = []
    for name, node in dg.nodes.items():
        blk = node.block
        if not getattr(blk, "assumed", ()) or not getattr(node.params, "probe_feedthrough", 0):
            continue
        try:
            deps = _probe(node, t0)
        except CosimError as e:
            problems.append(
                Problem(
                    "feedthrough",
                    f"block '{name}' ({_fmu_name(node)}): "
                    f"probe_feedthrough: the FMU could not be probed ({e}); give "
                    f"feedthrough: {_declaration({}, blk.assumed)} instead",
                    node.loc,
                )
            )
            continue
        dg.notes.append(
            f"{node.loc}: note: block '{name}': probe_feedthrough: took "
            f"feedthrough: {_declaration(deps, blk.assumed)} from a probe at t={t0:g} s"
        )
        blk.declare(deps)
    if problems:
        raise ScenarioError(problems)
    loops = find_loops(dg)
    if not loops or sc.solver.loops.mode != "iterate":
        return loops
    for loop in loops:
        for name in dict.fromkeys(b for b, _ in loop):
            node = dg.nodes[name]
            ports = _assumed_in(node, loop)
            if not ports:
                continue
            head = (
                f"block '{name}' ({_fmu_name(node)}) declares no output dependencies, so "
                f"{', '.join(ports)} {'is' if len(ports) == 1 else 'are'} taken as depending "
                "on every input, which makes an algebraic loop through blocks "
                + ", ".join(dict.fromkeys(b for b, _ in loop))
            )
            ins = [p.name for p in node.block.inputs]
            try:
                deps = _probe(node, t0)
            except CosimError as e:
                problems.append(
                    Problem(
                        "algebraic-loop",
                        f"{head}. The FMU could not be probed "
                        f"at t={t0:g} s ({e}): give feedthrough: {_declaration({}, ports)} "
                        "beside its ports, with the inputs each output depends on ([] for "
                        "none)",
                        node.loc,
                    )
                )
                continue
            shown = [
                f"{o} does not change with {', '.join(i for i in ins if i not in deps[o])}"
                for o in node.block.assumed
                if set(deps[o]) != set(ins)
            ]
            if shown:
                problems.append(
                    Problem(
                        "algebraic-loop",
                        f"{head}. Probing at the first "
                        f"communication point (t={t0:g} s) shows: {'; '.join(shown)}. "
                        "Iterating a loop the FMU may not have changes the run (its "
                        "outputs reach the blocks stepping after it a step late): give "
                        f"feedthrough: {_declaration(deps, node.block.assumed)} beside "
                        "its ports (what the probe found), probe_feedthrough: true to "
                        "take the probe as the declaration, or the inputs each output "
                        "does depend on",
                        node.loc,
                    )
                )
    if problems:
        raise AlgebraicLoopError(problems)
    return loops


def assumption_notes(dg: Any) -> list[str]:
    """``cosim validate``'s notes on the outputs still taken as depending on every input,
    each with what a probe at the first communication point shows (a short-lived instance
    of the FMU; one that cannot be probed is said so)."""
    t0 = float(dg.scenario.solver.start or 0.0)
    out = []
    for name, node in dg.nodes.items():
        ports = tuple(getattr(node.block, "assumed", ()))
        if not ports:
            continue
        ins = [p.name for p in node.block.inputs]
        try:
            deps = _probe(node, t0)
            shown = [
                f"{o} does not change with {', '.join(i for i in ins if i not in deps[o])}"
                for o in ports
                if set(deps[o]) != set(ins)
            ]
            found = (
                f"probing at t={t0:g} s shows: {'; '.join(shown)}; feedthrough: "
                f"{_declaration(deps, ports)} is what it found"
                if shown
                else f"probing at t={t0:g} s confirms it"
            )
        except CosimError as e:
            found = f"the FMU could not be probed ({e})"
        out.append(
            f"{node.loc}: note: block '{name}' ({_fmu_name(node)}) declares no output "
            f"dependencies for {', '.join(ports)}: each is taken as depending on every input; "
            f"if that is not so, give feedthrough: {{output: [inputs]}} beside its ports; {found}"
        )
    return out
