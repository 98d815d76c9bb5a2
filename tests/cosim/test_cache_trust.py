"""The caches hold code the runs load (a compiled run's library, an FMU's binary): folders are
made 0700 and files 0600 whatever the umask; a cached file is used only if it matches the
digest record of its build, else rebuilt; a folder others could write to (it or one above it)
is refused, as ssh's StrictModes refuses a key (``fmus.build.private_cache_dir``)."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import stat
import subprocess
from pathlib import Path

import pytest

from cosim import api
from cosim.cli import main
from cosim.compiled import reuse
from fmus import build as fb
from tests.cosim.conftest import scenario

TEXT = """
blocks:
  s: {type: expression, params: {expr: 'sin(t)'}}
  p: {type: integrator}
connections: [s.y -> p.u]
solver: {step: 0.01, stop: 0.5}
"""

#: a library with the compiled run's entry point whose code runs when it is loaded
PLANTED_C = """
#include <stdio.h>
__attribute__((constructor)) static void planted(void) {
    FILE *f = fopen(MARKER, "w");
    if (f) { fputs("the planted code ran", f); fclose(f); }
}
int run_chunk(void) { return 0; }
"""


@pytest.fixture(autouse=True)
def _nothing_kept(tmp_path, monkeypatch):
    """Every run goes to a disk cache of the test's (never the user's), not to a program this
    process kept in memory."""
    monkeypatch.setenv("TELEOP_COSIM_CACHE", str(tmp_path / "default-cache"))
    monkeypatch.setattr(reuse, "_KEPT", type(reuse._KEPT)())


def _mode(p: Path) -> int:
    return stat.S_IMODE(p.stat().st_mode)


def _record(p: Path) -> Path:
    """The digest record beside a cached file (``fmus.build.record_path``)."""
    return p.with_suffix(".json")


def _sha(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _run(cache: Path, monkeypatch) -> dict:
    monkeypatch.setenv("TELEOP_COSIM_CACHE", str(cache))
    monkeypatch.setattr(reuse, "_KEPT", type(reuse._KEPT)())
    res = api.run(scenario(TEXT))
    assert res.status == "complete", res.run["error"]
    return res.run


def _genuine(tmp_path: Path, monkeypatch) -> tuple[Path, dict]:
    """A first run's library in its own cache: its path and its digest record."""
    run = _run(tmp_path / "first", monkeypatch)
    assert run["engine"] == "c", run.get("engine_note")
    (lib,) = (tmp_path / "first" / "codegen").glob("run_*.so")
    record = _record(lib)
    return lib, json.loads(record.read_text()) if record.exists() else {}


def _planted(tmp_path: Path) -> tuple[Path, Path]:
    """A library that leaves ``marker`` when its code runs, and the marker's path."""
    marker = tmp_path / "marker"
    src = tmp_path / "planted.c"
    src.write_text(PLANTED_C)
    so = tmp_path / "planted.so"
    cmd = ["gcc", "-shared", "-fPIC", f'-DMARKER="{marker}"', str(src), "-o", str(so)]
    subprocess.run(cmd, check=True)
    return so, marker


def _plant(cache: Path, name: str, so: Path, record: dict | None) -> Path:
    """``so`` under ``name`` in a new private cache (a path this process never loaded, so
    dlopen cannot hand back an earlier library), with ``record`` beside it."""
    d = cache / "codegen"
    d.mkdir(parents=True, mode=0o700)
    cache.chmod(0o700)
    shutil.copyfile(so, d / name)
    (d / name).chmod(0o600)
    if record is not None:
        _record(d / name).write_text(json.dumps(record))
    return d / name


# -- the compiled-run cache ------------------------------------------------------------------


def test_compiled_run_cache_is_private_whatever_the_umask(tmp_path, monkeypatch):
    old = os.umask(0)
    try:
        _run(tmp_path / "cache", monkeypatch)
    finally:
        os.umask(old)
    d = tmp_path / "cache" / "codegen"
    assert _mode(tmp_path / "cache") == _mode(d) == 0o700
    files = sorted(d.iterdir())
    assert [f.suffix for f in files] == [".json", ".so"]  # the library and its record only
    assert {f.name: _mode(f) for f in files} == {f.name: 0o600 for f in files}


@pytest.mark.parametrize("record", ["none", "another-source", "wrong-digest"])
def test_a_planted_library_is_not_loaded_but_rebuilt(record, tmp_path, monkeypatch, caplog):
    lib, genuine = _genuine(tmp_path, monkeypatch)
    so, marker = _planted(tmp_path)
    rec = {
        "none": None,
        # a consistent pair, but built from another source (another key)
        "another-source": {
            **genuine,
            "key": "0" * 64,
            "source_sha256": "1" * 64,
            "sha256": _sha(so),
        },
        # this build's record, the library swapped under it
        "wrong-digest": genuine,
    }[record]
    planted = _plant(tmp_path / "second", lib.name, so, rec)
    run = _run(tmp_path / "second", monkeypatch)
    assert not marker.exists(), "the planted library was loaded"
    assert run["engine"] == "c"
    assert _sha(planted) != _sha(so)  # rebuilt
    assert json.loads(_record(planted).read_text())["sha256"] == _sha(planted)
    if record != "none":
        assert "rebuilding the compiled run" in caplog.text


def test_a_corrupted_library_is_rebuilt(tmp_path, monkeypatch, caplog):
    lib, genuine = _genuine(tmp_path, monkeypatch)
    planted = _plant(tmp_path / "second", lib.name, lib, genuine)
    planted.write_bytes(planted.read_bytes()[:1000])  # a truncated copy
    run = _run(tmp_path / "second", monkeypatch)
    assert run["engine"] == "c"
    assert "does not match its digest" in caplog.text
    assert _sha(planted) == json.loads(_record(planted).read_text())["sha256"]


def _open_up(tmp_path: Path, how: str, monkeypatch) -> Path:
    """The cache folder (made private), then opened to others by ``how``; the folder at
    fault."""
    cache = tmp_path / "second"
    if how == "group-writable":
        cache.chmod(0o770)
        return cache
    if how == "world-writable":
        cache.chmod(0o707)
        return cache
    if how == "parent-world-writable":
        tmp_path.chmod(0o777)
        return tmp_path
    assert how == "other-owner"
    if os.geteuid() == 0:
        os.chown(cache, 4242, 4242)
    else:  # the owner stays, this process looks like another user
        monkeypatch.setattr(os, "geteuid", lambda: os.getuid() + 4242)
    return cache


OPEN = ["group-writable", "world-writable", "parent-world-writable", "other-owner"]


@pytest.mark.parametrize("how", OPEN)
def test_an_open_cache_folder_is_refused(how, tmp_path, monkeypatch, caplog):
    """Even a perfect forgery (the right name, key, source digest and library digest) is
    not loaded from a folder others could write to; the run goes on as generated Python."""
    lib, genuine = _genuine(tmp_path, monkeypatch)
    so, marker = _planted(tmp_path)
    _plant(tmp_path / "second", lib.name, so, {**genuine, "sha256": _sha(so)})
    at_fault = _open_up(tmp_path, how, monkeypatch)
    try:
        run = _run(tmp_path / "second", monkeypatch)
    finally:
        tmp_path.chmod(0o700)
    assert not marker.exists(), "the planted library was loaded"
    assert run["engine"] == "python"
    note = run["engine_note"]
    assert "compiled run cache" in note and "not private" in note and str(at_fault) in note
    assert ("owned by" if how == "other-owner" else "chmod go-w") in note
    assert "not private" in caplog.text  # said once, also on the terminal


@pytest.mark.parametrize("how", OPEN[:2])
def test_cosim_cache_reports_a_refused_folder(how, tmp_path, monkeypatch, capsys):
    lib, _ = _genuine(tmp_path, monkeypatch)
    _plant(tmp_path / "second", lib.name, lib, None)
    at_fault = _open_up(tmp_path, how, monkeypatch)
    monkeypatch.setenv("TELEOP_COSIM_CACHE", str(tmp_path / "second"))
    assert main(["cache"]) == 0
    out = capsys.readouterr().out
    assert "refused" in out and str(at_fault) in out and "chmod go-w" in out
    assert main(["cache", "--clear"]) == 1  # a refused folder is fixed first
    assert "not cleared" in capsys.readouterr().err
    assert (tmp_path / "second" / "codegen" / lib.name).exists()


# -- the FMU cache -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> fb.BuildResult:
    """robot2dof (FMI 2) built once for the module, in a private cache of its own."""
    return fb.build("robot2dof", fmi_version=2, cache_dir=tmp_path_factory.mktemp("fmus"))


def _copy_cache(built: fb.BuildResult, cache: Path) -> Path:
    cache.mkdir(mode=0o700)
    for f in (built.path, _record(built.path)):
        if f.exists():
            shutil.copy2(f, cache / f.name)
    return cache / built.path.name


def test_fmu_cache_is_private_whatever_the_umask(tmp_path):
    old = os.umask(0)
    try:
        r = fb.build("robot2dof", fmi_version=2, cache_dir=tmp_path / "new" / "fmus")
    finally:
        os.umask(old)
    assert r.rebuilt
    assert _mode(tmp_path / "new") == _mode(tmp_path / "new" / "fmus") == 0o700
    files = sorted((tmp_path / "new" / "fmus").iterdir())
    assert set(files) == {_record(r.path), r.path}
    assert {f.name: _mode(f) for f in files} == {f.name: 0o600 for f in files}
    again = fb.build("robot2dof", fmi_version=2, cache_dir=tmp_path / "new" / "fmus")
    assert not again.rebuilt and again.path == r.path  # it matches its record: reused


@pytest.mark.parametrize("change", ["no-record", "other-build-record", "corrupted-zip"])
def test_a_planted_or_corrupted_fmu_is_rebuilt(change, built, tmp_path, caplog):
    other = fb.build(
        "robot2dof", fmi_version=2, cache_dir=tmp_path / "other", params={"alpha1": 0.1}
    )
    cached = _copy_cache(built, tmp_path / "c")
    record = _record(cached)
    if change == "no-record":  # a valid FMU of other parameters under this name
        shutil.copyfile(other.path, cached)
        record.unlink(missing_ok=True)
    elif change == "other-build-record":  # a consistent pair of another build
        shutil.copyfile(other.path, cached)
        rec = json.loads(_record(other.path).read_text())
        record.write_text(json.dumps({**rec, "file": cached.name}))
    else:
        data = bytearray(cached.read_bytes())
        data[len(data) // 2] ^= 0xFF
        cached.write_bytes(bytes(data))
    planted = _sha(cached)
    r = fb.build("robot2dof", fmi_version=2, cache_dir=tmp_path / "c")
    assert r.rebuilt and r.path == cached and _sha(cached) != planted
    assert json.loads(record.read_text())["sha256"] == _sha(cached)
    if change != "no-record":
        assert "rebuilding the cached FMU" in caplog.text


@pytest.mark.parametrize("how", OPEN)
def test_an_open_fmu_cache_is_refused(how, built, tmp_path, monkeypatch, capsys):
    cached = _copy_cache(built, tmp_path / "second")
    before = _sha(cached)
    at_fault = _open_up(tmp_path, how, monkeypatch)
    try:
        with pytest.raises(fb.FMUBuildError, match=r"FMU cache .* not private") as ei:
            fb.build("robot2dof", fmi_version=2, cache_dir=tmp_path / "second")
        assert type(ei.value).__name__ == "UnsafeCacheError"
        assert str(at_fault) in str(ei.value)
        monkeypatch.setenv("TELEOP_COSIM_CACHE", str(tmp_path / "second"))
        assert main(["fmu", "build"]) == 1
    finally:
        tmp_path.chmod(0o700)
    err = capsys.readouterr().err
    assert "not private" in err and "Traceback" not in err
    assert _sha(cached) == before  # nothing written there


def test_a_scenario_with_an_fmu_names_the_refused_cache(tmp_path, monkeypatch):
    from cosim.errors import CosimError

    cache = tmp_path / "open"
    cache.mkdir(mode=0o700)
    cache.chmod(0o777)
    monkeypatch.setenv("TELEOP_COSIM_CACHE", str(cache))
    text = (
        "blocks:\n  p: {type: fmu, params: {plant: robot2dof}}\nsolver: {step: 0.01, stop: 0.1}\n"
    )
    with pytest.raises(CosimError, match=r"FMU cache .* not private"):
        api.validate(scenario(text))
    assert list(cache.iterdir()) == []
