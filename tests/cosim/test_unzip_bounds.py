"""Bounded unzipping (:mod:`cosim.fmi.unzip`): an FMU or SSP archive that would unpack to too
much, too compressed, too many entries, or outside its folder is refused from its central
directory before a byte is written, and what an extraction wrote is removed when it stops.

The zip bombs are written by hand (:func:`zip_file`): a deflate block of 1 MiB of zeros is
about 1 kB and blocks after a full flush can be repeated, so a 1 GiB entry costs 1 MB and a CRC,
never 1 GiB of disk. Tests that would unpack on code without the bounds use modest sizes with
the limits lowered through their environment variables."""

from __future__ import annotations

import functools
import io
import os
import re
import shutil
import stat
import struct
import tempfile
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import pytest

from cosim.cli import main
from cosim.errors import FMUError
from tests.cosim.conftest import other_robot_fmu

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
MiB = 2**20
GiB = 2**30
PORTS = (
    "ports: {tau: [torque1, torque2], tau_ext: [ext1, ext2], q: [pos1, pos2], "
    "qd: [vel1, vel2], qdd: [acc1, acc2]}"
)


# -- archives written by hand --------------------------------------------------------------------


@dataclass
class Entry:
    """One zip entry: ``data`` bytes, or an int for that many MiB of zeros; ``declared`` the
    uncompressed size the central directory claims (default: the real one)."""

    name: str
    data: bytes | int
    mode: int = 0o100644
    declared: int | None = None


@functools.cache
def _zeros(mib: int) -> tuple[bytes, int]:
    """Raw deflate data of ``mib`` MiB of zeros and its CRC-32."""
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    block = c.compress(bytes(MiB)) + c.flush(zlib.Z_FULL_FLUSH)  # byte-aligned, no history
    crc, chunk = 0, bytes(MiB)
    for _ in range(mib):
        crc = zlib.crc32(chunk, crc)
    return block * mib + b"\x03\x00", crc  # + an empty final block


def zip_file(path: Path, entries: list[Entry]) -> Path:
    """Write ``entries`` as a zip archive at ``path`` (deflated, DOS date 1980-01-01)."""
    out, central = io.BytesIO(), io.BytesIO()
    for e in entries:
        if isinstance(e.data, int):
            raw, crc = _zeros(e.data)
            size = e.data * MiB
        else:
            c = zlib.compressobj(9, zlib.DEFLATED, -15)
            raw, crc, size = c.compress(e.data) + c.flush(), zlib.crc32(e.data), len(e.data)
        size = size if e.declared is None else e.declared
        name = e.name.encode()
        offset = out.tell()
        fields = (20, 0, 8, 0, 0x21, crc, len(raw), size, len(name))
        out.write(struct.pack("<IHHHHHIIIHH", 0x04034B50, *fields, 0) + name + raw)
        central.write(
            struct.pack(
                "<IHHHHHHIIIHHHHHII", 0x02014B50, 0x0314, *fields, 0, 0, 0, 0, e.mode << 16, offset
            )
            + name
        )
    cd = central.getvalue()
    n = len(entries)
    tail = struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, n, n, len(cd), out.tell(), 0)
    path.write_bytes(out.getvalue() + cd + tail)
    return path


def with_entries(fmu: Path, out: Path, extra: list[Entry]) -> Path:
    """``fmu``'s entries plus ``extra``, as ``out``."""
    with zipfile.ZipFile(fmu) as z:
        own = [Entry(i.filename, z.read(i)) for i in z.infolist()]
    return zip_file(out, own + extra)


@pytest.fixture(scope="module")
def robot(tmp_path_factory) -> Path:
    return other_robot_fmu(tmp_path_factory.mktemp("unzip_fmu"), "robot.fmu")


@pytest.fixture
def private_tmp(tmp_path, monkeypatch) -> Path:
    """Temporary folders (the FMU extraction's) go under ``tmp_path/t``, to be counted."""
    t = tmp_path / "t"
    t.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(t))
    return t


def test_the_handmade_archives_are_what_zipfile_reads(tmp_path):
    z = zip_file(tmp_path / "a.zip", [Entry("a.txt", b"hello"), Entry("z.bin", 3)])
    with zipfile.ZipFile(z) as f:
        assert f.read("a.txt") == b"hello" and f.read("z.bin") == bytes(3 * MiB)
        assert f.getinfo("z.bin").compress_size < 4000


# -- FMUs ----------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def bomb_fmu(robot, tmp_path_factory) -> Path:
    """The robot FMU with a 1 GiB resource of zeros (1 MB on disk)."""
    out = tmp_path_factory.mktemp("bomb") / "bomb.fmu"
    return with_entries(robot, out, [Entry("resources/zeros.bin", 1024)])


def test_fmu_inspect_and_validate_refuse_a_1_gib_resource_before_any_run(
    bomb_fmu, tmp_path, capsys
):
    assert bomb_fmu.stat().st_size < 2 * MiB
    assert main(["fmu", "inspect", str(bomb_fmu)]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert f"{bomb_fmu}: entry 'resources/zeros.bin' unpacks to 1.0 GiB" in err
    assert re.search(r"compressed \d+:1, beyond the limit of 200:1", err), err
    assert "TELEOP_COSIM_UNZIP_MAX_RATIO=" in err
    sc = tmp_path / "s.yaml"
    sc.write_text(
        f"blocks:\n  p: {{type: fmu, params: {{path: {bomb_fmu}, {PORTS}}}}}\n"
        "solver: {step: 0.001, stop: 0.01}\n"
    )
    assert main(["validate", str(sc)]) == 1
    assert "resources/zeros.bin" in capsys.readouterr().err


def test_the_total_size_limit_and_raising_it(robot, tmp_path, monkeypatch, capsys):
    fmu = with_entries(robot, tmp_path / "big.fmu", [Entry("resources/t.bin", os.urandom(MiB))])
    monkeypatch.setenv("TELEOP_COSIM_UNZIP_MAX_BYTES", "512K")
    assert main(["fmu", "inspect", str(fmu)]) == 1
    err = capsys.readouterr().err
    assert re.search(
        r"entry 'resources/t\.bin' of 1\.0 MiB \(1048576 bytes\) brings what the archive "
        r"unpacks to 1\.\d MiB .*beyond the limit of 512\.0 KiB .*TELEOP_COSIM_UNZIP_MAX_BYTES=2M",
        err,
    ), err
    monkeypatch.setenv("TELEOP_COSIM_UNZIP_MAX_BYTES", "2M")
    assert main(["fmu", "inspect", str(fmu)]) == 0


def test_the_run_refuses_a_bomb_and_leaves_no_folder(robot, tmp_path, monkeypatch, private_tmp):
    """handle._extract, where a run unpacks its FMUs: a resource of 16 MiB of zeros (1000:1)
    is refused from the central directory; with the ratio limit raised it is unpacked, and
    the folder goes with the instance."""
    from cosim.fmi.handle import _extract, _release

    fmu = with_entries(robot, tmp_path / "b.fmu", [Entry("resources/zeros.bin", 16)])
    with pytest.raises(FMUError, match=r"'resources/zeros\.bin' unpacks to 16\.0 MiB.*200:1"):
        _extract(fmu)
    assert list(private_tmp.iterdir()) == []
    monkeypatch.setenv("TELEOP_COSIM_UNZIP_MAX_RATIO", "5000")
    key, folder = _extract(fmu)
    try:
        assert (Path(folder) / "resources" / "zeros.bin").stat().st_size == 16 * MiB
    finally:
        _release(key)
    assert list(private_tmp.iterdir()) == []


def test_small_entries_are_not_held_to_the_ratio(robot, tmp_path, private_tmp):
    from cosim.fmi.handle import _extract, _release

    fmu = with_entries(robot, tmp_path / "s.fmu", [Entry("resources/pad.bin", bytes(MiB))])
    key, folder = _extract(fmu)  # 1 MiB of zeros, 1000:1, but not above 1 MiB
    _release(key)
    assert Path(folder).name.startswith("teleop-cosim-fmu-")


UNSAFE = [
    ("../evil.txt", r"a '\.\.' in its path"),
    ("resources/../../evil.txt", r"a '\.\.' in its path"),
    ("/tmp/evil.txt", "an absolute path"),
    ("C:/evil.txt", "an absolute path"),
    ("resources\\evil.txt", "a backslash"),
]


@pytest.mark.parametrize(("name", "why"), UNSAFE)
def test_unsafe_paths_are_refused_before_writing(name, why, robot, tmp_path, private_tmp):
    from cosim.fmi.handle import _extract

    fmu = with_entries(robot, tmp_path / "u.fmu", [Entry(name, b"evil")])
    with pytest.raises(FMUError, match=f"entry {re.escape(repr(name))} is refused: {why}"):
        _extract(fmu)
    assert list(private_tmp.iterdir()) == []
    assert not (tmp_path / "evil.txt").exists()


def test_symbolic_links_and_twice_named_entries_are_refused(robot, tmp_path, private_tmp):
    from cosim.fmi.handle import _extract

    link = Entry("resources/passwd", b"/etc/passwd", mode=stat.S_IFLNK | 0o777)
    fmu = with_entries(robot, tmp_path / "l.fmu", [link])
    with pytest.raises(FMUError, match=r"'resources/passwd' is refused: it is a symbolic link"):
        _extract(fmu)
    twice = [Entry("resources/a.txt", b"one"), Entry("resources/a.txt", b"two")]
    fmu = with_entries(robot, tmp_path / "t.fmu", twice)
    with pytest.raises(FMUError, match=r"'resources/a\.txt' is in the archive twice"):
        _extract(fmu)
    assert list(private_tmp.iterdir()) == []


def test_too_many_entries(robot, tmp_path, monkeypatch, capsys):
    many = [Entry(f"resources/{i}.txt", b"x") for i in range(20)]
    fmu = with_entries(robot, tmp_path / "m.fmu", many)
    monkeypatch.setenv("TELEOP_COSIM_UNZIP_MAX_ENTRIES", "10")
    assert main(["fmu", "inspect", str(fmu)]) == 1
    err = capsys.readouterr().err
    assert "entries in the archive, more than the limit of 10" in err
    assert "TELEOP_COSIM_UNZIP_MAX_ENTRIES=22" in err


def test_a_bad_limit_in_the_environment_is_a_clear_error(robot, monkeypatch, capsys):
    monkeypatch.setenv("TELEOP_COSIM_UNZIP_MAX_BYTES", "lots")
    assert main(["fmu", "inspect", str(robot)]) == 1
    err = capsys.readouterr().err
    assert "TELEOP_COSIM_UNZIP_MAX_BYTES='lots' is not a positive number" in err
    assert "Traceback" not in err


def test_bytes_are_counted_while_writing_and_a_stopped_extraction_leaves_nothing(
    tmp_path, monkeypatch
):
    """A decompressor that gives more than the entry declares (zipfile itself stops at the
    declared size; another reader might not): stopped, and what was written is removed."""
    from cosim.fmi import unzip

    arc = zip_file(tmp_path / "a.zip", [Entry("a/ok.txt", b"fine"), Entry("a/b/lie.bin", b"x")])
    real_open = zipfile.ZipFile.open

    def lying_open(self, name, *a, **kw):
        if getattr(name, "filename", name) == "a/b/lie.bin":
            return io.BytesIO(bytes(3 * MiB))
        return real_open(self, name, *a, **kw)

    monkeypatch.setattr(zipfile.ZipFile, "open", lying_open)
    dest = tmp_path / "out"
    with pytest.raises(unzip.UnsafeArchiveError, match=r"'a/b/lie\.bin' unpacks to more than"):
        unzip.extract(arc, dest)
    assert not dest.exists()
    dest.mkdir()
    (dest / "mine.txt").write_text("keep")
    limits = unzip.Limits(max_bytes=MiB)
    monkeypatch.setattr(zipfile.ZipFile, "open", real_open)
    big = zip_file(tmp_path / "b.zip", [Entry("x.txt", b"a"), Entry("y.bin", 2, declared=10)])
    with pytest.raises(FMUError, match=r"'y\.bin' cannot be unpacked \(Bad CRC-32"):
        unzip.extract(big, dest, limits=limits)
    assert sorted(p.name for p in dest.iterdir()) == ["mine.txt"]  # a folder of others: kept


# -- SSP archives ----------------------------------------------------------------------------------

SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0" name="s">
  <ssd:System name="root">
    <ssd:Elements>
      <ssd:Component name="A" source="resources/robot.fmu"/>
    </ssd:Elements>
  </ssd:System>
</ssd:SystemStructureDescription>
"""


def ssp_with(path: Path, fmu: bytes | int) -> Path:
    return zip_file(path, [Entry("SystemStructure.ssd", SSD.encode()), Entry(
        "resources/robot.fmu", fmu)])  # fmt: skip


def test_ssp_import_refuses_a_component_bomb_before_writing(tmp_path, capsys):
    """The component FMU is 64 MiB of zeros in the archive: refused from the central
    directory, the FMU folder never made (unbounded, it was unpacked before the error)."""
    ssp = ssp_with(tmp_path / "bomb.ssp", 64)
    out = tmp_path / "s.yaml"
    assert main(["ssp", "import", str(ssp), "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert f"{ssp}: entry 'resources/robot.fmu' unpacks to 64.0 MiB" in err
    assert not (tmp_path / "s_ssp").exists() and not out.exists()


def test_ssp_import_into_a_folder_of_others_keeps_them(robot, tmp_path, monkeypatch, capsys):
    ssp = ssp_with(tmp_path / "big.ssp", robot.read_bytes() + os.urandom(MiB))
    fmu_dir = tmp_path / "mine"
    fmu_dir.mkdir()
    (fmu_dir / "notes.txt").write_text("keep")
    monkeypatch.setenv("TELEOP_COSIM_UNZIP_MAX_BYTES", "1M")
    args = ["ssp", "import", str(ssp), "-o", str(tmp_path / "s.yaml"), "--fmu-dir", str(fmu_dir)]
    assert main(args) == 1
    assert "beyond the limit of 1.0 MiB" in capsys.readouterr().err
    assert [p.name for p in fmu_dir.iterdir()] == ["notes.txt"]


def test_ssp_import_refuses_a_component_fmu_with_a_1_gib_resource(bomb_fmu, tmp_path, capsys):
    ssp = ssp_with(tmp_path / "inner.ssp", bomb_fmu.read_bytes())
    assert main(["ssp", "import", str(ssp), "-o", str(tmp_path / "s.yaml")]) == 1
    err = capsys.readouterr().err
    assert "component 'A' (resources/robot.fmu)" in err
    assert "entry 'resources/zeros.bin' unpacks to 1.0 GiB" in err
    assert not (tmp_path / "s.yaml").exists()
