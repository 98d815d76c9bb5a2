"""Safe, bounded YAML loading that remembers where every key and item came from.

Mappings load as :class:`YMap` and sequences as :class:`YList`; both carry the
:class:`~cosim.errors.Location` of themselves and of each key/item, so that every validation
message can name the file and line. Loading is safe (no Python tags: PyYAML's SafeLoader) and
bounded: file size (never more than ``MAX_FILE_BYTES + 1`` bytes are read), number of aliases,
nesting depth, and the size after aliases are expanded (:data:`MAX_VALUES`, counted on the
composed nodes before anything is built, each shared node once, so a "billion laughs" file is
refused in milliseconds); a recursive alias (``&a [*a]``) is refused too. A loaded tree keeps
its aliases' sharing (one object for one anchor), and so do its copies (:func:`copy_tree`):
whoever changes a tree in place copies the containers on the path it changes
(:func:`copy_node`). Duplicate keys are errors. A file is text: control characters other
than tab, newline and carriage return are refused with their line, and so is anything that is
not a regular file (a FIFO, a device, a directory) or is made up by the kernel (``/proc``,
``/sys``).

One schema, YAML 1.2's core schema, serves scenario files and ``--set`` values alike, with no
YAML 1.1 surprises: only ``true``/``false`` (also ``True``, ``TRUE``, ...) are booleans,
``null``/``~``/nothing is null, decimal integers and floats (``1e-3``, ``.5``, ``.inf``,
``.nan``) are numbers (one beyond a double's range, ``1e400`` or an integer of 400 digits,
is refused: ``.inf`` is how infinity is written); ``0x10``, ``0o17``, ``1:00``, ``1_000``,
``yes``, ``on``, ``y`` and dates stay strings, so where a number is expected the usual
"expected a number" error names them. Tags beyond null, bool, int, float, str, seq and map
(``!!timestamp``, ``!!binary``, ``!!set``, Python's) are errors.
"""

from __future__ import annotations

import copy
import math
import os
import re
import stat
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from cosim.errors import Location, Problem, ScenarioError

MAX_FILE_BYTES = 1_000_000
MAX_ALIASES = 100
MAX_DEPTH = 50
#: values a tree may hold with its aliases expanded (each scalar, list, mapping and key is
#: one): far beyond any scenario, far below what would exhaust memory or time
MAX_VALUES = 1_000_000
BOUNDED_VALUES = "scenario files are bounded: refer to big lists or mappings fewer times"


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


def copy_node(node: Any) -> Any:
    """A shallow copy of one loaded mapping or list: a new container holding the same items,
    with its own key (item) locations and any other attribute the loader set. Anything else
    is returned as it is."""
    if isinstance(node, YMap):
        out: Any = YMap(node)
        out.loc, out.key_loc = node.loc, dict(node.key_loc)
        skip = ("loc", "key_loc")
    elif isinstance(node, YList):
        out = YList(node)
        out.loc, out.item_loc = node.loc, list(node.item_loc)
        skip = ("loc", "item_loc")
    else:
        return node
    for k, v in vars(node).items():
        if k not in skip:
            setattr(out, k, v)
    return out


def copy_tree(node: Any, memo: dict[int, Any] | None = None) -> Any:
    """A copy of a loaded tree: new mappings and lists (with their key and item locations),
    the same scalars and locations (never changed in place). A node the tree holds twice (an
    alias) is copied once and shared in the copy as in the original, so the work is the
    number of distinct nodes, never the size with aliases expanded (:data:`MAX_VALUES`)."""
    memo = {} if memo is None else memo
    done = memo.get(id(node))
    if done is not None:
        return done
    if isinstance(node, YMap | YList):
        out = copy_node(node)
        memo[id(node)] = out  # before the items: a tree that holds itself stays finite
        if isinstance(out, YMap):
            for k, v in out.items():
                out[k] = copy_tree(v, memo)
        else:
            out[:] = [copy_tree(v, memo) for v in out]
        return out
    if isinstance(node, dict | list):  # plain containers (not from a file)
        out = copy.deepcopy(node)
        memo[id(node)] = out
        return out
    return node


def tree_size_problem(
    node: Any, what: str, loc: Location | None = None, limit: int = MAX_VALUES
) -> Problem | None:
    """``None`` if the tree ``node`` holds at most ``limit`` values with its aliases expanded
    (each scalar, list, mapping and key one), else the problem, at the smallest mapping or
    list that goes over the limit (``what``, at ``loc`` if given, where that is the whole
    tree: ``"the merged scenario"``). Each shared node is counted once (memoized), so the
    count costs the number of distinct nodes; a tree that holds itself is a problem too."""
    sizes: dict[int, int] = {}
    open_: set[int] = set()

    def size(v: Any) -> int:
        if not isinstance(v, dict | list):
            return 1
        known = sizes.get(id(v))
        if known is not None:
            return known
        if id(v) in open_:
            raise _Over(v, -1)
        open_.add(id(v))
        n = 1 + (sum(1 + size(x) for x in v.values()) if isinstance(v, dict) else sum(map(size, v)))
        open_.discard(id(v))
        if n > limit:
            raise _Over(v, n)
        sizes[id(v)] = n
        return n

    try:
        size(node)
    except _Over as e:
        kind = "mapping" if isinstance(e.node, dict) else "list"
        whole = e.node is node
        if e.size < 0:
            msg = f"a {kind} in {what} contains itself: remove the recursive alias"
        else:
            msg = (
                f"{what if whole else 'this ' + kind} holds {e.size:,} values with its aliases "
                f"expanded, more than the limit of {limit:,}: {BOUNDED_VALUES}"
            )
        return Problem("yaml", msg, loc if whole and loc is not None else where(e.node))
    except RecursionError:
        return Problem("yaml", f"{what} is nested too deeply", loc or where(node))
    return None


class _Over(Exception):
    def __init__(self, node: Any, size: int):
        self.node, self.size = node, size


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
    open_anchors: dict[str, int] = {}  # anchors of the nodes being composed (an alias to one
    # of them is recursive)
    refs: dict[int, list[str]] = {}  # id(node) -> the aliases among its items (for messages)

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            state["aliases"] += 1
            ev = self.peek_event()
            if state["aliases"] > MAX_ALIASES:
                raise _Bounded(f"more than {MAX_ALIASES} aliases", ev.start_mark)
            if open_anchors.get(ev.anchor):
                raise _Bounded(
                    f"alias *{ev.anchor} is inside the node &{ev.anchor} names (a recursive "
                    "alias: the tree would contain itself); refer to another node",
                    ev.start_mark,
                    fix="",
                )
            if parent is not None:
                refs.setdefault(id(parent), []).append(ev.anchor)
        depth = getattr(self, "_depth", 0)
        if depth > MAX_DEPTH:
            raise _Bounded(f"nesting deeper than {MAX_DEPTH}", self.peek_event().start_mark)
        self._depth = depth + 1
        anchor = getattr(self.peek_event(), "anchor", None)
        if anchor is not None:
            open_anchors[anchor] = open_anchors.get(anchor, 0) + 1
        try:
            return yaml.SafeLoader.compose_node(self, parent, index)
        finally:
            self._depth = depth
            if anchor is not None:
                open_anchors[anchor] -= 1

    def compose_document(self):
        node = yaml.SafeLoader.compose_document(self)
        _check_expanded(self, node, refs)  # before anything is built from it
        return node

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
    Loader.compose_document = compose_document
    # the schema (module docstring): these resolvers replace PyYAML's YAML 1.1 ones, and
    # only these tags have a constructor (any other is "could not determine a constructor")
    Loader.yaml_implicit_resolvers = {}
    for tag, pattern, first in _SCHEMA:
        Loader.add_implicit_resolver(tag, pattern, first)
    Loader.yaml_constructors = {
        "tag:yaml.org,2002:null": _scalar(_NULL, lambda v: None, "null"),
        "tag:yaml.org,2002:bool": _scalar(_BOOL, lambda v: v.lower() == "true", "true or false"),
        "tag:yaml.org,2002:int": _scalar(_INT, _int, "a decimal integer"),
        "tag:yaml.org,2002:float": _scalar(_FLOAT, _float, "a decimal number"),
        "tag:yaml.org,2002:str": yaml.SafeLoader.construct_yaml_str,
        "tag:yaml.org,2002:seq": construct_yaml_seq,
        "tag:yaml.org,2002:map": construct_yaml_map,
        None: yaml.SafeLoader.construct_undefined,
    }
    return Loader


# YAML 1.2 core schema (patterns in ASCII digits: Python's int() and float() also take other
# scripts' digits and underscores)
_NULL = re.compile(r"^(?:~|null|Null|NULL|)$")
_BOOL = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_INT = re.compile(r"^[-+]?[0-9]+$")
_FLOAT = re.compile(
    r"^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?$|^[-+]?\.(?:inf|Inf|INF)$"
    r"|^\.(?:nan|NaN|NAN)$"
)
_DIGITS = list("-+0123456789")
_SCHEMA = (  # (tag, pattern, first characters); an int before a float: both match "12"
    ("tag:yaml.org,2002:null", _NULL, ["~", "n", "N", ""]),
    ("tag:yaml.org,2002:bool", _BOOL, list("tTfF")),
    ("tag:yaml.org,2002:int", _INT, _DIGITS),
    ("tag:yaml.org,2002:float", _FLOAT, [*_DIGITS, "."]),
    ("tag:yaml.org,2002:merge", re.compile(r"^(?:<<)$"), ["<"]),
)


def _float(v: str) -> float:
    low = v.lower()
    if low.endswith(".inf"):
        return -math.inf if low.startswith("-") else math.inf
    if low == ".nan":
        return math.nan
    f = float(v)
    if math.isinf(f):
        raise _OutOfRange(
            f"{_shown(v)} is beyond a double's range (about 1.8e308): write .inf for infinity, "
            "or a smaller number"
        )
    return f


#: digits of the largest double's integer part (1.8e308): a longer integer is beyond it
_FLOAT_DIGITS = len(str(int(sys.float_info.max)))


def _int(v: str) -> int:
    """A decimal integer within a double's range (every number in a scenario is used as a
    float or a small count: one beyond 1.8e308 is a mistake, and ``float()`` of it raises)."""
    digits = v.lstrip("+-").lstrip("0")
    if len(digits) <= _FLOAT_DIGITS:
        i = int(v, 10)
        if abs(i) <= sys.float_info.max:
            return i
    raise _OutOfRange(
        f"the integer {_shown(v)} ({len(digits)} digits) is beyond a double's range (about "
        "1.8e308): write a smaller number (or .inf for infinity)"
    )


def _shown(v: str, most: int = 40) -> str:
    """A scalar's text for a message, cut to ``most`` characters (a file may hold a scalar of
    a megabyte)."""
    return repr(v) if len(v) <= most else f"{v[: most // 2]!r}...{v[-8:]!r}"


class _OutOfRange(ValueError):
    """A number the schema recognises but no double holds; the message says so."""


def _scalar(pattern: re.Pattern, convert: Callable[[str], Any], expected: str) -> Callable:
    """The constructor of a scalar tag: ``convert(value)`` where ``pattern`` matches it, else
    an error (an explicit ``!!int 0x10`` as much as an implicit one)."""

    def construct(loader, node):
        value = loader.construct_scalar(node)
        if pattern.match(value):
            try:
                return convert(value)
            except _OutOfRange as e:
                raise _Bounded(str(e), node.start_mark, fix="") from None
            except ValueError:  # not expected: the pattern matched
                pass
        raise yaml.constructor.ConstructorError(
            None,
            None,
            f"{node.tag}: expected {expected}, got {_shown(value)}",
            node.start_mark,
        )

    return construct


class _Bounded(Exception):
    def __init__(self, what, mark, fix="scenario files are bounded; simplify the file"):
        self.what, self.mark = what, mark
        self.message = f"{what}: {fix}" if fix else what


def _check_expanded(loader: yaml.SafeLoader, root: yaml.Node | None, refs: dict) -> None:
    """Raise :class:`_Bounded` if the composed document ``root`` would hold more than
    :data:`MAX_VALUES` values, or nest deeper than :data:`MAX_DEPTH`, with its aliases
    expanded. Each node is counted once (an alias is the node it names: its count is
    remembered), so this costs the number of distinct nodes. A mapping's merge keys (``<<``)
    are resolved here (PyYAML's ``flatten_mapping``, which construction would call), each
    source counted first, so the mapping is counted as it will be built. The error is at the
    smallest list or mapping over the limit, naming the aliases among its items (``refs``:
    id(node) -> the anchors of its items that are aliases)."""
    counted: dict[int, tuple[int, int]] = {}  # id(node) -> (values, levels)

    def count(node: yaml.Node, depth: int) -> tuple[int, int]:
        known = counted.get(id(node))
        if known is None:
            if depth > MAX_DEPTH:
                raise _Bounded(
                    f"nesting deeper than {MAX_DEPTH} with its aliases expanded", node.start_mark
                )
            if isinstance(node, yaml.ScalarNode):
                known = (1, 1)
            else:
                mapping = isinstance(node, yaml.MappingNode)
                items = [n for pair in node.value for n in pair] if mapping else node.value
                sub = [count(item, depth + 1) for item in items]
                if mapping and any(k.tag == "tag:yaml.org,2002:merge" for k, _ in node.value):
                    loader.flatten_mapping(node)  # its sources are counted: each is bounded
                    sub = [count(n, depth + 1) for pair in node.value for n in pair]
                values = 1 + sum(v for v, _ in sub)
                levels = 1 + max((lv for _, lv in sub), default=0)
                if values > MAX_VALUES:
                    kind = "mapping" if mapping else "list"
                    via = ", ".join(f"*{a}" for a in dict.fromkeys(refs.get(id(node), ())))
                    raise _Bounded(
                        f"this {kind} holds {values:,} values with its aliases "
                        f"{f'({via}) ' if via else ''}expanded, more than the limit of "
                        f"{MAX_VALUES:,}",
                        node.start_mark,
                        fix=BOUNDED_VALUES,
                    )
                known = (values, levels)
            counted[id(node)] = known
        if depth + known[1] - 1 > MAX_DEPTH:
            raise _Bounded(
                f"nesting deeper than {MAX_DEPTH} with its aliases expanded", node.start_mark
            )
        return known

    if root is not None:
        count(root, 0)


class _Duplicate(Exception):
    def __init__(self, key, loc, first):
        self.key, self.loc, self.first = key, loc, first


# C0 controls but tab, newline and carriage return; DEL; C1 controls (NEL too); lone
# surrogates and the two non-characters PyYAML refuses (a str made in Python may hold them)
_FORBIDDEN = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f\ud800-\udfff\ufffe\uffff]")
_LINE_BREAK = re.compile(r"\r\n|[\n\r\u2028\u2029]")  # as the YAML reader counts lines


def _line_at(text: str, pos: int) -> int:
    """1-based line of character ``pos`` of ``text``."""
    return 1 + len(_LINE_BREAK.findall(text, 0, pos))


def _forbidden_character(text: str, filename: str) -> Problem | None:
    m = _FORBIDDEN.search(text)
    if m is None:
        return None
    ch = m.group()
    line = _line_at(text, m.start())
    start = max(text.rfind("\n", 0, m.start()), text.rfind("\r", 0, m.start())) + 1
    what = "control character" if ord(ch) < 0xA0 else "character"
    return Problem(
        "yaml",
        f"{what} '{repr(ch)[1:-1]}' (U+{ord(ch):04X}) at column {m.start() - start + 1}: a "
        "scenario file is text, and tab, newline and carriage return are the only control "
        "characters it may hold; remove it (write it as an escape such as \\t inside a "
        "double-quoted string if it is meant)",
        Location(filename, line),
    )


_INDEXED_SIGNAL = re.compile(r"[A-Za-z_]\w*\.\w+\[\d")  # a.q[0]: in a [...] list, a nested list


def _flow_hint(e: yaml.MarkedYAMLError, text: str) -> str:
    """What a user most likely got wrong in an inline ``{...}`` or ``[...]``: an indexed
    signal left unquoted inside a list, else a bracket left open or a comma missing."""
    msg = f"{e.context} {e.problem}"
    if "flow" not in msg:
        return ""
    mark = e.problem_mark or e.context_mark
    lines = text.splitlines()
    here = lines[mark.line] if mark is not None and mark.line < len(lines) else ""
    if "flow sequence" in msg and _INDEXED_SIGNAL.search(here):
        return " (a signal with [i] inside a [...] list must be quoted: ['a.q[0]', 'b.q[0]'])"
    opened = e.context_mark.line + 1 if e.context_mark is not None else None
    what = "{...}" if "mapping" in msg else "[...]"
    where = f" opened on line {opened}" if opened else ""
    return f" (is the {what}{where} closed, and are its entries separated by commas?)"


def load_yaml_text(text: str, filename: str = "<scenario>") -> Any:
    """Parse YAML ``text`` (the schema of the module docstring); raise :class:`ScenarioError`
    with file and line on any problem, never another exception."""
    if len(text) > MAX_FILE_BYTES or len(text.encode("utf-8", "surrogatepass")) > MAX_FILE_BYTES:
        raise ScenarioError(
            [Problem("yaml", f"file larger than {MAX_FILE_BYTES} bytes", Location(filename))]
        )
    bad = _forbidden_character(text, filename)
    if bad is not None:
        raise ScenarioError([bad])
    loader = None
    try:
        loader = _make_loader(filename)(text)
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
                    e.message,
                    Location(filename, e.mark.line + 1),
                )
            ]
        ) from None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line = mark.line + 1 if mark is not None else 0
        msg = " ".join(str(s) for s in (e.context, e.problem) if s) + _flow_hint(e, text)
        raise ScenarioError(
            [Problem("yaml", f"invalid YAML: {msg}", Location(filename, line))]
        ) from None
    except yaml.reader.ReaderError as e:  # a character the reader refuses (all are above)
        raise ScenarioError(
            [
                Problem(
                    "yaml",
                    f"a character at position {e.position} is not allowed in a scenario file: "
                    "remove it",
                    Location(filename, _line_at(text, e.position)),
                )
            ]
        ) from None
    except yaml.YAMLError as e:
        raise ScenarioError([Problem("yaml", f"invalid YAML: {e}", Location(filename))]) from None
    except RecursionError:
        raise ScenarioError([Problem("yaml", "nesting too deep", Location(filename))]) from None
    finally:
        if loader is not None:
            loader.dispose()


PSEUDO_FILESYSTEMS = ("/proc", "/sys")  # files the kernel makes up as they are read
_SPECIAL = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def read_bounded(path: str | Path) -> bytes:
    """The bytes of the regular file ``path``, at most ``MAX_FILE_BYTES`` of them (never more
    than ``MAX_FILE_BYTES + 1`` are read: a size reported 0, as in ``/proc``, proves nothing).
    Anything but a regular file, and files under ``/proc`` and ``/sys``, are refused unread;
    a FIFO is opened without waiting for a writer. Raises :class:`ScenarioError`."""
    p = Path(path)
    loc = Location(str(p))

    def refuse(kind: str, message: str) -> ScenarioError:
        return ScenarioError([Problem(kind, message, loc)])

    try:
        real = os.path.realpath(p)
    except (OSError, ValueError) as e:  # a NUL in the name
        raise refuse("file", f"not a usable file name ({e})") from None
    for root in PSEUDO_FILESYSTEMS:
        if real == root or real.startswith(root + os.sep):
            raise refuse(
                "file",
                f"a file under {root} is not a scenario file (the kernel makes it up as it is "
                "read): give the path of a YAML file",
            )
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    try:
        fd = os.open(p, flags | getattr(os, "O_BINARY", 0))
    except FileNotFoundError:
        raise refuse("file", "scenario file not found") from None
    except (OSError, ValueError) as e:
        raise refuse(
            "file", f"cannot read scenario file: {getattr(e, 'strerror', None) or e}"
        ) from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            what = next((w for test, w in _SPECIAL if test(mode)), "a special file")
            raise refuse("file", f"not a regular file ({what}): give the path of a YAML file")
        chunks: list[bytes] = []
        left = MAX_FILE_BYTES + 1
        while left > 0:
            chunk = os.read(fd, min(left, 1 << 16))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
    except OSError as e:
        raise refuse("file", f"cannot read scenario file: {e.strerror or e}") from None
    finally:
        os.close(fd)
    if left <= 0:
        raise refuse("yaml", f"file larger than {MAX_FILE_BYTES} bytes")
    return b"".join(chunks)


def load_yaml_file(path: str | Path) -> Any:
    """Load a YAML file (bounded, safe, with locations; see :func:`read_bounded`)."""
    p = Path(path)
    data = read_bounded(p)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(
            [
                Problem(
                    "file",
                    f"not UTF-8 text: byte 0x{data[e.start]:02x} cannot be decoded ({e.reason}); "
                    "save the file as UTF-8",
                    Location(str(p), data.count(b"\n", 0, e.start) + 1),
                )
            ]
        ) from None
    key = (str(p), text)
    doc = _PARSED.get(key)
    if doc is None:
        doc = load_yaml_text(text, str(p))
        _PARSED[key] = doc
        while len(_PARSED) > 64:
            _PARSED.pop(next(iter(_PARSED)))
    return copy_tree(doc)  # the caller's own tree: merging and overrides change it


#: parsed files by (name, text): a sweep loads the same few files for every run, and parsing
#: is most of a load (the file is still read each time, so an edit is seen)
_PARSED: dict[tuple[str, str], Any] = {}
