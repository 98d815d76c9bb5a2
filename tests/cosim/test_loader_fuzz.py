"""Property-based fuzzing of the loader: a mutated scenario gives a valid diagram or a
:class:`CosimError`, never another exception, and never hangs; control characters, escape
sequences and odd ``extends`` paths included, and no message carries a raw control character
to the terminal."""

from __future__ import annotations

import contextlib
import copy
import os
import re
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cosim import api
from cosim.errors import CosimError, ScenarioError

# what no message may carry: C0 but newline (it separates a ScenarioError's problems), DEL, C1,
# and the bidirectional overrides that reorder what a terminal shows
RAW_CONTROL = re.compile(r"[\x00-\x09\x0b-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")
CONTROL_TEXT = [
    "\x00",
    "\x07",
    "\x1b[2J",
    "\x1b]0;title\x07",
    "\r",
    "\x0b",
    "\x7f",
    "\x85",
    "\x9b31m",
    "\u202e",
    "\u2028",
    "\ufeff",
]
ODD_PATHS = [
    "/etc/passwd",
    "/etc/shadow",
    "/proc/self/environ",
    "/proc/self/status",
    "/dev/zero",
    "/dev/stdin",
    "/dev/null",
    "/",
    "//",
    ".",
    "..",
    "",
    "~",
    "~/x.yaml",
    "../" * 30 + "etc/passwd",
    "sub/../../outside.yaml",
    "a\x00b.yaml",
    "\x1b[2J.yaml",
    "x" * 5000,
    "C:\\x.yaml",
    "\\\\server\\share\\x.yaml",
    "zero.yaml",
    "pipe.yaml",
    "loop.yaml",
    "outside_link.yaml",
    "sub",
    "sub/base.yaml",
    str(Path(__file__).resolve().parents[2] / "scenarios" / "demo" / "msd_pd.yaml"),
]

BASE = {
    "description": "fuzz base",
    "blocks": {
        "ref": {"type": "expression", "params": {"expr": "sin(2*t)"}},
        "pd": {"type": "pd_controller", "params": {"Kp": 10.0, "Kd": 1.0, "Tf": 0.01}},
        "plant": {
            "type": "mass_spring_damper",
            "params": {"m": 1.0, "k": 2.0},
            "initial": {"q": 0.1},
        },
        "s": {"type": "sum", "params": {"signs": "+-", "n": 1}},
        "g": {"type": "gain", "params": {"n": 1, "k": [0.5]}},
        "p": {
            "type": "fmu",
            "params": {
                "plant": "robot2dof",
                "parameters": {"alpha1": 0.07},
                "ports": {"tau": ["tau[1]", "tau[2]"]},
            },
            "initial": {"q": [0.1, 0.2]},
        },
    },
    "connections": [
        {"from": "ref.y", "to": "pd.r"},
        {"from": "plant.q", "to": "pd.q"},
        {"from": "pd.f", "to": "plant.f"},
        {"from": "plant.q[0]", "to": "s.u0"},
        {"from": "g.y", "to": "s.u1", "delayed": True, "initial": [0.0]},
        "s.y -> g.u",
    ],
    "solver": {
        "step": 0.01,
        "stop": 0.05,
        "algorithm": "jacobi",
        "record_every": 1,
        "loops": {"mode": "iterate", "tolerance": 1e-9},
    },
    "record": "all",
    "metrics": {"e": {"rmse": ["plant.q", "ref.y"]}},
    "plots": {"p": {"signals": ["plant.q", "ref.y"], "error": True}},
}

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-5, 5),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 10**7, 10**20, -(10**20), 1e300, -1e300, 1e-300]),
    st.text(max_size=12),
    st.sampled_from(CONTROL_TEXT),
    st.sampled_from(
        [
            "plant.q",
            "pd.f[0]",
            "x.y[9]",
            "gain",
            "sum",
            "0:1",
            "ref.y[0:1]",
            "mass_spring_damper",
            "iterate",
            "newton",
            "fixed_point",
            "gauss-seidel",
            "fmu",
            "robot2dof",
            "nosuch.fmu",
            "tau[1]",
            "q",
            "+-+",
            "sin(t)",
            "a -> b",
            "plant.q -> s.u1",
        ]
    ),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=8,
)


def paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from paths(v, (*prefix, i))


ALL_PATHS = [p for p in paths(BASE) if p]


def mutate(tree, path, value, delete):
    tree = copy.deepcopy(tree)
    node = tree
    for k in path[:-1]:
        node = node[k]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return tree


def no_raw_control(text: str) -> None:
    assert not RAW_CONTROL.search(text), f"raw control character in {text!r}"


def check(text: str) -> None:
    try:
        sc = api.loads(text, filename="fuzz.yaml")
        dg = api.validate(sc)
        rr, _ = api.simulate(dg)
    except CosimError as e:
        no_raw_control(str(e))
    else:
        no_raw_control(str(rr.error or ""))


@settings(max_examples=150, deadline=2000, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(st.tuples(st.sampled_from(ALL_PATHS), values, st.booleans()), min_size=1, max_size=3)
)
def test_structural_mutations(muts):
    tree = BASE
    for path, value, delete in muts:
        try:
            tree = mutate(tree, path, value, delete)
        except (KeyError, IndexError, TypeError):
            continue
    check(yaml.safe_dump(tree, sort_keys=False))


BASE_TEXT = yaml.safe_dump(BASE, sort_keys=False)


@settings(max_examples=150, deadline=2000, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(
        st.tuples(
            st.integers(0, len(BASE_TEXT) - 1),
            st.sampled_from(
                [
                    "",
                    ":",
                    "[",
                    "]",
                    "{",
                    "}",
                    "-",
                    " ",
                    "\n",
                    "&a",
                    "*a",
                    "!!python/name:os.system",
                    "\t",
                    "'",
                    "#",
                    "0",
                    "x",
                    ".",
                    "->",
                    *CONTROL_TEXT,
                    '"\\e[2J"',
                    '"\\a\\x1b\\u009b"',
                    "!!timestamp 2001-01-01",
                    "0x10",
                    "1:00",
                    "yes",
                ]
            ),
        ),
        min_size=1,
        max_size=4,
    )
)
def test_textual_mutations(edits):
    text = BASE_TEXT
    for pos, s in edits:
        pos = min(pos, len(text))
        text = text[:pos] + s + text[pos + 1 :]
    check(text)


def test_base_is_valid():
    dg = api.validate(api.loads(BASE_TEXT))
    rr, res = api.simulate(dg)
    assert rr.status == "complete"
    assert len(res.time) == 6


@pytest.fixture(scope="module")
def odd_tree(tmp_path_factory):
    """A scenario folder holding a good base, a FIFO, links to /dev/zero, outside and itself."""
    root = tmp_path_factory.mktemp("odd")
    (root / "outside.yaml").write_text("secret_key_do_not_print: 1\n", encoding="utf-8")
    sc = root / "sc"
    (sc / "sub").mkdir(parents=True)
    (sc / "sub" / "base.yaml").write_text(BASE_TEXT, encoding="utf-8")
    if hasattr(os, "mkfifo"):
        os.mkfifo(sc / "pipe.yaml")
    for name, target in (
        ("zero.yaml", Path("/dev/zero")),
        ("outside_link.yaml", root / "outside.yaml"),
        ("loop.yaml", sc / "loop.yaml"),
    ):
        with contextlib.suppress(OSError):  # no symlinks here
            (sc / name).symlink_to(target)
    return sc


@settings(
    max_examples=150,
    deadline=2000,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(
    st.lists(st.one_of(st.sampled_from(ODD_PATHS), st.text(max_size=20)), min_size=1, max_size=3),
    st.booleans(),
    st.sampled_from([None, ["/dev"], ["/proc"], [".."]]),
)
def test_odd_extends_paths(odd_tree, bases, as_list, allow):
    """Whatever ``extends`` names, loading gives a scenario or a ScenarioError (never another
    exception, never a hang on a FIFO or a device), and nothing from outside the allowed
    folders is read or shown."""
    ext = yaml.safe_dump({"extends": bases if as_list else bases[0]}, width=10_000)
    allow = [odd_tree / a for a in allow] if allow == [".."] else allow
    for load in (
        lambda: api.loads(ext + BASE_TEXT, base_dir=str(odd_tree), filename="fuzz.yaml"),
        lambda: _load_file(odd_tree, ext + BASE_TEXT, allow),
    ):
        try:
            load()
        except ScenarioError as e:
            no_raw_control(str(e))
            if allow is None:
                assert "secret_key" not in str(e)


def _load_file(folder: Path, text: str, allow):
    p = folder / "fuzz.yaml"
    p.write_text(text, encoding="utf-8")
    from cosim.scenario.loader import load_scenario

    return load_scenario(p, allow_extends=allow)
