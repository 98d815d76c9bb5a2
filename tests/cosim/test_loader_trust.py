"""The loader trusts nothing: extends roots, control characters and special files, escaped
messages, one YAML schema for files and ``--set``, solver sanity and output bounds, values that
fail at run time naming their block."""

from __future__ import annotations

import math
import os
import re
import shutil
import sys
import textwrap
import threading
from pathlib import Path

import pytest

from cosim import api
from cosim.errors import BlockRuntimeError, Location, Problem, ScenarioError, printable
from cosim.scenario import extends
from cosim.scenario import loader as scenario
from cosim.scenario.expr import ExpressionError, checked, compile_expr
from cosim.scenario.yamlio import MAX_FILE_BYTES, load_yaml_text
from tests.cosim.conftest import problems_of

SHIPPED = Path(__file__).resolve().parents[2] / "scenarios"
SECRET = "secret_key_do_not_print: 1\n"
GOOD = """\
blocks:
  c: {type: constant, params: {value: 1.0}}
  g: {type: gain, params: {k: 2.0}}
connections: [c.y -> g.u]
solver: {step: 0.1, stop: 1.0}
"""
# what may never reach a terminal: C0 (but newline, which only separates problems), DEL, C1
RAW_CONTROL = re.compile(r"[\x00-\x09\x0b-\x1f\x7f-\x9f]")


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def message(excinfo) -> str:
    return str(excinfo.value)


# --------------------------------------------------------------------------------------------
# 1. extends reads only under the scenario's folder tree and the shipped scenarios/


@pytest.fixture
def tree(tmp_path):
    """tmp/secret.yaml (outside) and tmp/sc/ (the scenario's folder) with a base inside."""
    write(tmp_path / "secret.yaml", SECRET)
    write(tmp_path / "sc" / "sub" / "base.yaml", GOOD)
    return tmp_path


def _outside_cases(tmp: Path) -> dict[str, str]:
    link = tmp / "sc" / "link.yaml"
    if not link.exists():
        link.symlink_to(tmp / "secret.yaml")
    return {
        "absolute": str(tmp / "secret.yaml"),
        "dotdot": "../secret.yaml",
        "dotdot-inside-out": "sub/../../secret.yaml",
        "symlink": "link.yaml",
        "etc": "/etc/passwd",
    }


@pytest.mark.skipif(sys.platform == "win32", reason="symlinks and /etc")
@pytest.mark.parametrize("case", ["absolute", "dotdot", "dotdot-inside-out", "symlink", "etc"])
def test_extends_outside_the_roots_is_refused_unread(tree, case, monkeypatch):
    target = _outside_cases(tree)[case]
    child = write(tree / "sc" / "child.yaml", f"extends: {target}\n" + GOOD)
    opened: list[str] = []
    real = extends.load_yaml_file
    monkeypatch.setattr(
        extends, "load_yaml_file", lambda p, *a, **k: opened.append(str(p)) or real(p, *a, **k)
    )
    with pytest.raises(ScenarioError, match=r"outside the folders .* --allow-extends") as ei:
        api.load(child)
    assert "secret_key" not in message(ei)
    assert ei.value.problems[0].kind == "extends"
    assert ei.value.problems[0].where == Location(str(child), 1)
    assert opened == [str(child)]  # the refused file was never read


def test_extends_allowed_roots_opt_in(tree):
    child = write(tree / "sc" / "child.yaml", "extends: ../secret.yaml\n" + GOOD)
    with pytest.raises(ScenarioError, match="outside the folders"):
        scenario.load_scenario(child)
    with pytest.raises(ScenarioError, match="unknown key 'secret_key_do_not_print'"):
        scenario.load_scenario(child, allow_extends=[tree])  # read: it was allowed
    with pytest.raises(ScenarioError, match="unknown key 'secret_key_do_not_print'"):
        scenario.load_scenario(child, allow_extends=[str(tree)])


def test_extends_inside_the_tree_and_from_the_shipped_scenarios(tree):
    child = write(tree / "sc" / "child.yaml", "extends: sub/base.yaml\n")
    assert set(api.load(child).blocks) == {"c", "g"}
    shipped = write(tree / "sc" / "demo.yaml", f"extends: {SHIPPED / 'demo' / 'msd_pd.yaml'}\n")
    assert "plant" in api.load(shipped).blocks
    # a base inside the tree may not escape it either
    write(tree / "sc" / "sub" / "escape.yaml", "extends: ../../secret.yaml\n")
    esc = write(tree / "sc" / "esc.yaml", "extends: sub/escape.yaml\n")
    with pytest.raises(ScenarioError, match="outside the folders") as ei:
        api.load(esc)
    assert "secret_key" not in message(ei)
    assert ei.value.problems[0].where.file.endswith("escape.yaml")


def test_extends_from_text_is_rooted_at_base_dir(tree):
    text = "extends: ../secret.yaml\n" + GOOD
    with pytest.raises(ScenarioError, match="outside the folders") as ei:
        scenario.load_scenario_text(text, base_dir=str(tree / "sc"))
    assert "secret_key" not in message(ei)
    with pytest.raises(ScenarioError, match="unknown key 'secret_key"):
        scenario.load_scenario_text(
            text, base_dir=str(tree / "sc"), allow_extends=[tree / "secret.yaml"]
        )
    sc = scenario.load_scenario_text("extends: sub/base.yaml\n", base_dir=str(tree / "sc"))
    assert set(sc.blocks) == {"c", "g"}


# --------------------------------------------------------------------------------------------
# 2. control characters, special and non-regular files


@pytest.mark.parametrize(
    "char", ["\x00", "\x01", "\x07", "\x08", "\x0b", "\x0c", "\x1b", "\x7f", "\x85", "\x9b"]
)
def test_control_characters_are_refused_with_their_line(char):
    text = f"a: 1\nb: 2\nc: x{char}y\n"
    with pytest.raises(
        ScenarioError, match=r"control character '.*' \(U\+00[0-9A-F]{2}\) at column 5"
    ) as ei:
        load_yaml_text(text, "f.yaml")
    assert ei.value.problems[0].where == Location("f.yaml", 3)
    assert not RAW_CONTROL.search(message(ei))


@pytest.mark.parametrize("text", ["a: '1\tb'\n", "a: 1\r\nb: 2\r\n", "a: 'é ü ✓'\n"])
def test_tab_cr_lf_and_unicode_are_fine(text):
    assert isinstance(load_yaml_text(text), dict)


def test_nul_bytes_in_a_file(tmp_path):
    p = tmp_path / "nul.yaml"
    p.write_bytes(b"blocks:\n  c: {type: constant}\n\x00\x00\x00\n")
    with pytest.raises(ScenarioError, match=r"control character '\\x00'") as ei:
        api.load(p)
    assert ei.value.problems[0].where == Location(str(p), 3)


def test_invalid_utf8_names_its_line(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_bytes(b"a: 1\nb: \xff\xfe\n")
    with pytest.raises(ScenarioError, match="not UTF-8 text") as ei:
        api.load(p)
    assert ei.value.problems[0].where == Location(str(p), 2)


def _load_with_deadline(path: Path, seconds: float = 10.0) -> BaseException | None:
    """Load ``path`` in a thread; the error raised, or fail the test if it hangs."""
    out: list[BaseException | None] = []

    def go():
        try:
            api.load(path)
            out.append(None)
        except BaseException as e:  # handed to the test
            out.append(e)

    th = threading.Thread(target=go, daemon=True)
    th.start()
    th.join(seconds)
    assert out, f"loading {path} hangs"
    return out[0]


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    err = _load_with_deadline(fifo)
    assert isinstance(err, ScenarioError), err
    assert re.search(r"not a regular file \(a FIFO\)", str(err))


@pytest.mark.parametrize(
    "path,what",
    [
        ("/dev/null", r"not a regular file \(a character device\)"),
        ("/proc/self/status", r"under /proc is not a scenario file"),
        ("/proc/self/environ", r"under /proc is not a scenario file"),
    ],
)
def test_special_files_are_refused(path, what):
    if not Path(path).exists():
        pytest.skip(f"no {path}")
    err = _load_with_deadline(Path(path))
    assert isinstance(err, ScenarioError), err
    assert re.search(what, str(err)), str(err)
    assert "PATH=" not in str(err) and "VmRSS" not in str(err)


def test_a_directory_is_refused(tmp_path):
    with pytest.raises(ScenarioError, match=r"not a regular file \(a directory\)"):
        api.load(tmp_path)


def test_reading_is_bounded(tmp_path, monkeypatch):
    p = tmp_path / "big.yaml"
    p.write_bytes(b"a: " + b"x" * (2 * MAX_FILE_BYTES))
    asked: list[int] = []
    real = os.read
    monkeypatch.setattr(os, "read", lambda fd, n: asked.append(n) or real(fd, n))
    with pytest.raises(ScenarioError, match="larger than"):
        api.load(p)
    assert asked and sum(asked) <= MAX_FILE_BYTES + 1


# --------------------------------------------------------------------------------------------
# 3. everything from the file is escaped before it reaches a terminal

ESCAPED = [
    ('blocks:\n  g: {type: "\\e[31mred\\a"}\nsolver: {step: 0.1, stop: 1}\n', r"\x1b[31mred\x07"),
    ('blocks:\n  g: {type: gain, "\\e]0;x\\a": 1}\nsolver: {step: 0.1, stop: 1}\n', r"\x1b]0;x"),
    (
        'blocks:\n  g: {type: gain, params: {"k\\r\\e[2K": 1}}\nsolver: {step: 0.1, stop: 1}\n',
        r"k\r\x1b[2K",
    ),
    (GOOD.replace("k: 2.0", 'k: "\\e[2J"'), r"\x1b[2J"),
    (GOOD.replace("c.y -> g.u", '"c.y -> g.\\e"'), r"g.\x1b"),
    (GOOD + 'metrics: {"m\\e[1m": {rmse: [c.y, g.y]}}\n', r"m\x1b[1m"),
    (GOOD + 'plots: {"p\\u009b": {signals: [c.y]}}\n', r"p\x9b"),
    ('extends: "\\e[2J.yaml"\n' + GOOD, r"\x1b[2J.yaml"),
    ('blocks:\n  g: {type: "gain\\u202e"}\nsolver: {step: 0.1, stop: 1}\n', r"gain\u202e"),
    ('blocks:\n  "a\\nfake.yaml:1: ok": {type: gain}\nsolver: {step: 1, stop: 2}\n', r"a\nfake"),
]


@pytest.mark.parametrize("text,shown", ESCAPED, ids=[f"case{i}" for i in range(len(ESCAPED))])
def test_strings_from_the_file_are_escaped_in_messages(text, shown):
    with pytest.raises(ScenarioError) as ei:
        api.validate(api.loads(text, filename="t.yaml"))
    msg = message(ei)
    assert not RAW_CONTROL.search(msg), repr(msg)
    assert "\u202e" not in msg
    assert shown in msg, msg
    assert all(line.startswith(("scenario has", "  t.yaml:")) for line in msg.splitlines())


def test_unicode_letters_stay_readable():
    with pytest.raises(ScenarioError, match="unknown type 'Größe_ß✓'"):
        api.validate(api.loads('blocks:\n  g: {type: "Größe_ß✓"}\nsolver: {step: 1, stop: 2}\n'))


@pytest.mark.parametrize(
    "text,shown",
    [("a\x1bb", r"a\x1bb"), ("\a\r\t\n", r"\x07\r\t\n"), ("é✓ ü", "é✓ ü"), ("\u2028", r"\u2028")],
)
def test_printable(text, shown):
    assert printable(text) == shown
    assert printable(printable(text)) == shown


def test_errors_escape_what_they_carry():
    p = Problem("k", "bad \x1b[2J", Location("f\x07.yaml", 2))
    assert str(p) == r"f\x07.yaml:2: k: bad \x1b[2J"
    e = BlockRuntimeError("b\x1b", "output", 0.0, "ValueError: \x1b[31m", inputs=["\x07"])
    assert not RAW_CONTROL.search(str(e)), repr(str(e))


# --------------------------------------------------------------------------------------------
# 4. one YAML schema, no YAML 1.1 surprises, in files and in --set


@pytest.mark.parametrize(
    "text,value",
    [
        ("0x10", "0x10"),
        ("0o17", "0o17"),
        ("0b101", "0b101"),
        ("1:00", "1:00"),
        ("1:30.5", "1:30.5"),
        ("1_000", "1_000"),
        ("1_000.5", "1_000.5"),
        ("yes", "yes"),
        ("No", "No"),
        ("on", "on"),
        ("OFF", "OFF"),
        ("y", "y"),
        ("n", "n"),
        ("2001-12-14", "2001-12-14"),
        ("=", "="),
        ("true", True),
        ("True", True),
        ("FALSE", False),
        ("null", None),
        ("~", None),
        ("", None),
        ("12", 12),
        ("-3", -3),
        ("+4", 4),
        ("010", 10),
        ("1e-3", 1e-3),
        ("1.5", 1.5),
        ("-2.", -2.0),
        (".5", 0.5),
        (".inf", math.inf),
        ("-.Inf", -math.inf),
    ],
)
def test_yaml_schema(text, value):
    got = load_yaml_text(f"v: {text}\n")["v"]
    assert got == value and type(got) is type(value)


def test_yaml_nan():
    assert math.isnan(load_yaml_text("v: .nan")["v"])


@pytest.mark.parametrize(
    "tag", ["!!int 0x10", "!!float 1_0", "!!bool yes", "!!timestamp 2001-01-01"]
)
def test_explicit_tags_outside_the_schema_are_errors(tag):
    with pytest.raises(ScenarioError, match="invalid YAML"):
        load_yaml_text(f"a: 1\nv: {tag}\n")


@pytest.mark.parametrize("value", ["0x10", "0o17", "1:00", "1_000", "yes", "on"])
def test_yaml_11_numbers_are_strings_where_a_number_is_expected(value):
    probs = problems_of(GOOD.replace("k: 2.0", f"k: {value}"))
    assert [p.where.line for p in probs] == [3]
    assert re.search(rf"parameter 'k': expected a number .*, got '{value}'", probs[0].message)


@pytest.mark.parametrize(
    "override,pattern",
    [
        ("g.k=0x10", r"parameter 'k': expected a number .*, got '0x10'"),
        ("g.k=1_000", r"parameter 'k': expected a number .*, got '1_000'"),
        ("solver.step=1:00", r"solver.step must be a number \(s\), got '1:00'"),
        ("solver.record_every=0x2", r"solver.record_every must be an integer >= 1, got '0x2'"),
    ],
)
def test_overrides_use_the_same_schema(override, pattern):
    with pytest.raises(ScenarioError, match=pattern) as ei:
        api.validate(api.loads(GOOD, filename="t.yaml", overrides=[override]))
    assert any(p.where.file == "<command line>" for p in ei.value.problems)


def test_override_booleans_are_only_true_and_false():
    text = GOOD.replace("[c.y -> g.u]", "[{from: c.y, to: g.u, delayed: false}]")
    sc = api.loads(text, overrides=["g.k=[true]"])
    with pytest.raises(ScenarioError, match=r"got True"):
        api.validate(sc)
    with pytest.raises(ScenarioError, match="'delayed' must be true or false"):
        api.loads(text.replace("delayed: false", "delayed: yes"))


INTEGRATOR = """\
blocks:
  c: {type: constant}
  i: {type: integrator, params: {n: 2}, initial: {x: VALUE}}
connections: ['c.y -> i.u[0]', 'c.y -> i.u[1]']
solver: {step: 0.1, stop: 1}
"""


@pytest.mark.parametrize(
    "value,pattern",
    [
        (
            '"12"',
            r"block 'i' \(integrator\): initial 'x': expected a number or a list of numbers, "
            r"got '12'",
        ),
        ("[[1, 2]]", r"initial 'x'\[0\]: expected a number, got \[1, 2\]"),
        ("[1, [2]]", r"initial 'x'\[1\]: expected a number, got \[2\]"),
        ("[1, true]", r"initial 'x'\[1\]: expected a number, got True"),
        ("[1, '2']", r"initial 'x'\[1\]: expected a number, got '2'"),
        ("{a: 1}", r"initial 'x': expected a number or a list of numbers"),
    ],
)
def test_initial_state_must_be_numbers(value, pattern):
    probs = problems_of(INTEGRATOR.replace("VALUE", value))
    match = [p for p in probs if p.kind == "initial" and re.search(pattern, p.message)]
    assert match, [str(p) for p in probs]
    assert match[0].where.line == 3


@pytest.mark.parametrize(
    "value,pattern",
    [
        ('"12"', r"parameter 'k': expected a number or a list of numbers, got '12'"),
        ("[[1], [2]]", r"parameter 'k'\[0\]: expected a number, got \[1\]"),
    ],
)
def test_vector_parameter_is_never_split_or_nested(value, pattern):
    probs = problems_of(GOOD.replace("k: 2.0", f"k: {value}"))
    assert any(re.search(pattern, p.message) for p in probs), [str(p) for p in probs]


# --------------------------------------------------------------------------------------------
# 5. solver sanity and bounded output

SOLVER = """\
blocks:
  c: {type: constant, params: {n: 10}}
  g: {type: gain, params: {n: 10, k: 2.0}}
connections: [c.y -> g.u]
solver: SOLVER
"""


@pytest.mark.parametrize(
    "solver,pattern",
    [
        (
            "{step: 1e8, stop: 1}",
            r"solver.step \(1e\+08 s\) is longer than the run \(solver.stop - solver.start = "
            r"1 s\): no step would run; make solver.step at most 1 s",
        ),
        ("{step: 2, stop: 3, start: 2}", r"solver.step \(2 s\) is longer than the run \(.* 1 s\)"),
        ("{step: 0, stop: 1}", r"solver.step must be positive, got 0"),
    ],
)
def test_solver_step_sanity(solver, pattern):
    probs = problems_of(SOLVER.replace("SOLVER", solver))
    match = [p for p in probs if p.kind == "solver" and re.search(pattern, p.message)]
    assert match, [str(p) for p in probs]
    assert match[0].where.line == 5


def test_one_step_is_enough():
    sc = api.loads(SOLVER.replace("SOLVER", "{step: 1, stop: 1}"))
    assert len(api.run(sc).time) == 2


@pytest.mark.parametrize(
    "solver,pattern",
    [
        (
            "{step: 1e-6, stop: 10}",
            r"the run would write about 5\.04 GB of CSV \(10000001 rows x 21 columns x ~24 "
            r"bytes\), more than solver\.max_output_bytes = 2e\+09: record fewer rows "
            r"\(solver\.record_every: 3 or more\), fewer signals \(record: \[block\.port, "
            r"\.\.\.\]\) or raise solver\.max_output_bytes",
        ),
        ("{step: 0.1, stop: 1, max_output_bytes: 1000}", r"about 5\.54 kB of CSV \(11 rows"),
        ("{step: 0.1, stop: 1, max_output_bytes: 10 kB}", r"max_output_bytes must be a "),
        ("{step: 0.1, stop: 1, max_output_bytes: -1}", r"max_output_bytes must be a "),
    ],
)
def test_output_is_bounded_at_validation(solver, pattern):
    probs = problems_of(SOLVER.replace("SOLVER", solver))
    match = [p for p in probs if p.kind == "solver" and re.search(pattern, p.message)]
    assert match, [str(p) for p in probs]
    assert match[0].where.line == 5


def test_output_bound_counts_recorded_columns_and_can_be_raised():
    big = SOLVER.replace("SOLVER", "{step: 1e-6, stop: 10}")
    with pytest.raises(ScenarioError, match="max_output_bytes"):
        api.validate(api.loads(big))
    api.validate(api.loads(big + "record: ['g.y[0]']\n"))  # 2 columns: 0.48 GB
    api.validate(api.loads(big, overrides=["solver.max_output_bytes=1e12"]))
    api.validate(api.loads(big, overrides=["solver.record_every=3"]))
    dg = api.validate(api.loads(big, overrides=["solver.max_output_bytes=.inf"]))
    assert dg.scenario.solver.max_output_bytes == math.inf
    with pytest.raises(ScenarioError, match=r"solver.max_output_bytes must be a .*got '2GB'"):
        api.loads(big, overrides=["solver.max_output_bytes=2GB"])


# --------------------------------------------------------------------------------------------
# 6. values that fail at run time name their block, or are refused before


@pytest.mark.parametrize("value", ["[.nan, 0]", "[0, .inf]", "-.inf"])
def test_non_finite_initial_state_is_refused(value):
    probs = problems_of(INTEGRATOR.replace("VALUE", value))
    match = [p for p in probs if p.kind == "initial"]
    assert match and match[0].where.line == 3
    assert re.search(
        r"block 'i' \(integrator\): initial 'x'.*expected a finite number", match[0].message
    )


def test_non_finite_initial_of_a_delayed_connection_is_refused():
    text = GOOD.replace("[c.y -> g.u]", "[{from: c.y, to: g.u, delayed: true, initial: [.nan]}]")
    probs = problems_of(text)
    assert any(re.search(r"'initial' must be .*finite", p.message) for p in probs)


@pytest.mark.parametrize("expr", ["(-8)**0.5", "(-2)**(1/3)", "2 + (-(pi))**e"])
def test_complex_power_is_an_expression_error(expr):
    with pytest.raises(ExpressionError, match=r"negative base to a non-integer power"):
        checked(compile_expr(expr), expr)(0.0)
    assert compile_expr("(-8)**2")(0.0) == 64.0


@pytest.mark.parametrize("expr", ["(-8)**0.5", "log(-1)", "1/0", "sqrt(-pi)"])
def test_constant_expression_that_fails_is_refused_at_validation(expr):
    text = GOOD.replace(
        "c: {type: constant, params: {value: 1.0}}",
        f'c: {{type: expression, params: {{expr: "{expr}"}}}}',
    )
    probs = problems_of(text)
    match = [p for p in probs if p.kind == "parameter" and "block 'c' (expression)" in p.message]
    assert match, [str(p) for p in probs]
    assert match[0].where.line == 2


@pytest.mark.parametrize("engine", ["interpreted", "python", "compiled"])
@pytest.mark.parametrize(
    "expr,why",
    [
        ("(t - 0.25)**0.5", "at t=0 s: .*negative base to a non-integer power"),
        ("(0.25 - t)**0.5", "at t=0.3 s: .*negative base to a non-integer power"),
        ("log(t - 0.25)", "at t=0 s: math domain error"),
    ],
)
def test_expression_failing_at_run_time_names_its_block(engine, expr, why):
    text = GOOD.replace(
        "c: {type: constant, params: {value: 1.0}}",
        f'ref: {{type: expression, params: {{expr: "{expr}"}}}}',
    ).replace("c.y", "ref.y")
    res = api.run(api.loads(text, overrides=[f"solver.engine={engine}"]))
    assert res.status == "failed"
    assert re.search(rf"block 'ref'.*{why}", res.run["error"]), res.run["error"]
    assert "<unknown>" not in res.run["error"]


@pytest.mark.skipif(shutil.which("gcc") is None, reason="builds the robot2dof FMU with gcc")
def test_non_finite_initial_of_an_fmu_is_refused():
    text = """\
blocks:
  c: {type: constant, params: {n: 2}}
  p: {type: fmu, params: {plant: robot2dof, ports: {tau: ["tau[1]", "tau[2]"]}},
      initial: {q: [0, .nan]}}
connections: [c.y -> p.tau]
solver: {step: 0.01, stop: 0.05}
"""
    probs = problems_of(text)
    match = [p for p in probs if p.kind == "initial"]
    assert match and match[0].where.line == 4, [str(p) for p in probs]
    assert re.search(
        r"block 'p' \(fmu\): initial 'q': expected a finite number, got nan", match[0].message
    )


def test_a_copied_variant_extends_the_shipped_base_from_anywhere(tmp_path):
    """A relative extends not found beside the file is looked for in the shipped scenarios/;
    the message names both places when it is in neither."""
    mine = tmp_path / "mine.yaml"
    mine.write_text("extends: architectures/peb.yaml\nsolver: {stop: 0.5}\n")
    sc = api.load(mine)
    assert sc.solver.stop == 0.5 and "channels" in sc.blocks
    (tmp_path / "other.yaml").write_text("extends: architectures/nope.yaml\n")
    where = re.escape(str(tmp_path / "architectures" / "nope.yaml"))
    with pytest.raises(
        ScenarioError,
        match=rf"'architectures/nope.yaml' not found \(looked for {where} and "
        r"\S+/scenarios/architectures/nope.yaml\)",
    ):
        api.load(tmp_path / "other.yaml")


BLOCK = "blocks: {c: {type: constant}}\n"


def test_a_step_below_the_time_resolution_is_refused():
    with pytest.raises(ScenarioError, match=r"below the time resolution .* times would repeat"):
        api.loads(BLOCK + "solver: {start: 1.0e13, step: 0.001, stop: 1.0000000000001e13}\n")
    api.loads(BLOCK + "solver: {start: 1.0e6, step: 0.001, stop: 1000001.0}\n")  # fine there


def test_a_file_parsed_before_is_read_again_and_given_as_a_fresh_tree(tmp_path):
    """The loader keeps parsed files by their text (a sweep loads the same files every run):
    an edited file is parsed anew, and a caller changing its tree changes nobody else's."""
    from cosim.scenario.yamlio import load_yaml_file

    f = tmp_path / "s.yaml"
    f.write_text("blocks: {c: {type: constant, params: {value: 1.0}}}\n")
    a = load_yaml_file(f)
    a["blocks"]["c"]["params"]["value"] = 99.0
    assert load_yaml_file(f)["blocks"]["c"]["params"]["value"] == 1.0
    f.write_text("blocks: {c: {type: constant, params: {value: 2.0}}}\n")
    b = load_yaml_file(f)
    assert b["blocks"]["c"]["params"]["value"] == 2.0
    assert b.where("blocks").line == 1  # locations kept
