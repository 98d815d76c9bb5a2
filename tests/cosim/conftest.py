"""Helpers for engine tests: scenarios from YAML strings."""

from __future__ import annotations

import textwrap

import pytest

from cosim import api
from cosim.errors import ScenarioError


def scenario(text: str, **kw):
    return api.loads(textwrap.dedent(text), filename="test.yaml", **kw)


def problems_of(text: str) -> list:
    """All problems reported for a scenario text (parse or diagram stage)."""
    with pytest.raises(ScenarioError) as ei:
        api.validate(scenario(text))
    return ei.value.problems


@pytest.fixture
def make():
    return scenario
