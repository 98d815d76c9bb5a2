"""Small checks the scenario parsers share: numbers, unknown keys (with close matches), signal
references, each problem with its file and line.
"""

from __future__ import annotations

import difflib
import reprlib
from typing import Any

from cosim.engine.spec import (
    SignalRef,
    parse_ref,
)
from cosim.errors import Location, Problem
from cosim.scenario.yamlio import YMap


def is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def unknown_keys(node: YMap, allowed: tuple[str, ...], what: str, problems: list[Problem]):
    for k in node:
        if k not in allowed:
            close = difflib.get_close_matches(str(k), allowed, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            problems.append(
                Problem(
                    "unknown-key",
                    f"unknown key '{k}' in {what}{hint}; allowed: {', '.join(allowed)}",
                    node.where(k),
                )
            )


def signal_ref(value: Any, loc: Location, what: str, problems: list[Problem]) -> SignalRef | None:
    r = parse_ref(value)
    if r is None:
        problems.append(
            Problem(
                "signal",
                f"{what} {reprlib.repr(value)} is not a signal: expected "
                "'block.port', 'block.port[i]' or 'block.port[a:b]' (0-based)",
                loc,
            )
        )
    return r
