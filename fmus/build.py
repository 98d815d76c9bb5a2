"""Build plant FMUs (FMI 2.0 or 3.0, Model Exchange + Co-Simulation) from C with gcc.

A plant is a folder ``fmus/<plant>/`` holding ``model.c`` (the equations) and
``plant.toml`` (model identifier, states, units and the variable table).  For a build
this module

1. merges the parameter overrides ``params`` into the variable table,
2. generates ``model_config.h`` and ``model_variables.c`` (the C variable table) and
   ``modelDescription.xml`` (plus ``sources/buildDescription.xml`` for FMI 3.0),
3. compiles ``fmus/src/*.c`` for the FMI version and the plant's C files with
   ``$CC``/``gcc``/``cc -shared -fPIC -O2 -std=c99`` against the FMI headers shipped
   with fmpy,
4. zips everything into ``<cache>/<plant>_fmi<N>_<key>.fmu``, mode 0600, with its digest
   record ``<plant>_fmi<N>_<key>.json`` (its sha256 and the whole key) beside it.

The cache key hashes every input that changes the result: the C sources, ``plant.toml``,
this file, the FMI headers, the FMI version, the effective parameter values and the
compiler's identity.  A second call with the same inputs returns the cached file without
compiling (``BuildResult.rebuilt`` is False; the logger ``fmus.build`` says which), if the
file matches its digest record; one that does not (corrupted, planted, an older version's) is
rebuilt. The cache folder must be private (:func:`private_cache_dir`: created 0700; one that
others could write to is refused with :class:`UnsafeCacheError`).

Default cache folder: ``$TELEOP_COSIM_CACHE`` or ``~/.cache/teleop-cosim/fmus``.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shlex
import shutil
import stat
import subprocess
import tempfile
import threading
import uuid
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from fmus.c_sources import config_h, table_c
from fmus.model_description import (
    build_description,
    model_description_2,
    model_description_3,
)
from fmus.plant import (
    PACKAGE_DIR,
    FMUBuildError,
    FMUParameterError,
    Plant,
    Variable,
    list_plants,
    load_plant,
    plant_parameters,
    resolve_params,
)

__all__ = [
    "BuildResult",
    "CompilerNotFoundError",
    "FMUBuildError",
    "FMUParameterError",
    "Plant",
    "UnsafeCacheError",
    "Variable",
    "build",
    "build_fmu",
    "default_cache_dir",
    "find_compiler",
    "list_plants",
    "load_plant",
    "plant_parameters",
]

log = logging.getLogger(__name__)

SRC_DIR = PACKAGE_DIR / "src"

#: bump when the generated files change in a way the hashed inputs do not show
GENERATOR_VERSION = "1"

CFLAGS = (
    "-shared",
    "-fPIC",
    "-O2",
    "-std=c99",
    "-ffp-contract=off",
    "-fvisibility=hidden",
    "-Wall",
    "-Wextra",
    "-Wno-unused-parameter",
)
LIBS = ("-lm",)

COMMON_HEADERS = ("model.h",)
FMI_SOURCES = {
    2: ("model_runtime.c", "fmi2_functions.c"),
    3: ("model_runtime.c", "fmi3_functions.c"),
}
FMI_HEADERS = {
    2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
    3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"),
}
GENERATED_HEADER = "model_config.h"
GENERATED_TABLE = "model_variables.c"

NO_COMPILER_MESSAGE = "no C compiler found (looked for $CC, gcc, cc): install gcc or set CC"


class CompilerNotFoundError(RuntimeError):
    """No C compiler was found (``$CC``, ``gcc`` and ``cc`` were tried)."""


# ---- plant description ----------------------------------------------------------------


# ---- compiler --------------------------------------------------------------------------


def find_compiler() -> list[str]:
    """Command of the C compiler: ``$CC`` (may hold arguments), else ``gcc``, else ``cc``."""
    candidates: list[list[str]] = []
    cc = os.environ.get("CC", "").strip()
    if cc:
        try:
            candidates.append(shlex.split(cc))
        except ValueError:
            candidates.append([cc])
    candidates += [["gcc"], ["cc"]]
    for cmd in candidates:
        if not cmd:
            continue
        exe = shutil.which(cmd[0])
        if exe:
            return [exe, *cmd[1:]]
    raise CompilerNotFoundError(NO_COMPILER_MESSAGE)


_compiler_ids: dict[tuple, str] = {}


def _compiler_identity(cc: list[str]) -> str:
    exe = Path(cc[0])
    try:
        stat = exe.stat()
        stamp = (stat.st_mtime_ns, stat.st_size)
    except OSError:
        stamp = None
    cache_key = (tuple(cc), stamp)
    if cache_key not in _compiler_ids:
        parts = []
        for arg in ("--version", "-dumpmachine"):
            try:
                out = subprocess.run([*cc, arg], capture_output=True, text=True, timeout=60)
                parts.append(out.stdout.strip())
            except (OSError, subprocess.SubprocessError) as e:
                raise CompilerNotFoundError(
                    f"{NO_COMPILER_MESSAGE} ({shlex.join(cc)} could not be run: {e})"
                ) from e
        _compiler_ids[cache_key] = "\n".join([shlex.join(cc), *parts])
    return _compiler_ids[cache_key]


# ---- private cache folders -------------------------------------------------------------
#
# A cache holds code this process loads and runs (a compiled run's shared library, an FMU's
# binary). Whoever can write the folder, or a folder above it, can put their code there under
# the expected name, and a digest beside it proves nothing: they can write a matching one. So
# the folder is the guard, as ssh's StrictModes treats ~/.ssh: every folder from the cache up to
# the home folder (or to the root) is owned by the user or root and writable by neither group
# nor others (a root-owned sticky folder such as /tmp is fine: nobody can rename another's
# entry in it). A folder that fails is refused, never repaired or used. The digest record each
# build writes beside its file (the file's sha256 and the key it was built for) catches what
# the folder check cannot: a truncated or corrupted file, a file left by an older version, a
# file copied in under another build's name; such a file is rebuilt.

#: the permissions of what a cache creates, whatever the umask
PRIVATE_DIR_MODE = 0o700
PRIVATE_FILE_MODE = 0o600
RECORD_FORMAT = 1
MAX_RECORD_BYTES = 64 * 1024
#: :func:`verify_cached`'s reason for a file without a record (an older version's, quietly
#: rebuilt; any other reason is worth a warning)
NO_RECORD = "it has no digest record"
_OPEN_FLAGS = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)


class UnsafeCacheError(FMUBuildError):
    """A cache folder others could write to (it, or a folder above it, is group- or
    world-writable, or owned by someone else): nothing in it is loaded and nothing written."""


def _owner(uid: int) -> str:
    try:
        import pwd

        return f"{pwd.getpwuid(uid).pw_name} (uid {uid})"
    except (ImportError, KeyError):
        return f"uid {uid}"


def cache_problem(folder: Path) -> str | None:
    """Why the existing ``folder`` cannot be trusted as a cache, with the fix, or None: the
    first folder from it up to the home folder (or the root) that is not owned by the user or
    root, or is writable by its group or others (a root-owned sticky folder such as /tmp
    excepted)."""
    if not hasattr(os, "geteuid"):  # pragma: no cover - no POSIX owners to check
        return None
    me = os.geteuid()
    real = Path(os.path.realpath(folder))
    try:
        home: Path | None = Path(os.path.realpath(Path.home()))
    except (RuntimeError, KeyError, OSError):  # no home folder: check up to the root
        home = None
    own_folder = "set TELEOP_COSIM_CACHE to a folder of your own"
    p = real
    while True:
        try:
            st = os.lstat(p)
        except OSError as e:
            return f"{p} cannot be examined ({e.strerror}); {own_folder}"
        if not stat.S_ISDIR(st.st_mode):
            return f"{p} is not a folder; {own_folder}"
        if st.st_uid not in (me, 0):
            return f"{p} is owned by {_owner(st.st_uid)}, not by you or root; {own_folder}"
        writable = st.st_mode & 0o022
        if writable and not (p != real and st.st_uid == 0 and st.st_mode & stat.S_ISVTX):
            who = {0o020: "its group", 0o002: "others", 0o022: "its group and others"}
            return (
                f"{p} is writable by {who[writable]} (mode {stat.S_IMODE(st.st_mode):04o}); "
                f"`chmod go-w {shlex.quote(str(p))}` and delete what the cache holds (files "
                f"planted while it was open would pass their digests), or {own_folder}"
            )
        if p == home or p.parent == p:
            return None
        p = p.parent


def refusal(what: str, folder: Path, problem: str) -> str:
    """The message for a cache refused for ``problem`` (:func:`cache_problem`)."""
    return (
        f"the {what} cache {folder} is not private, so nothing is loaded from it or "
        f"written to it: {problem}"
    )


def private_cache_dir(folder: Path, what: str) -> Path:
    """``folder`` resolved, created where missing with mode 0700 (whatever the umask), after
    :func:`cache_problem` found nothing; raises :class:`UnsafeCacheError` naming ``what`` (the
    cache's name in the message) and the folder at fault, or OSError if it cannot be made."""
    folder = Path(os.path.abspath(Path(folder).expanduser()))
    missing = []
    p = folder
    while not os.path.lexists(p) and p.parent != p:
        missing.append(p)
        p = p.parent
    for p in reversed(missing):
        try:
            os.mkdir(p, PRIVATE_DIR_MODE)
        except FileExistsError:  # made meanwhile by another process: checked below
            continue
        os.chmod(p, PRIVATE_DIR_MODE)  # the umask may have taken bits off, never added
    problem = cache_problem(folder)
    if problem is not None:
        raise UnsafeCacheError(refusal(what, folder, problem))
    return Path(os.path.realpath(folder))


def record_path(artifact: Path) -> Path:
    """The digest record beside a cached file: ``run_KEY.so`` -> ``run_KEY.json``."""
    return artifact.with_suffix(".json")


def _open_trusted(path: Path) -> tuple[int | None, str | None]:
    """An open descriptor of the regular file ``path`` (not a symbolic link), owned by the
    user or root and writable by neither group nor others, or (None, why not)."""
    try:
        fd = os.open(path, _OPEN_FLAGS | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        return None, f"{path.name} is missing"
    except OSError as e:
        return None, f"{path.name} cannot be opened ({e.strerror}; a symbolic link?)"
    st = os.fstat(fd)
    why = None
    if not stat.S_ISREG(st.st_mode):
        why = f"{path.name} is not a regular file"
    elif hasattr(os, "geteuid") and st.st_uid not in (os.geteuid(), 0):
        why = f"{path.name} is owned by {_owner(st.st_uid)}"
    elif st.st_mode & 0o022:
        why = f"{path.name} is writable by others (mode {stat.S_IMODE(st.st_mode):04o})"
    if why is not None:
        os.close(fd)
        return None, why
    return fd, None


def _digest_fd(fd: int) -> str:
    h = hashlib.sha256()
    with os.fdopen(fd, "rb") as f:  # closes fd
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def verify_cached(artifact: Path, binding: dict[str, str]) -> str | None:
    """None if the cached ``artifact`` can be used: its digest record (:func:`record_path`)
    is a private regular file that names it, holds ``binding`` (the build's key, the digest
    of its source) and the sha256 that the private regular file ``artifact`` has. Otherwise
    why not (:data:`NO_RECORD` for a file without one)."""
    fd, why = _open_trusted(record_path(artifact))
    if fd is None:
        return NO_RECORD if why and why.endswith("is missing") else why
    with os.fdopen(fd, "rb") as f:
        raw = f.read(MAX_RECORD_BYTES + 1)
    try:
        rec = json.loads(raw.decode("utf-8")) if len(raw) <= MAX_RECORD_BYTES else None
    except (UnicodeDecodeError, ValueError):
        rec = None
    if not isinstance(rec, dict) or rec.get("format") != RECORD_FORMAT:
        return "its digest record cannot be read"
    if rec.get("file") != artifact.name or any(rec.get(k) != v for k, v in binding.items()):
        return "its digest record is for another build"
    fd, why = _open_trusted(artifact)
    if fd is None:
        return why
    if _digest_fd(fd) != rec.get("sha256"):
        return "it does not match its digest (corrupted or replaced)"
    return None


def _private_temp(path: Path) -> Path:
    """A unique temporary name beside ``path`` (other processes and threads may build the
    same file): ``NAME.PID.THREAD.tmp``."""
    return path.with_name(f"{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")


def _create_private(tmp: Path):
    """``tmp`` created (it must not exist, nor be a link) for writing, mode 0600."""
    fd = os.open(
        tmp,
        os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
        | getattr(os, "O_CLOEXEC", 0),
        PRIVATE_FILE_MODE,
    )  # fmt: skip
    os.fchmod(fd, PRIVATE_FILE_MODE)  # the umask may have taken bits off, never added
    return os.fdopen(fd, "wb")


def seal_cached(tmp: Path, artifact: Path, binding: dict[str, str]) -> None:
    """Make the finished ``tmp`` (written by this process in a private cache folder) the
    cached ``artifact``: mode 0600, its digest record written (atomically, 0600), then both
    renamed into place. A reader that finds the pair half-replaced by another build rebuilds."""
    os.chmod(tmp, PRIVATE_FILE_MODE)
    fd, why = _open_trusted(tmp)
    if fd is None:  # pragma: no cover - only this user can write the private folder
        raise FMUBuildError(f"the file just built cannot be read back: {why}")
    rec = {"format": RECORD_FORMAT, "file": artifact.name, **binding, "sha256": _digest_fd(fd)}
    record = record_path(artifact)
    rec_tmp = _private_temp(record)
    try:
        with _create_private(rec_tmp) as f:
            f.write(json.dumps(rec, indent=1, sort_keys=True).encode())
        os.replace(tmp, artifact)
        os.replace(rec_tmp, record)
    finally:
        rec_tmp.unlink(missing_ok=True)


def _fmi_header_dir() -> Path:
    import fmpy

    return Path(os.path.dirname(fmpy.__file__)) / "c-code"


def _platform_folder(fmi_version: int) -> tuple[str, str]:
    """(binaries/ sub-folder, shared library suffix) for this machine."""
    import fmpy

    folder = fmpy.platform if fmi_version == 2 else fmpy.platform_tuple
    return folder, fmpy.sharedLibraryExtension


# ---- generated files -------------------------------------------------------------------


# ---- build -----------------------------------------------------------------------------


@dataclass(frozen=True)
class BuildResult:
    """Outcome of :func:`build`."""

    path: Path
    rebuilt: bool
    key: str
    plant: str
    fmi_version: int
    model_identifier: str
    instantiation_token: str
    params: dict[str, float | int] = field(default_factory=dict)


def default_cache_dir() -> Path:
    """``$TELEOP_COSIM_CACHE`` if set, else ``~/.cache/teleop-cosim/fmus``."""
    env = os.environ.get("TELEOP_COSIM_CACHE")
    if env:
        return Path(env).expanduser()
    return Path.home() / ".cache" / "teleop-cosim" / "fmus"


def _source_files(plant: Plant, fmi_version: int) -> list[tuple[str, Path]]:
    """(name in sources/, path) of the hand-written C files for this build."""
    files = [(n, SRC_DIR / n) for n in (*COMMON_HEADERS, *FMI_SOURCES[fmi_version])]
    files += [(n, plant.directory / n) for n in (*plant.c_headers, *plant.c_sources)]
    names = [n for n, _ in files]
    if len(set(names)) != len(names) or {GENERATED_HEADER, GENERATED_TABLE} & set(names):
        raise FMUBuildError(f"plant {plant.name!r}: C file names collide with the runtime's")
    return files


def build(
    plant: str = "robot2dof",
    *,
    fmi_version: int = 2,
    params: dict[str, float] | None = None,
    out_dir: Path | None = None,
    cache_dir: Path | None = None,
) -> BuildResult:
    """Build (or fetch from the cache) the FMU of ``plant``; see :func:`build_fmu`."""
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version must be 2 or 3, got {fmi_version!r}")
    p = load_plant(plant)
    values = resolve_params(p, params)
    files = _source_files(p, fmi_version)
    header_dir = _fmi_header_dir()
    headers = [header_dir / h for h in FMI_HEADERS[fmi_version]]
    missing = [str(h) for h in headers if not h.is_file()]
    if missing:
        raise FMUBuildError(f"FMI headers not found: {', '.join(missing)}")

    cc = find_compiler()

    # identity of the model (sources, parameters, generator): instantiation token
    model_hash = hashlib.sha256()
    for part in (GENERATOR_VERSION, str(fmi_version), p.name, json.dumps(values, sort_keys=True)):
        model_hash.update(part.encode() + b"\0")
    for name, path in [
        *files,
        ("plant.toml", p.directory / "plant.toml"),
        ("build.py", Path(__file__)),
    ]:
        model_hash.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    token = "{" + str(uuid.UUID(bytes=model_hash.digest()[:16])) + "}"

    # everything else that changes the binary: compiler, flags, FMI headers, platform
    folder, suffix = _platform_folder(fmi_version)
    key_hash = hashlib.sha256(model_hash.digest())
    for part in (_compiler_identity(cc), " ".join(CFLAGS + LIBS), folder, suffix):
        key_hash.update(part.encode() + b"\0")
    for h in headers:
        key_hash.update(h.read_bytes())
    key = key_hash.hexdigest()[:20]

    cache = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    try:
        cache = private_cache_dir(cache, "FMU")
    except OSError as e:
        raise FMUBuildError(f"cannot create the FMU cache {cache}: {e.strerror or e}") from None
    fmu_name = f"{p.name}_fmi{fmi_version}_{key}.fmu"
    cached = cache / fmu_name
    binding = {"key": key_hash.hexdigest()}  # the whole key: the name holds 20 digits of it

    result_kw = dict(
        key=key,
        plant=p.name,
        fmi_version=fmi_version,
        model_identifier=p.model_identifier,
        instantiation_token=token,
        params=dict(values),
    )
    rebuilt = False
    why = verify_cached(cached, binding) if os.path.lexists(cached) else "not built yet"
    if why is None:
        log.info("using cached FMU %s", cached)
    else:
        if why not in ("not built yet", NO_RECORD):
            log.warning("rebuilding the cached FMU %s: %s", cached, why)
        log.info("building %s (FMI %d.0) with %s (%s)", fmu_name, fmi_version, cc[0], why)
        _compile_and_package(
            p, fmi_version, values, token, files, cc, header_dir, folder, suffix, cached, binding
        )
        rebuilt = True

    path = cached
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        path = out / fmu_name
        if rebuilt or not path.is_file() or path.stat().st_size != cached.stat().st_size:
            tmp = path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
            try:
                shutil.copyfile(cached, tmp)
                os.replace(tmp, path)
            finally:
                tmp.unlink(missing_ok=True)  # a failed copy leaves nothing behind
    return BuildResult(path=path, rebuilt=rebuilt, **result_kw)


def build_fmu(
    plant: str = "robot2dof",
    *,
    fmi_version: int = 2,
    params: dict[str, float] | None = None,
    out_dir: Path | None = None,
    cache_dir: Path | None = None,
) -> Path:
    """Build the FMU of ``plant`` and return the path of the ``.fmu`` file.

    Parameters:
        plant:        plant folder name (see :func:`list_plants`)
        fmi_version:  2 or 3; the FMU supports Model Exchange and Co-Simulation
        params:       start values overriding the plant's parameter defaults, e.g.
                      ``{"alpha1": 0.07, "substeps": 4, "ext_sign": -1}``; they are written
                      into modelDescription.xml and compiled in as the FMU's defaults
        out_dir:      copy the FMU there (the return value is then that copy)
        cache_dir:    cache folder (default :func:`default_cache_dir`)

    Raises:
        FMUParameterError:      unknown parameter name or invalid value
        CompilerNotFoundError:  no C compiler found
        FMUBuildError:          the compiler failed (message holds its stderr)
    """
    return build(
        plant, fmi_version=fmi_version, params=params, out_dir=out_dir, cache_dir=cache_dir
    ).path


def _compile_and_package(
    plant: Plant,
    fmi_version: int,
    values: dict,
    token: str,
    files: list[tuple[str, Path]],
    cc: list[str],
    header_dir: Path,
    folder: str,
    suffix: str,
    target: Path,
    binding: dict[str, str],
) -> None:
    with tempfile.TemporaryDirectory(prefix=f"{plant.name}_fmi{fmi_version}_") as tmpdir:
        tmp = Path(tmpdir)
        src = tmp / "sources"
        src.mkdir()
        for name, path in files:
            shutil.copyfile(path, src / name)
        (src / GENERATED_HEADER).write_text(config_h(plant, token, fmi_version))
        (src / GENERATED_TABLE).write_text(table_c(plant, values))

        c_files = [*FMI_SOURCES[fmi_version], *plant.c_sources, GENERATED_TABLE]
        if fmi_version == 2:
            md = model_description_2(plant, values, token, c_files)
        else:
            md = model_description_3(plant, values, token)
            (src / "buildDescription.xml").write_bytes(build_description(plant, c_files))

        lib = tmp / (plant.model_identifier + suffix)
        cmd = [
            *cc,
            *CFLAGS,
            f"-I{src}",
            f"-I{header_dir}",
            *[str(src / c) for c in c_files],
            "-o",
            str(lib),
            *LIBS,
        ]
        log.debug("compiling: %s", shlex.join(cmd))
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        except OSError as e:
            raise CompilerNotFoundError(f"{NO_COMPILER_MESSAGE} ({cc[0]}: {e})") from e
        except subprocess.TimeoutExpired as e:
            raise FMUBuildError(f"compiler timed out: {shlex.join(cmd)}") from e
        if proc.returncode != 0 or not lib.is_file():
            raise FMUBuildError(
                f"compiling {plant.name} (FMI {fmi_version}.0) failed with exit code "
                f"{proc.returncode}\ncommand: {shlex.join(cmd)}\n{proc.stderr}"
            )
        if proc.stderr.strip():
            log.warning("compiler warnings for %s:\n%s", plant.name, proc.stderr)

        part = _private_temp(target)
        try:
            with (
                _create_private(part) as out,
                zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zf,
            ):
                _zip_write(zf, "modelDescription.xml", md)
                _zip_write(zf, f"binaries/{folder}/{lib.name}", lib.read_bytes())
                for f in sorted(src.iterdir()):
                    _zip_write(zf, f"sources/{f.name}", f.read_bytes())
            seal_cached(part, target, binding)  # 0600, its digest recorded, renamed
        finally:
            part.unlink(missing_ok=True)


def _zip_write(zf: zipfile.ZipFile, name: str, data: bytes) -> None:
    info = zipfile.ZipInfo(name, date_time=(2000, 1, 1, 0, 0, 0))
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = 0o644 << 16
    zf.writestr(info, data)
