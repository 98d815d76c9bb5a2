"""FMI variable types and the diagram's floats: the checked conversions of inputs, outputs
and start values of every FMI 2 / FMI 3 type, scalars and FMI 3 arrays (the rules are listed
in :mod:`cosim.fmi.model`), and the sizes of arrays whose dimensions a structural parameter
gives."""

from __future__ import annotations

import math
import struct
from typing import Any

INT_RANGES = {
    "Integer": (-(2**31), 2**31 - 1),
    **{f"Int{b}": (-(2 ** (b - 1)), 2 ** (b - 1) - 1) for b in (8, 16, 32, 64)},
    **{f"UInt{b}": (0, 2**b - 1) for b in (8, 16, 32, 64)},
}
FLOAT_TYPES = ("Real", "Float64", "Float32")
NUMERIC_TYPES = (*FLOAT_TYPES, *INT_RANGES, "Boolean", "Enumeration")
PARAMETER_ONLY_TYPES = ("String", "Binary")


def fmi_suffix(typ: str, fmi_version: int) -> str:
    """The FMI function suffix of a type: ``fmi2SetInteger`` for an FMI 2 Enumeration,
    ``fmi3SetInt64`` for an FMI 3 one, else the type's own name."""
    if typ == "Enumeration":
        return "Integer" if fmi_version == 2 else "Int64"
    return typ


def int_range(v: Any, fmi_version: int) -> tuple[int, int]:
    return INT_RANGES[fmi_suffix(v.type, fmi_version)]


def enum_items(v: Any) -> list[tuple[int, str]]:
    """(value, name) of an Enumeration variable's declared items (empty if none listed)."""
    dt = getattr(v, "declaredType", None)
    items = getattr(dt, "items", None) or []
    return sorted((int(i.value), i.name) for i in items if i.value is not None)


def allowed(v: Any, fmi_version: int) -> str:
    """What an input or start value of ``v`` may be, in words."""
    if v.type == "Boolean":
        return "0 or 1 (false or true)"
    if v.type == "Float32":
        return "a number within float32's range (+-3.4028235e38)"
    if v.type in FLOAT_TYPES:
        return "a number"
    if v.type == "Enumeration" and (items := enum_items(v)):
        return "one of the enumeration's values " + ", ".join(f"{n} ({m})" for n, m in items)
    lo, hi = int_range(v, fmi_version)
    bits = (hi - lo).bit_length()
    return f"{'an unsigned' if lo == 0 else 'a'} {bits}-bit integer in [{lo}, {hi}]"


def to_fmi(v: Any, fmi_version: int, x: Any) -> Any:
    """The diagram's number ``x`` as the value for ``v``'s typed setter (float, int or
    bool), or ValueError with :func:`allowed` when it is not one (see the module's rules)."""
    t = v.type
    if t in ("Real", "Float64"):
        return float(x)
    if t == "Float32":
        x = float(x)
        if math.isinf(struct.unpack("f", struct.pack("f", x))[0]) and not math.isinf(x):
            raise ValueError(allowed(v, fmi_version))
        return x
    if isinstance(x, int):
        n = x
    elif isinstance(x, float) and x.is_integer():
        n = int(x)
    else:
        try:
            xf = float(x)
        except (TypeError, ValueError):
            raise ValueError(allowed(v, fmi_version)) from None
        if not xf.is_integer():
            raise ValueError(allowed(v, fmi_version))
        n = int(xf)
    if t == "Boolean":
        if n not in (0, 1):
            raise ValueError(allowed(v, fmi_version))
        return bool(n)
    lo, hi = int_range(v, fmi_version)
    items = enum_items(v) if t == "Enumeration" else []
    if not lo <= n <= hi or (items and n not in {k for k, _ in items}):
        raise ValueError(allowed(v, fmi_version))
    return n


def start_value(v: Any, fmi_version: int, val: Any) -> Any:
    """A scalar start value from the scenario as the value for ``v``'s typed setter, or
    ValueError saying what it expects (an array's elements go through here one by one,
    see :func:`array_start`)."""
    t = v.type
    if t == "String":
        if not isinstance(val, str):
            raise ValueError("expects a string (quote it)")
        return val
    if t == "Binary":
        if isinstance(val, bytes):
            return val
        try:
            return bytes.fromhex(val)
        except (TypeError, ValueError):
            raise ValueError("expects bytes as a hex string such as '0a1b'") from None
    if t not in NUMERIC_TYPES:
        raise ValueError(f"has type {t}, which cannot be set")
    if t == "Enumeration" and isinstance(val, str):
        for n, name in enum_items(v):
            if name == val:
                return n
    if (isinstance(val, bool) and t != "Boolean") or not isinstance(val, int | float):
        raise ValueError(f"expects {allowed(v, fmi_version)}")
    try:
        return to_fmi(v, fmi_version, val)
    except ValueError as e:
        raise ValueError(f"expects {e}") from None


def shape_text(shape: tuple[int, ...]) -> str:
    return "[" + ",".join(map(str, shape)) + "]"


def _flatten(val: Any, shape: tuple[int, ...], where: str) -> list:
    """Row-major elements of a nested list of exactly ``shape``, or ValueError."""
    if not shape:
        if isinstance(val, list | tuple):
            raise ValueError(f"has a list at {where or 'the top'} where a value belongs")
        return [val]
    if not isinstance(val, list | tuple) or len(val) != shape[0]:
        got = f"{len(val)} entries" if isinstance(val, list | tuple) else repr(val)[:30]
        raise ValueError(f"needs {shape[0]} entries at {where or 'the top level'}, got {got}")
    return [x for i, e in enumerate(val) for x in _flatten(e, shape[1:], f"{where}[{i}]")]


def array_start(v: Any, fmi_version: int, val: Any, shape: tuple[int, ...]) -> list:
    """An FMI 3 array's start value from the scenario (a flat list of all its values in
    row-major order, or a nested list of its shape) as the list for the typed setter, or
    ValueError saying what it expects (the first bad element named by its flat index)."""
    n = math.prod(shape)
    expect = f"is an array {shape_text(shape)}: expects a list of {n} values"
    if len(shape) > 1:
        expect += f" or a nested list of shape {shape_text(shape)}"
    if not isinstance(val, list | tuple):
        raise ValueError(expect)
    if any(isinstance(x, list | tuple) for x in val) or len(shape) == 1:
        try:
            flat = _flatten(val, shape, "")
        except ValueError as e:
            if len(val) == n and len(shape) > 1:
                raise ValueError(f"{expect}; a nested list {e}") from None
            raise ValueError(f"{expect}; {e}") from None
    elif len(val) == n:
        flat = list(val)
    else:
        raise ValueError(f"{expect}, got {len(val)}")
    out = []
    for i, x in enumerate(flat):
        try:
            out.append(start_value(v, fmi_version, x))
        except ValueError as e:
            raise ValueError(f"element [{i}] {e}") from None
    return out


def md_starts(v: Any, n: int) -> list[str] | None:
    """The model description's start of ``v`` as ``n`` texts (an FMI 3 array's start is a
    space-separated list; one value fills every element), or None (none, or not ``n``)."""
    s = v.start
    if s is None:
        return None
    if not getattr(v, "dimensions", None):
        return [str(s)] if n == 1 else None
    parts = str(s).split()
    if len(parts) == n:
        return parts
    return parts * n if len(parts) == 1 else None


def _md_float(v: Any, s: str) -> float | None:
    if v.type == "Boolean":
        return 1.0 if s.strip().lower() in ("true", "1") else 0.0
    try:
        return float(int(s)) if v.type not in FLOAT_TYPES else float(s)
    except ValueError:
        return None


def start_floats(v: Any, n: int = 1) -> list[float] | None:
    """The model description's start value of a numeric variable of ``n`` values (1 for a
    scalar, the resolved size for an array) as the diagram's floats, or None."""
    parts = md_starts(v, n)
    if parts is None:
        return None
    vals = [_md_float(v, s) for s in parts]
    return None if any(x is None for x in vals) else vals  # type: ignore[return-value]


def start_float(v: Any) -> float | None:
    """The model description's start value of a numeric scalar as the diagram's float."""
    if getattr(v, "dimensions", None):
        return None
    vals = start_floats(v, 1)
    return vals[0] if vals else None
