"""Helpers shared by the block tests."""

from __future__ import annotations

import numpy as np

from tests.cosim.conftest import scenario
from tests.cosim.test_codegen import run_both, same_bits


def engines_agree(text: str, *, c: bool = True) -> None:
    """``text`` runs to the same bits in the interpreter, the generated Python and C, under
    both master algorithms, with every block traced (none called as a method); ``c``: the
    compiled run is C (not the generated Python)."""
    for algorithm in ("gauss-seidel", "jacobi"):
        sc = scenario(text, overrides=[f"solver.algorithm={algorithm}"])
        runs = run_both(sc, ("interpreted", "python", "compiled"))
        ref = np.frombuffer(runs["interpreted"][1].data)
        for engine in ("python", "compiled"):
            m, rr = runs[engine]
            assert rr.status == "complete", (engine, rr.error)
            assert same_bits(ref, np.frombuffer(rr.data)), (algorithm, engine)
            assert not m.compiled.called, m.compiled.called
        assert runs["compiled"][0].engine_used == ("c" if c else "python")
