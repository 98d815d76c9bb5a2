"""The error hierarchy of teleop-cosim.

Every error a user can cause (a bad scenario file, bad wiring, a run that blows up) is a
:class:`CosimError`. The CLI catches exactly this type and prints its message; anything else
escaping is a bug in teleop-cosim.

Messages quote strings from scenario files and FMUs (names, types, keys, values); none of
them may drive a terminal. :func:`printable` escapes what is not printable, and every error
here applies it when it is turned into text: a problem's message and file name whole, any
other error's message line by line (the line breaks the message itself puts between its
parts are kept).
"""

from __future__ import annotations

from dataclasses import dataclass, field


def printable(text: object) -> str:
    r"""``str(text)`` with every character that is not printable written as :func:`repr`
    writes it: control characters (ESC ``\x1b``, BEL ``\x07``, CR ``\r``, newline ``\n``,
    tab ``\t``, DEL, C1) and invisible format characters (U+202E ``\u202e``). Letters of any
    script stay readable; an already escaped text is returned unchanged.
    """
    s = str(text)
    if s.isprintable():
        return s
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in s)


class CosimError(Exception):
    """Base class of every error teleop-cosim raises on purpose. Its text is escaped line by
    line (:func:`printable`): nothing it carries can drive a terminal."""

    def __str__(self) -> str:
        return "\n".join(printable(line) for line in super().__str__().split("\n"))


@dataclass(frozen=True)
class Location:
    """A place in a scenario file: path and 1-based line (0 when unknown)."""

    file: str = "<scenario>"
    line: int = 0

    def __str__(self) -> str:
        return f"{self.file}:{self.line}" if self.line else self.file


@dataclass
class Problem:
    """One validation finding: where, what kind, and the message with the fix."""

    kind: str
    message: str
    where: Location = field(default_factory=Location)

    def __str__(self) -> str:
        """``file:line: kind: message``, escaped (:func:`printable`): one line whatever the
        message quotes."""
        return printable(f"{self.where}: {self.kind}: {self.message}")


class ScenarioError(CosimError):
    """A scenario that cannot be used; carries every problem found, reported at once."""

    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        n = len(self.problems)
        head = f"scenario has {n} problem{'s' if n != 1 else ''}:"
        super().__init__("\n".join([head, *(f"  {p}" for p in self.problems)]))

    @property
    def kinds(self) -> list[str]:
        return [p.kind for p in self.problems]


class AlgebraicLoopError(ScenarioError):
    """The feedthrough graph has a cycle that is neither delayed nor solved by iteration."""


class LoopConvergenceError(CosimError):
    """An algebraic loop solved by iteration did not converge at a communication point."""

    def __init__(self, t: float, loop: list[str], residual: float, iterations: int, hint: str):
        self.t, self.loop, self.residual, self.iterations = t, loop, residual, iterations
        super().__init__(
            f"algebraic loop {' -> '.join(loop)} did not converge at t={t:.6g} s: residual "
            f"{residual:.3g} after {iterations} iterations. {hint}"
        )


class BlockRuntimeError(CosimError):
    """A block failed while the diagram ran: which block, which operation, when, on what."""

    def __init__(
        self,
        block: str,
        operation: str,
        t: float,
        message: str,
        *,
        inputs: object = None,
        state: object = None,
    ):
        self.block, self.operation, self.t = block, operation, t
        self.inputs, self.state = inputs, state
        text = printable(f"block '{block}' failed in {operation} at t={t:.6g} s: {message}")
        if inputs is not None:
            text += f"\n  inputs: {printable(inputs)}"
        if state is not None:
            text += f"\n  state: {printable(state)}"
        super().__init__(text)


class NonFiniteError(CosimError):
    """A NaN or Inf appeared in an output or a state; names block, port and time."""

    def __init__(self, block: str, port: str, t: float, value: float):
        self.block, self.port, self.t, self.value = block, port, t, value
        super().__init__(
            f"non-finite value {value} in block '{block}', {port}, at t={t:.6g} s; the run "
            "stopped and "
            "everything recorded before is kept. Reduce the step "
            "(solver.step), raise the block's substeps, or check its parameters."
        )


class FMUError(CosimError):
    """An FMU could not be loaded, or an FMI call returned an error status."""


class RunInterrupted(CosimError):
    """The run was interrupted (Ctrl-C); results so far are kept."""
