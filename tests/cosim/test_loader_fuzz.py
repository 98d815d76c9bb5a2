"""Property-based fuzzing of the loader: a mutated scenario gives a valid diagram or a
:class:`CosimError`, never another exception, and never hangs."""

from __future__ import annotations

import copy

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cosim import api
from cosim.errors import CosimError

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


def check(text: str) -> None:
    try:
        sc = api.loads(text, filename="fuzz.yaml")
        dg = api.validate(sc)
        api.simulate(dg)
    except CosimError:
        pass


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
