"""Run folders you can trust: one run at a time, only the new run's files, no half-written file.

- **One run at a time.** A run holds an exclusive ``flock`` on ``.cosim-run.lock`` in its
  folder for as long as it lasts; the file names the run's pid. A second run on the same
  folder refuses at once, naming that pid. The kernel drops the lock when its process ends,
  however it ends, so a lock file left by a killed run is stale by construction and is simply
  taken over.
- **Only the new run's files.** A folder that held an earlier run (its ``run.json`` there) has
  that run's files removed before the new run writes anything (``signals.csv``,
  ``metrics.json``, ``run.json``, ``scenario.resolved.yaml``, the plots its ``run.json`` lists,
  temporary files of ours). A folder holding anything else, a ``signals.csv`` without a
  ``run.json`` included, is refused with the names: nothing a run did not write is deleted.
  A ``run.json`` that a full disk cut short (empty, or the beginning of one of ours that does
  not parse) still marks an earlier run's folder, and so does one of a run that never closed
  (``status: running``): their plots are not listed, so every ``plots/*.png`` counts as theirs.
- **No half-written file.** JSON, YAML and plots are written to a uniquely named temporary
  file in the same folder and renamed over the target (a reader sees the old or the new
  file); on a write error the temporary file is removed and :class:`OutputWriteError` names
  the file. ``signals.csv`` is streamed and kept whole-row: a failed write is cut back to the
  last whole row. The last resort for ``run.json`` on a full disk, :func:`overwrite_in_place`,
  leaves the old text or the new one, never a mix, and no empty file where it need not.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import tempfile
from pathlib import Path

from cosim.errors import CosimError

LOCK_NAME = ".cosim-run.lock"
#: what a run writes at the top of its folder
RUN_FILES = ("signals.csv", "metrics.json", "run.json", "scenario.resolved.yaml")
PLOTS_DIR = "plots"


class OutputFolderError(CosimError):
    """The output folder cannot be used (in use by another run, holds other files)."""


class OutputWriteError(CosimError):
    """A result file could not be written (full disk, file size limit, permissions)."""

    def __init__(self, path: Path | str, err: OSError | str, detail: str = ""):
        why = err if isinstance(err, str) else (err.strerror or str(err))
        super().__init__(f"cannot write {path}: {why}{detail}")
        self.path = Path(path)
        self.errno = getattr(err, "errno", None)


def _ours(name: str, plots: bool = False) -> bool:
    """A temporary file of :func:`write_atomic` (``.NAME.XXXX.tmp``) for a run's file, or of
    earlier versions (``NAME.tmp``)."""
    if not name.endswith(".tmp"):
        return False
    if name.startswith("."):
        name = name[1:].rsplit(".", 2)[0]
    else:
        name = name[: -len(".tmp")]
    return name.endswith(".png") if plots else name in RUN_FILES


class RunFolder:
    """The output folder of one run: ``with RunFolder(path) as folder:`` creates it, takes its
    lock (or raises :class:`OutputFolderError`), removes an earlier run's files, and releases
    the lock at the end."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self._fd: int | None = None

    def __enter__(self) -> RunFolder:
        self.acquire()
        try:
            self.clear_previous()
        except BaseException:
            self.release()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def acquire(self) -> None:
        """Create the folder and take its lock."""
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise OutputWriteError(self.path, e) from None
        lock = self.path / LOCK_NAME
        for _ in range(10):  # retried only when the lock file was replaced meanwhile
            try:  # never through a symbolic link: the lock must not write elsewhere
                fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
            except OSError as e:
                if e.errno == errno.ELOOP:
                    raise OutputFolderError(
                        f"{lock} is a symbolic link: a run writes its lock only into its own "
                        "folder; remove the link"
                    ) from None
                raise OutputWriteError(lock, e) from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as e:
                holder = _read_pid(fd)
                os.close(fd)
                if e.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise OutputWriteError(lock, e) from None
                who = f"pid {holder}" if holder else "another process"
                raise OutputFolderError(
                    f"output folder {self.path} is in use by another run ({who}); wait for "
                    "it to end or choose another --out folder"
                ) from None
            # the holder before us may have removed the file after we opened it: the lock
            # must be on the file that is at the path now
            try:
                same = os.stat(lock).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if not same:
                os.close(fd)
                continue
            try:
                os.ftruncate(fd, 0)
                os.write(fd, f"{os.getpid()}\n".encode())
            except OSError as e:  # a full disk: the lock holds all the same
                del e
            self._fd = fd
            return
        raise OutputFolderError(f"cannot lock output folder {self.path}: it keeps changing")

    def release(self) -> None:
        if self._fd is None:
            return
        with contextlib.suppress(OSError):
            os.unlink(self.path / LOCK_NAME)
        os.close(self._fd)  # closing drops the lock
        self._fd = None

    def clear_previous(self) -> None:
        """Remove an earlier run's files; refuse a folder that holds anything else. A file is
        an earlier run's only if that run's ``run.json`` is there: the run files it names
        (``signals.csv``, ``metrics.json``, ``scenario.resolved.yaml``, the plots it lists) and
        temporary files of ours. A ``run.json`` cut short by a full disk (:func:`cut_short`)
        or of a run that never closed (``status: running``) lists no plots: every
        ``plots/*.png`` is then the earlier run's."""
        run_json = self.path / "run.json"
        previous = read_run_json(run_json)
        unclosed = cut_short(run_json) if previous is None else previous.get("status") == "running"
        earlier = previous is not None or unclosed
        plots = set(previous.get("plots", [])) if previous is not None else set()

        def plot_of_earlier_run(f: Path) -> bool:
            if not f.is_file() or f.is_symlink():
                return False
            listed = f"{PLOTS_DIR}/{f.name}" in plots or (unclosed and f.name.endswith(".png"))
            return listed or _ours(f.name, plots=True)

        stale: list[Path] = []
        foreign: list[str] = []
        for entry in sorted(self.path.iterdir()):
            name = entry.name
            if name == LOCK_NAME:
                continue
            if (name in RUN_FILES and earlier) or _ours(name):
                if entry.is_file() or entry.is_symlink():
                    stale.append(entry)
                    continue
            elif name == PLOTS_DIR and entry.is_dir() and not entry.is_symlink():
                inside = sorted(entry.iterdir())
                others = [f.name for f in inside if not plot_of_earlier_run(f)]
                if not others:
                    stale.extend(inside)
                    stale.append(entry)
                    continue
                foreign += [f"{PLOTS_DIR}/{n}" for n in others]
                continue
            foreign.append(name + ("/" if entry.is_dir() else ""))
        if foreign:
            more = f" and {len(foreign) - 6} more" if foreign[6:] else ""
            shown = ", ".join(foreign[:6]) + more
            raise OutputFolderError(
                f"output folder {self.path} holds files that no run wrote ({shown}); a run "
                "folder holds only one run's files: choose an empty or new --out folder, or "
                "remove them"
            )
        for f in stale:
            try:
                f.rmdir() if f.is_dir() and not f.is_symlink() else f.unlink()
            except FileNotFoundError:
                pass
            except OSError as e:
                raise OutputWriteError(f, f"cannot remove the earlier run's file: {e}") from None


#: how every ``run.json`` of ours begins, whitespace left out (``json_text`` of ``run_info``)
RUN_JSON_HEAD = '{"status":'
#: the most of a ``run.json`` that is read (a run's is a few kB)
RUN_JSON_MAX = 1_000_000


def _run_json_text(path: Path) -> str | None:
    """The text of ``path`` if it is a regular file (not a link) of at most
    :data:`RUN_JSON_MAX` bytes, else None."""
    if path.is_symlink() or not path.is_file():
        return None
    try:
        with open(path, "rb") as f:
            raw = f.read(RUN_JSON_MAX + 1)
    except OSError:
        return None
    return raw.decode("utf-8", "replace") if len(raw) <= RUN_JSON_MAX else None


def read_run_json(path: Path) -> dict | None:
    """The ``run.json`` of an earlier run in the folder, or None (absent, or not a run's)."""
    import json

    text = _run_json_text(path)
    if text is None:
        return None
    try:
        data = json.loads(text)
    except ValueError:
        return None
    if not isinstance(data, dict) or "status" not in data or "versions" not in data:
        return None
    return data


def cut_short(path: Path) -> bool:
    """Whether ``path`` is a ``run.json`` of ours that a full disk cut short: empty (or only
    NUL bytes and blanks, as some file systems leave an unwritten end), or the beginning of
    one (it starts as every run's does, ``{"status":``) that does not parse. Another tool's
    ``run.json``, valid JSON or text that starts otherwise, is not."""
    import json

    text = _run_json_text(path)
    if text is None:
        return False
    body = text.strip(" \t\r\n\x00")
    if not body:
        return True
    head = "".join(body[:64].split())
    if not (head.startswith(RUN_JSON_HEAD) or RUN_JSON_HEAD.startswith(head)):
        return False
    try:
        json.loads(body)
    except ValueError:
        return True
    return False


def is_run_folder(path: Path) -> bool:
    """Whether ``path`` holds a run (its ``run.json``, also one cut short by a full disk):
    other commands must not write there."""
    run_json = Path(path) / "run.json"
    return read_run_json(run_json) is not None or cut_short(run_json)


def _read_pid(fd: int) -> int | None:
    try:
        text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None


def write_atomic(path: Path, data: bytes | str) -> None:
    """Write ``data`` to ``path`` through a uniquely named temporary file in the same folder,
    renamed over it; on any error the temporary file is removed and :class:`OutputWriteError`
    names ``path``."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            f.write(raw)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
        tmp = None
    except OSError as e:
        raise OutputWriteError(path, e) from None
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def overwrite_in_place(path: Path, data: bytes | str) -> None:
    """The last resort for ``run.json`` when :func:`write_atomic` failed (a full disk has no
    room for a second copy): write ``data`` over the file's old text, in the room that text
    holds, and cut the file to the new length.

    It leaves the old text or the new one, never a mix: the old file is not truncated first,
    and if the new text does not fit, the old one is put back (it fits in its own room). A
    file that was empty or absent and could not be written is removed, unless the folder
    holds other files of the run (``signals.csv``, ...): an empty ``run.json`` then still marks
    the folder as a run's (:func:`cut_short`), so a later run may reuse it. Any failure is an
    :class:`OutputWriteError` naming ``path``."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    except OSError as e:
        raise OutputWriteError(path, e) from None
    try:
        old = _read_fd(fd, RUN_JSON_MAX)
        try:
            _write_at_start(fd, raw)
            os.ftruncate(fd, len(raw))  # shrinking needs no room
        except OSError as e:
            detail = ""
            if old:
                try:
                    _write_at_start(fd, old)
                    os.ftruncate(fd, len(old))
                    detail = " (its earlier text is kept)"
                except OSError:
                    old = None
            if not old:
                with contextlib.suppress(OSError):
                    os.ftruncate(fd, 0)
                if not _other_run_files(path):
                    with contextlib.suppress(OSError):
                        os.unlink(path)
            raise OutputWriteError(path, e, detail) from None
    finally:
        os.close(fd)


def _read_fd(fd: int, limit: int) -> bytes | None:
    """The whole file ``fd`` is open on, or None if it is longer than ``limit`` bytes."""
    size = os.fstat(fd).st_size
    if size > limit:
        return None
    parts, at = [], 0
    while at < size:
        chunk = os.pread(fd, size - at, at)
        if not chunk:
            break
        parts.append(chunk)
        at += len(chunk)
    return b"".join(parts)


def _write_at_start(fd: int, raw: bytes) -> None:
    view, done = memoryview(raw), 0
    while done < len(view):
        done += os.pwrite(fd, view[done:], done)


def _other_run_files(path: Path) -> bool:
    """Whether ``path``'s folder holds a run file besides ``path`` (or a plots folder)."""
    folder = path.parent
    names = [n for n in (*RUN_FILES, PLOTS_DIR) if n != path.name]
    return any(os.path.lexists(folder / n) for n in names)


class CsvWriter:
    """Streams CSV text to ``path`` in whole rows: each block of rows goes out in one
    unbuffered write; if the write fails the file is cut back to its last whole row and
    :class:`OutputWriteError` names the file (later blocks are then dropped: the run has
    already failed on it)."""

    def __init__(self, path: Path, header: str):
        self.path = path
        self.size = 0
        self.rows = 0
        self.error: OutputWriteError | None = None
        try:
            self.fd: int | None = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        except OSError as e:
            raise OutputWriteError(path, e) from None
        self.write(header, 0)

    def write(self, text: str, rows: int) -> None:
        if self.error is not None or self.fd is None:
            return
        data = memoryview(text.encode("utf-8"))
        done = 0
        try:
            while done < len(data):
                done += os.write(self.fd, data[done:])
        except OSError as e:
            with contextlib.suppress(OSError):
                os.ftruncate(self.fd, self.size)
            self.error = OutputWriteError(
                self.path, e, f" (it holds the first {self.rows} rows, each whole)"
            )
            raise self.error from None
        self.size += len(data)
        self.rows += rows

    def close(self) -> None:
        if self.fd is not None:
            with contextlib.suppress(OSError):
                os.close(self.fd)
            self.fd = None


def write_png(fig, path: Path, dpi: int = 110) -> None:
    """Matplotlib figure ``fig`` as a PNG at ``path``, written atomically (:func:`write_atomic`),
    and closed whatever happens."""
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    try:
        fig.savefig(buf, dpi=dpi, format="png")
    finally:
        plt.close(fig)
    write_atomic(path, buf.getvalue())
