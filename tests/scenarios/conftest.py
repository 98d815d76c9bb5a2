"""Helpers shared by the scenario tests."""

from __future__ import annotations


def leaves(node, path=()):
    """The key paths of a YAML tree's leaves."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield from leaves(v, (*path, k))
    else:
        yield path
