"""Registry of block types by name (``type:`` in a scenario file)."""

from __future__ import annotations

import difflib
import importlib

from cosim.engine.block import Block

_REGISTRY: dict[str, type[Block]] = {}
_LOADED = False


def register(name: str):
    """Class decorator: make a block type available to scenarios as ``type: name``."""

    def deco(cls: type[Block]) -> type[Block]:
        if name in _REGISTRY and _REGISTRY[name] is not cls:
            raise ValueError(f"block type '{name}' registered twice")
        cls.type_name = name
        _REGISTRY[name] = cls
        return cls

    return deco


def _load() -> None:
    global _LOADED
    if not _LOADED:
        _LOADED = True
        importlib.import_module("blocks")
        importlib.import_module("cosim.fmi.block")
        importlib.import_module("cosim.fmi.model_exchange")


def block_types() -> dict[str, type[Block]]:
    """All registered block types, by name."""
    _load()
    return dict(sorted(_REGISTRY.items()))


def lookup(name: str) -> type[Block] | None:
    _load()
    return _REGISTRY.get(name)


def close_matches(name: str) -> list[str]:
    _load()
    return difflib.get_close_matches(name, list(_REGISTRY), n=3, cutoff=0.5)
