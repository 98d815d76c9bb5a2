"""Safe, bounded YAML loading that remembers where every key and item came from.

Mappings load as :class:`YMap` and sequences as :class:`YList`; both carry the
:class:`~cosim.errors.Location` of themselves and of each key/item, so that every validation
message can name the file and line. Loading is safe (no Python tags: PyYAML's SafeLoader) and
bounded: file size, number of aliases, nesting depth. Duplicate keys are errors.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from cosim.errors import Location, Problem, ScenarioError

MAX_FILE_BYTES = 1_000_000
MAX_ALIASES = 100
MAX_DEPTH = 50


class YMap(dict):
    """A dict with the location of the mapping (``loc``) and of each key (``key_loc``)."""

    loc: Location
    key_loc: dict[Any, Location]

    def where(self, key: Any) -> Location:
        return self.key_loc.get(key, self.loc)


class YList(list):
    """A list with the location of the sequence (``loc``) and of each item (``item_loc``)."""

    loc: Location
    item_loc: list[Location]

    def where(self, i: int) -> Location:
        return self.item_loc[i] if 0 <= i < len(self.item_loc) else self.loc


def where(node: Any, key: Any = None) -> Location:
    """Location of ``node[key]`` (or of ``node``) if known."""
    if key is not None and isinstance(node, YMap | YList):
        return node.where(key)
    return getattr(node, "loc", Location())


def ymap(items: dict, loc: Location) -> YMap:
    m = YMap(items)
    m.loc = loc
    m.key_loc = {k: loc for k in items}
    return m


def _make_loader(filename: str):
    class Loader(yaml.SafeLoader):
        pass

    state = {"aliases": 0}

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            state["aliases"] += 1
            if state["aliases"] > MAX_ALIASES:
                ev = self.peek_event()
                raise _Bounded(f"more than {MAX_ALIASES} aliases", ev.start_mark)
        depth = getattr(self, "_depth", 0)
        if depth > MAX_DEPTH:
            raise _Bounded(f"nesting deeper than {MAX_DEPTH}", self.peek_event().start_mark)
        self._depth = depth + 1
        try:
            return yaml.SafeLoader.compose_node(self, parent, index)
        finally:
            self._depth = depth

    def loc(node) -> Location:
        return Location(filename, node.start_mark.line + 1)

    def construct_mapping(self, node, deep=False):
        if not isinstance(node, yaml.MappingNode):
            raise yaml.constructor.ConstructorError(
                None, None, f"expected a mapping, found {node.id}", node.start_mark
            )
        self.flatten_mapping(node)
        m = YMap()
        m.loc = loc(node)
        m.key_loc = {}
        for key_node, value_node in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                hash(key)
            except TypeError:
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping",
                    node.start_mark,
                    "unhashable key",
                    key_node.start_mark,
                ) from None
            if key in m:
                raise _Duplicate(key, loc(key_node), m.key_loc[key])
            m[key] = self.construct_object(value_node, deep=True)
            m.key_loc[key] = loc(key_node)
        return m

    def construct_yaml_map(self, node):
        yield construct_mapping(self, node, deep=True)

    def construct_yaml_seq(self, node):
        seq = YList()
        seq.loc = loc(node)
        seq.item_loc = [loc(n) for n in node.value]
        yield seq
        seq.extend(self.construct_object(n, deep=True) for n in node.value)

    Loader.compose_node = compose_node
    # YAML 1.2 floats: PyYAML (YAML 1.1) reads 1e-3 and 1.0e5 as strings
    Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789."))
    Loader.add_constructor("tag:yaml.org,2002:map", construct_yaml_map)
    Loader.add_constructor("tag:yaml.org,2002:seq", construct_yaml_seq)
    return Loader


_FLOAT_12 = re.compile(
    r"^[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?$|^[-+]?\.(?:inf|Inf|INF)$"
    r"|^\.(?:nan|NaN|NAN)$"
)


class _Bounded(Exception):
    def __init__(self, what, mark):
        self.what, self.mark = what, mark


class _Duplicate(Exception):
    def __init__(self, key, loc, first):
        self.key, self.loc, self.first = key, loc, first


def load_yaml_text(text: str, filename: str = "<scenario>") -> Any:
    """Parse YAML ``text``; raise :class:`ScenarioError` with file and line on any problem."""
    if len(text.encode("utf-8", "surrogatepass")) > MAX_FILE_BYTES:
        raise ScenarioError(
            [Problem("yaml", f"file larger than {MAX_FILE_BYTES} bytes", Location(filename))]
        )
    loader = _make_loader(filename)(text)
    try:
        return loader.get_single_data()
    except _Duplicate as e:
        raise ScenarioError(
            [
                Problem(
                    "duplicate-key",
                    f"key '{e.key}' appears twice (first at line {e.first.line}); a mapping "
                    "key may appear once: remove or rename one",
                    e.loc,
                )
            ]
        ) from None
    except _Bounded as e:
        raise ScenarioError(
            [
                Problem(
                    "yaml",
                    f"{e.what}: scenario files are bounded; simplify the file",
                    Location(filename, e.mark.line + 1),
                )
            ]
        ) from None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line = mark.line + 1 if mark is not None else 0
        msg = " ".join(str(s) for s in (e.context, e.problem) if s)
        if "flow" in msg:
            msg += " (a signal with [i] inside a [...] list must be quoted: ['a.q[0]', 'b.q[0]'])"
        raise ScenarioError(
            [Problem("yaml", f"invalid YAML: {msg}", Location(filename, line))]
        ) from None
    except yaml.YAMLError as e:
        raise ScenarioError([Problem("yaml", f"invalid YAML: {e}", Location(filename))]) from None
    except RecursionError:
        raise ScenarioError([Problem("yaml", "nesting too deep", Location(filename))]) from None
    finally:
        loader.dispose()


def load_yaml_file(path: str | Path) -> Any:
    """Load a YAML file (bounded, safe, with locations)."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ScenarioError(
                [Problem("yaml", f"file larger than {MAX_FILE_BYTES} bytes", Location(str(p)))]
            )
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(
            [Problem("file", "scenario file not found", Location(str(p)))]
        ) from None
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(
            [Problem("file", f"cannot read scenario file: {e}", Location(str(p)))]
        ) from None
    return load_yaml_text(text, str(p))
