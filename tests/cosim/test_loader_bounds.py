"""Scenario files that would take unbounded time or memory, and numbers no double holds, are
refused with file, line and what to do: alias bombs ("billion laughs"), nesting through
aliases, recursive aliases, extends of many bases, huge numbers in YAML and in expressions.
Also: the tree's sharing is kept by copies and overrides, the solver settings' table, and the
notes on FMUs loaded from outside the scenario's folder.

The bombs run ``cosim validate`` in a subprocess with a time limit (a hang fails the test
with ``TimeoutExpired``, not a timing assertion on speed).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from cosim import api
from cosim.errors import ScenarioError
from cosim.scenario import loader
from cosim.scenario.expr import ExpressionError, checked, compile_expr
from cosim.scenario.overrides import apply_overrides
from cosim.scenario.yamlio import MAX_VALUES, YMap, copy_tree, load_yaml_file, load_yaml_text

ROOT = Path(__file__).resolve().parents[2]
TIME_LIMIT_S = 5

BASE = """\
blocks:
  ref: {type: expression, params: {expr: "sin(t)"}}
  g: {type: gain, params: {k: [2.0]}}
connections:
  - ref.y -> g.u
solver: {step: 0.01, stop: 0.1}
"""


def lines_bomb(levels: int = 9, width: int = 9, mapping: bool = False) -> str:
    """The classic "billion laughs": each level ``width`` aliases of the one before."""
    if mapping:
        out = ["l0: &l0 {" + ", ".join(f"k{j}: x" for j in range(width)) + "}"]
        row = "l{i}: &l{i} {{" + ", ".join(f"k{j}: *l{{p}}" for j in range(width)) + "}}"
    else:
        out = ["l0: &l0 [" + ", ".join(["x"] * width) + "]"]
        row = "l{i}: &l{i} [" + ", ".join(["*l{p}"] * width) + "]"
    out += [row.format(i=i, p=i - 1) for i in range(1, levels)]
    return "\n".join(out) + "\n"


def validate_cli(path: Path, *args: str) -> str:
    """``cosim validate path``'s output; it must exit 1 within the time limit, no traceback."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run(
        [sys.executable, "-m", "cosim", "validate", str(path), *args],
        capture_output=True,
        text=True,
        timeout=TIME_LIMIT_S,
        cwd=ROOT,
        env=env,
    )
    out = r.stdout + r.stderr
    assert r.returncode == 1, out
    assert "Traceback" not in out, out
    return out


# --------------------------------------------------------------------------------------------
# alias bombs and their neighbours, from the command line


@pytest.mark.parametrize(
    "body, line, pattern",
    [
        pytest.param(
            lines_bomb(), 7, r"this list holds 5,380,840 values with its aliases \(\*l5\)",
            id="billion-laughs-lists",
        ),
        pytest.param(
            lines_bomb(mapping=True), 6, r"this mapping holds [\d,]+ values with its aliases",
            id="billion-laughs-mappings",
        ),
        pytest.param(
            "a: &a [x]\n"
            + "".join(f"d{i}: &d{i} " + "[" * 40 + f"*{'a' if i == 0 else f'd{i - 1}'}"
                      + "]" * 40 + "\n" for i in range(30)),
            2, r"nesting deeper than 50 with its aliases expanded",
            id="deep-through-aliases",
        ),
        pytest.param("r: &r [1, *r]\n", 1, r"alias \*r is inside the node &r names \(a recursive",
                     id="recursive-list"),
        pytest.param("r: &r {k: *r}\n", 1, r"alias \*r is inside the node &r names \(a recursive",
                     id="recursive-mapping"),
        pytest.param("big: " + "9" * 5000 + "\n", 1,
                     r"the integer '9{20}'\.\.\.'9{8}' \(5000 digits\) is beyond a double's range",
                     id="5000-digit-integer"),
    ],
)  # fmt: skip
def test_bombs_are_refused_quickly_with_the_line(tmp_path, body, line, pattern):
    f = tmp_path / "bomb.yaml"
    f.write_text(BASE + body)
    out = validate_cli(f)
    n = BASE.count("\n") + line
    assert re.search(rf"bomb\.yaml:{n}: yaml: {pattern}", out), out
    assert len(out) < 2000, out  # the message quotes no megabyte


def test_the_merge_key_counts_as_built(tmp_path):
    """``<<: [*a, *a, ...]`` merges a mapping's keys once (PyYAML drops the repeats): such a
    chain is small once built and is not refused; a bomb behind a merge key is."""
    same = ["m0: &m0 {" + ", ".join(f"k{j}: x" for j in range(9)) + "}"]
    same += [f"m{i}: &m{i} {{<<: [" + ", ".join([f"*m{i - 1}"] * 9) + "]}" for i in range(1, 9)]
    tree = load_yaml_text("\n".join(same))
    assert tree["m8"] == {f"k{j}": "x" for j in range(9)}
    f = tmp_path / "bomb.yaml"
    f.write_text(BASE + lines_bomb(7, mapping=True) + "m: {<<: [*l6], extra: 1}\n")
    out = validate_cli(f)
    assert re.search(r"bomb\.yaml:\d+: yaml: this mapping holds [\d,]+ values", out), out


def test_extends_of_many_bases_is_bounded(tmp_path):
    (tmp_path / "base.yaml").write_text(BASE)
    f = tmp_path / "many.yaml"
    f.write_text("extends: [" + ", ".join(["base.yaml"] * 5000) + "]\n")
    out = validate_cli(f)
    assert re.search(
        r"many\.yaml:1: extends: reading .*base\.yaml would make more than 50 files", out
    )


def test_merging_shared_trees_is_done_once(tmp_path):
    """The same big mapping (through aliases) in a base and in the file that extends it 40
    times: merged once per pair of shared mappings, not once per path to them."""
    big = lines_bomb(6, 8, mapping=True)  # 8**5 leaves: under the limit, each file alone
    (tmp_path / "base.yaml").write_text(BASE + big)
    f = tmp_path / "child.yaml"
    f.write_text("extends: [" + ", ".join(["base.yaml"] * 40) + "]\n" + big)
    out = validate_cli(f)
    assert re.search(r"child\.yaml:2: unknown-key: unknown key 'l0'", out), out


def test_the_merged_tree_is_bounded(tmp_path):
    """Five bases, each under the limit alone, that add up to more than it."""
    for i in range(5):
        body = lines_bomb(6, 8, mapping=True).replace("l", f"l{i}_")
        (tmp_path / f"b{i}.yaml").write_text((BASE if i == 0 else "") + body)
    f = tmp_path / "top.yaml"
    f.write_text("extends: [b0.yaml, b1.yaml, b2.yaml, b3.yaml, b4.yaml]\n")
    out = validate_cli(f)
    assert re.search(
        r"top\.yaml:1: yaml: the scenario merged with its bases holds [\d,]+ values with its "
        rf"aliases expanded, more than the limit of {MAX_VALUES:,}",
        out,
    ), out


def test_set_values_that_add_up_are_bounded(tmp_path):
    """Each ``--set`` value is bounded as a file is; many of them together are too."""
    f = tmp_path / "s.yaml"
    f.write_text(BASE)
    value = "[" + ", ".join(["&a [" + ", ".join(["0"] * 90) + "]"] + ["*a"] * 99) + "]"
    sets = [f"--set=g.p{i}={value}" for i in range(120)]  # 120 x 9,100 values
    out = validate_cli(f, *sets)
    # at the block's params, where the values went
    assert re.search(r"s\.yaml:3: yaml: this mapping holds [\d,]+ values with its aliases", out)


# --------------------------------------------------------------------------------------------
# numbers beyond a double


HUGE = "1" + "0" * 400


@pytest.mark.parametrize(
    "edit, line",
    [
        (("k: [2.0]", f"k: [{HUGE}]"), 3),
        (("k: [2.0]", "k: [1e400]"), 3),
        (("step: 0.01", f"step: {HUGE}"), 6),
        (("ref.y -> g.u", f"{{from: ref.y, to: g.u, delayed: true, initial: {HUGE}}}"), 5),
        (("stop: 0.1", "stop: 0.1, loops: {tolerance: -1e999}"), 6),
    ],
)
def test_numbers_beyond_a_double_in_yaml(edit, line):
    text = BASE.replace(*edit)
    with pytest.raises(ScenarioError) as ei:
        api.validate(api.loads(text, filename="n.yaml"))
    (p,) = ei.value.problems
    assert p.where.line == line
    assert re.search(r"is beyond a double's range \(about 1\.8e308\)", p.message), p.message
    assert len(p.message) < 300


def test_a_huge_set_value_is_refused():
    raw = api.loads(BASE).raw
    with pytest.raises(ScenarioError, match=r"bad value: the integer .* \(401 digits\) is beyond"):
        apply_overrides(raw, [f"g.k={HUGE}"])


@pytest.mark.parametrize(
    "expr, pattern",
    [
        (f"{HUGE}*t", r"the number 100000000000\.\.\.000000 \(401 characters\) in expression"),
        ("1e999*t", r"the number 1e999 in expression '1e999\*t' is beyond a double's range"),
        (f"sin({HUGE})", r"the number 1000.* is beyond a double's range"),
    ],
)
def test_numbers_beyond_a_double_in_expressions(expr, pattern):
    with pytest.raises(ExpressionError, match=pattern):
        compile_expr(expr)
    text = BASE.replace('"sin(t)"', f'"{expr}"')
    with pytest.raises(ScenarioError) as ei:
        api.validate(api.loads(text, filename="e.yaml"))
    (p,) = ei.value.problems
    assert p.where.line == 2 and "beyond a double's range" in p.message


def test_a_power_that_overflows_names_itself():
    f = checked(compile_expr("(t + 1e300)**2"), "(t + 1e300)**2")
    with pytest.raises(
        ExpressionError, match=r"'\(t \+ 1e\+300\) \*\* 2' is \(1e\+300\)\*\*2\.0, "
    ):
        f(0.0)


def test_an_infinite_loop_tolerance_is_refused():
    text = BASE.replace("stop: 0.1", "stop: 0.1, loops: {tolerance: .inf}")
    with pytest.raises(
        ScenarioError, match=r"solver\.loops\.tolerance must be a positive, finite number, got inf"
    ):
        api.loads(text)


# --------------------------------------------------------------------------------------------
# sharing kept


def test_copies_keep_the_sharing_of_aliases(tmp_path):
    f = tmp_path / "a.yaml"
    f.write_text("a: &a [1, 2]\nb: *a\n")
    t1, t2 = load_yaml_file(f), load_yaml_file(f)
    assert t1["a"] is t1["b"] and t1["a"] is not t2["a"]  # shared within, not across copies
    c = copy_tree(t1)
    assert c["a"] is c["b"] and c["a"] is not t1["a"] and c["a"].item_loc == t1["a"].item_loc


def test_an_override_changes_the_one_block_it_names():
    text = BASE.replace(
        "  g: {type: gain, params: {k: [2.0]}}", "  g: &g {type: gain, params: {k: [2.0]}}\n  h: *g"
    )
    raw = api.loads(text.replace("- ref.y -> g.u", "- ref.y -> g.u\n  - ref.y -> h.u")).raw
    assert raw["blocks"]["g"] is raw["blocks"]["h"]
    out = apply_overrides(raw, ["g.k=[3.0]"])
    assert out["blocks"]["g"]["params"]["k"] == [3.0]
    assert out["blocks"]["h"]["params"]["k"] == [2.0]  # h was not named
    assert raw["blocks"]["g"]["params"]["k"] == [2.0]  # nor is the given tree changed
    assert out["connections"] is raw["connections"]  # what no override touches is shared


def test_a_tree_built_in_python_is_bounded():
    raw = api.loads(BASE).raw
    big = YMap(raw)
    big.loc, big.key_loc = raw.loc, dict(raw.key_loc)
    row = list(range(1000))
    big["x"] = [row] * 2000  # 2,000,000 values, one list shared
    with pytest.raises(ScenarioError, match=r"this list holds 2,002,001 values with its alias"):
        loader.parse(big)


# --------------------------------------------------------------------------------------------
# FMUs loaded from outside the scenario's folder


FMU_SCENARIO = """\
blocks:
  slave: {type: fmu, params: {path: PATH}}
solver: {step: 0.01, stop: 0.1}
"""


def fmu_scenario(folder: Path, fmu_path: str, **kw):
    f = folder / "s.yaml"
    f.write_text(FMU_SCENARIO.replace("PATH", fmu_path))
    return api.load(f, **kw)


def test_an_fmu_outside_the_scenarios_folder_is_noted(tmp_path):
    (tmp_path / "scen").mkdir()
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "elsewhere" / "x.fmu").write_bytes(b"")
    sc = fmu_scenario(tmp_path / "scen", "../elsewhere/x.fmu")
    (note,) = sc.notes
    assert note == (
        f"block 'slave' loads native code from {tmp_path.resolve() / 'elsewhere' / 'x.fmu'}, "
        f"outside the scenario's folder and the folders it may extend from "
        f"({tmp_path / 'scen' / 's.yaml'}:2); pass --allow-extends DIR to trust it "
        "(allow_extends=[DIR] in the Python API)"
    )
    trusted = fmu_scenario(tmp_path / "scen", "../elsewhere/x.fmu", allow_extends=[tmp_path])
    assert trusted.notes == []


def test_an_fmu_through_a_symlink_is_noted_where_it_leads(tmp_path):
    (tmp_path / "scen").mkdir()
    (tmp_path / "x.fmu").write_bytes(b"")
    (tmp_path / "scen" / "link.fmu").symlink_to(tmp_path / "x.fmu")
    (tmp_path / "scen" / "sub").mkdir()
    (tmp_path / "scen" / "sub" / "y.fmu").write_bytes(b"")
    assert "native code from" in fmu_scenario(tmp_path / "scen", "link.fmu").notes[0]
    assert fmu_scenario(tmp_path / "scen", "sub/y.fmu").notes == []


def test_fmu_notes_survive_a_reparse(tmp_path):
    """``api.validate`` parses again with the FMUs' solver times: the notes stay (the merged
    tree knows the folders it was allowed to read)."""
    (tmp_path / "scen").mkdir()
    sc = fmu_scenario(tmp_path / "scen", str(tmp_path / "x.fmu"))
    again = loader.parse(apply_overrides(sc.raw, ["solver.step=0.02"]), sc.path)
    assert again.notes == sc.notes and len(again.notes) == 1


def test_a_model_exchange_fmu_is_noted_too(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text(
        textwrap.dedent(
            """\
            blocks:
              p: {type: fmu_model_exchange, params: {path: /nonexistent/p.fmu}}
            solver: {step: 0.01, stop: 0.1}
            """
        )
    )
    (note,) = api.load(f).notes
    assert note.startswith("block 'p' loads native code from /nonexistent/p.fmu, outside")


@pytest.mark.parametrize(
    ("text", "line", "hint"),
    [
        (  # a '}' missing: no hint about quoting signals (there is no [i] on the line)
            "blocks:\n  a: {type: constant, params: {value: 1.0}\n  b: {type: gain}\n",
            3,
            "(is the {...} opened on line 2 closed, and are its entries separated by commas?)",
        ),
        (
            "blocks: {}\nconnections: [a.y[0] -> b.u]\n",
            2,
            "(a signal with [i] inside a [...] list must be quoted: ['a.q[0]', 'b.q[0]'])",
        ),
        (
            "blocks: {}\nconnections: [a.y -> b.u\nsolver: {step: 1}\n",
            3,
            "(is the [...] opened on line 2 closed, and are its entries separated by commas?)",
        ),
    ],
)
def test_an_inline_bracket_error_gets_the_hint_that_fits(text, line, hint):
    with pytest.raises(ScenarioError) as ei:
        load_yaml_text(text, "f.yaml")
    (pr,) = ei.value.problems
    assert pr.where.line == line and pr.message.endswith(hint), pr.message
