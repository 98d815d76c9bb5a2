"""Test-wide checks."""

from __future__ import annotations

import os

# The tests' linear algebra is many small matrices: OpenBLAS's threads only contend for the
# two cores (2-4x slower analysis tests under load); set before numpy is first imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest

from cosim.engine.master import Master


@pytest.fixture(autouse=True)
def code_generation_never_fails_silently(monkeypatch):
    """The master falls back to the interpreter if generating code fails (a user's run must
    not be lost to a generator bug); in the tests that fallback is itself a failure."""
    compile_ = Master._compile

    def strict(self):
        compile_(self)
        assert "code generation failed" not in self.engine_note, self.engine_note

    monkeypatch.setattr(Master, "_compile", strict)
