"""Bounded unzipping of FMUs and SSP archives: a zip is checked from its central directory
before anything is written, and counted while it is written.

Before writing (:func:`check`), from the central directory:

- **entries**: at most :data:`MAX_ENTRIES` (10 000) in the archive;
- **size**: the entries to unpack declare at most :data:`MAX_BYTES` (512 MiB) in all;
- **ratio**: an entry above :data:`RATIO_FROM` (1 MiB) unpacked is compressed at most
  :data:`MAX_RATIO` (200:1); deflate reaches about 1000:1 on zeros, real binaries, XML and
  tables stay far below 100:1;
- **paths**: no absolute path, drive letter, backslash, NUL or ``..``; no symbolic link; no
  name twice.

While writing (:func:`extract`): each entry goes to a temporary name beside its place and is
renamed there when whole; the bytes actually unpacked are counted against the entry's declared
size and the limit (declared sizes can lie), and at the first problem everything this call
wrote is removed again (files it replaced keep the new version only if the call completed).

The limits are raised for one process with ``TELEOP_COSIM_UNZIP_MAX_BYTES`` (bytes, or with a
``K``/``M``/``G`` suffix: ``2G``), ``TELEOP_COSIM_UNZIP_MAX_RATIO`` and
``TELEOP_COSIM_UNZIP_MAX_ENTRIES``, or per call with a :class:`Limits`. Every refusal is an
:class:`UnsafeArchiveError` that names the archive, the entry, the size or ratio, the limit and
the variable that raises it.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
import zipfile
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import BinaryIO

from cosim.errors import FMUError

MAX_BYTES = 512 * 2**20
MAX_RATIO = 200.0
RATIO_FROM = 2**20
MAX_ENTRIES = 10_000
ENV_BYTES = "TELEOP_COSIM_UNZIP_MAX_BYTES"
ENV_RATIO = "TELEOP_COSIM_UNZIP_MAX_RATIO"
ENV_ENTRIES = "TELEOP_COSIM_UNZIP_MAX_ENTRIES"
CHUNK = 1 << 20
_SUFFIXES = {"K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}


class UnsafeArchiveError(FMUError):
    """An archive that would unpack to too much, too compressed, or outside its folder."""


@dataclass(frozen=True)
class Limits:
    """What one archive may unpack to (see the module's docstring)."""

    max_bytes: int = MAX_BYTES
    max_ratio: float = MAX_RATIO
    max_entries: int = MAX_ENTRIES
    ratio_from: int = RATIO_FROM

    @classmethod
    def from_env(cls) -> Limits:
        """The defaults, each raised (or lowered) by its environment variable."""
        return cls(
            max_bytes=_env_number(ENV_BYTES, MAX_BYTES, sizes=True),
            max_ratio=_env_number(ENV_RATIO, MAX_RATIO),
            max_entries=_env_number(ENV_ENTRIES, MAX_ENTRIES),
        )


def _env_number(name: str, default: float, sizes: bool = False) -> int | float:
    text = os.environ.get(name, "").strip()
    if not text:
        return default
    scale = 1
    if sizes and text[-1:].upper() in _SUFFIXES:
        scale, text = _SUFFIXES[text[-1].upper()], text[:-1]
    try:
        value = float(text) * scale
    except ValueError:
        value = -1.0
    if not value > 0 or value == float("inf"):
        example = "2G or 2147483648" if sizes else "1000"
        raise UnsafeArchiveError(
            f"{name}={os.environ[name]!r} is not a positive number; give e.g. {name}={example}"
        )
    return value if isinstance(default, float) else int(value)


def _size(n: float) -> str:
    for unit, scale in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= scale:
            return f"{n / scale:.1f} {unit} ({int(n)} bytes)"
    return f"{int(n)} bytes"


def _raise_with(name: str, limit: str) -> str:
    return f"if you trust the archive, raise the limit: {name}={limit}"


def _unsafe_name(info: zipfile.ZipInfo) -> str | None:
    """Why an entry's name or kind may not be unpacked, or None."""
    name = info.filename
    if "\\" in name or "\0" in name:
        return "a backslash or NUL in its name (zip names use forward slashes)"
    if name.startswith("/") or (len(name) > 1 and name[1] == ":"):
        return "an absolute path"
    if ".." in PurePosixPath(name).parts:
        return "a '..' in its path (it would land outside the folder)"
    if stat.S_ISLNK(info.external_attr >> 16):
        return "it is a symbolic link"
    return None


def check(
    archive: str | Path,
    *,
    members: Iterable[str] | None = None,
    limits: Limits | None = None,
) -> list[zipfile.ZipInfo]:
    """The entries of ``archive`` to unpack (``members``, else all), checked against
    ``limits`` (default :meth:`Limits.from_env`) from the central directory alone; nothing is
    written. Raises :class:`UnsafeArchiveError`, or :class:`FMUError` for a file that is not
    a readable zip archive."""
    archive = Path(archive)
    lim = limits if limits is not None else Limits.from_env()
    try:
        with zipfile.ZipFile(archive) as z:
            infos = z.infolist()
    except (OSError, zipfile.BadZipFile, zipfile.LargeZipFile, EOFError) as e:
        raise FMUError(f"{archive}: cannot read the zip archive ({e})") from None
    if len(infos) > lim.max_entries:
        raise UnsafeArchiveError(
            f"{archive}: {len(infos)} entries in the archive, more than the limit of "
            f"{lim.max_entries}; {_raise_with(ENV_ENTRIES, str(len(infos)))}"
        )
    seen: set[str] = set()
    for info in infos:
        why = _unsafe_name(info)
        if why is not None:
            raise UnsafeArchiveError(
                f"{archive}: entry {info.filename!r} is refused: {why}; the archive is not unpacked"
            )
        key = str(PurePosixPath(info.filename))
        if key in seen and not info.is_dir():
            raise UnsafeArchiveError(
                f"{archive}: entry {info.filename!r} is in the archive twice (one would "
                "overwrite the other); the archive is not unpacked"
            )
        seen.add(key)
    if members is None:
        chosen = infos
    else:
        by_name = {i.filename: i for i in infos}
        chosen = []
        for m in members:
            if m not in by_name:
                raise FMUError(f"{archive}: the archive has no entry {m!r}")
            chosen.append(by_name[m])
    total = 0
    whole = sum(i.file_size for i in chosen)
    for info in chosen:
        size = info.file_size
        ratio = size / max(info.compress_size, 1)
        if size > lim.ratio_from and ratio > lim.max_ratio:
            also = ""
            if whole > lim.max_bytes:
                also = (
                    f" (the archive unpacks to {_size(whole)}, beyond the limit of "
                    f"{_size(lim.max_bytes)} too: {ENV_BYTES}={_env_size(whole, chosen)})"
                )
            raise UnsafeArchiveError(
                f"{archive}: entry {info.filename!r} unpacks to {_size(size)} from "
                f"{_size(info.compress_size)}, compressed {ratio:.0f}:1, beyond the limit of "
                f"{lim.max_ratio:g}:1 for entries above {_size(lim.ratio_from)} (a zip bomb?); "
                f"nothing was unpacked; {_raise_with(ENV_RATIO, f'{ratio * 1.01:.0f}')}{also}"
            )
        total += size
        if total > lim.max_bytes:
            raise UnsafeArchiveError(
                f"{archive}: entry {info.filename!r} of {_size(size)} brings what the archive "
                f"unpacks to {_size(total)}, beyond the limit of {_size(lim.max_bytes)}; "
                f"nothing was unpacked; {_raise_with(ENV_BYTES, _env_size(total, chosen))}"
            )
    return chosen


def _env_size(so_far: int, chosen: list[zipfile.ZipInfo]) -> str:
    """A value of :data:`ENV_BYTES` that would let all of ``chosen`` through."""
    need = max(so_far, sum(i.file_size for i in chosen))
    return f"{-(-need // 2**20)}M"


def extract(
    archive: str | Path,
    dest: str | Path,
    *,
    members: Iterable[str] | None = None,
    limits: Limits | None = None,
) -> list[Path]:
    """Unpack ``archive`` (``members``, else every entry) into the folder ``dest`` (created if
    need be) after :func:`check`; returns the files written. The bytes are counted as they are
    written: an entry longer than it declared, or the total beyond the limit, stops the
    extraction. On any error, everything this call wrote (files and the folders it made) is
    removed and :class:`UnsafeArchiveError` or :class:`FMUError` names the archive and the
    entry."""
    archive, dest = Path(archive), Path(dest)
    lim = limits if limits is not None else Limits.from_env()
    chosen = check(archive, members=members, limits=lim)
    made_dirs: list[Path] = []
    written: list[Path] = []
    tmp: Path | None = None
    total = 0
    current = ""
    try:
        _makedirs(dest, made_dirs)
        root = dest.resolve()
        with zipfile.ZipFile(archive) as z:
            for info in chosen:
                current = info.filename
                target = dest.joinpath(*PurePosixPath(info.filename).parts)
                if not target.resolve().is_relative_to(root):  # a link already in dest
                    raise UnsafeArchiveError(
                        f"{archive}: entry {info.filename!r} would be written outside "
                        f"{dest} (through a symbolic link there); nothing is kept"
                    )
                if info.is_dir():
                    _makedirs(target, made_dirs)
                    continue
                _makedirs(target.parent, made_dirs)
                fd, name = tempfile.mkstemp(
                    dir=target.parent, prefix=f".{target.name}.", suffix=".part"
                )
                tmp = Path(name)
                with z.open(info) as src, os.fdopen(fd, "wb") as out:
                    total = _copy_counted(src, out, info, total, archive, lim)
                os.chmod(tmp, 0o644)
                os.replace(tmp, target)
                tmp = None
                written.append(target)
    except UnsafeArchiveError:
        _undo(tmp, written, made_dirs)
        raise
    except (zipfile.BadZipFile, zipfile.LargeZipFile, NotImplementedError, EOFError) as e:
        _undo(tmp, written, made_dirs)
        raise FMUError(f"{archive}: entry {current!r} cannot be unpacked ({e})") from None
    except OSError as e:
        _undo(tmp, written, made_dirs)
        where = f"entry {current!r}" if current else f"folder {dest}"
        raise FMUError(f"{archive}: cannot unpack {where} into {dest}: {e.strerror or e}") from None
    except BaseException:
        _undo(tmp, written, made_dirs)
        raise
    return written


def _copy_counted(
    src: BinaryIO, out: BinaryIO, info: zipfile.ZipInfo, total: int, archive: Path, lim: Limits
) -> int:
    """Copy one entry, counting the bytes unpacked: beyond what the entry declares, or the
    archive's ``total`` beyond the limit, is an :class:`UnsafeArchiveError`. Returns the new
    total."""
    size = 0
    while chunk := src.read(CHUNK):
        size += len(chunk)
        total += len(chunk)
        if size > info.file_size:
            raise UnsafeArchiveError(
                f"{archive}: entry {info.filename!r} unpacks to more than the "
                f"{_size(info.file_size)} it declares (a forged archive); nothing is kept"
            )
        if total > lim.max_bytes:
            raise UnsafeArchiveError(
                f"{archive}: entry {info.filename!r} brings what the archive unpacks to "
                f"beyond the limit of {_size(lim.max_bytes)}; nothing is kept; "
                + _raise_with(ENV_BYTES, f"{2 * lim.max_bytes >> 20}M")
            )
        out.write(chunk)
    return total


def _makedirs(path: Path, made: list[Path]) -> None:
    """``mkdir -p path``, remembering each folder it creates (outermost first)."""
    missing = []
    p = path
    while not p.exists() and not p.is_symlink():
        missing.append(p)
        if p.parent == p:
            break
        p = p.parent
    for d in reversed(missing):
        d.mkdir()
        made.append(d)


def _undo(tmp: Path | None, written: list[Path], made_dirs: list[Path]) -> None:
    """Remove what an extraction wrote: its temporary file, its files, its folders."""
    for f in [*([tmp] if tmp is not None else []), *reversed(written)]:
        with contextlib.suppress(OSError):
            f.unlink()
    for d in reversed(made_dirs):  # innermost first; a folder someone else filled stays
        with contextlib.suppress(OSError):
            d.rmdir()
