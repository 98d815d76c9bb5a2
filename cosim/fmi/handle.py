"""A running FMI 2.0 / 3.0 co-simulation FMU instance (:class:`FMUHandle`), the state of an
``fmu`` block: instantiated through fmpy, initialized at its first communication point, with
preallocated value-reference and value buffers per FMI type (:class:`_Typed`), every hot-path
call's status checked (:func:`_checked`), and its log kept for error messages
(:func:`fmu_error`). The extracted FMU folder is shared by the instances of one file content
and removed with the last one.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import hashlib
import itertools
import math
import shutil
import tempfile
from pathlib import Path
from typing import Any

from cosim.engine import heartbeat
from cosim.engine.block import Params
from cosim.engine.culprits import RunTerminated
from cosim.errors import FMUError
from cosim.fmi.model import FMUInfo
from cosim.fmi.starts import start_entries
from cosim.fmi.types import fmi_suffix, to_fmi

_EXTRACTED: dict[str, list[Any]] = {}  # content hash -> [folder, instances using it]
_PRIVATE = itertools.count()  # the private folders' numbers


def _extract(path: Path, private: bool = False) -> tuple[str, str]:
    """Unzip ``path`` once per file content for all its running instances; returns (key,
    folder). Every call is paired with :func:`_release`, which removes the folder when its
    last instance is gone (and at exit, whatever is left).

    ``private``: a folder of this instance's own, for an FMU that declares
    ``canBeInstantiatedOnlyOncePerProcess``: its binary is then a file of its own, which the
    dynamic loader loads apart from every other instance's copy (a different file, so its
    globals are its own), instead of a second instance sharing the first one's library.

    The unzipping is bounded (:func:`cosim.fmi.unzip.extract`: total size, compression ratio,
    entries, paths checked before writing, bytes counted while writing); a refused or failed
    one leaves no folder behind."""
    from cosim.fmi.unzip import extract

    digest = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            while chunk := f.read(1 << 20):
                digest.update(chunk)
    except OSError as e:
        raise FMUError(f"cannot read the FMU {path}: {e.strerror or e}") from None
    key = digest.hexdigest()
    if private:
        key += f":{next(_PRIVATE)}"
    entry = _EXTRACTED.get(key)
    if entry is None or not Path(entry[0]).is_dir():
        d = tempfile.mkdtemp(prefix="teleop-cosim-fmu-")
        try:
            extract(path, d)
        except BaseException:
            shutil.rmtree(d, ignore_errors=True)
            raise
        entry = _EXTRACTED[key] = [d, 0]
    entry[1] += 1
    return key, entry[0]


def _release(key: str) -> None:
    """One instance less on the extracted folder ``key``; the last one removes it."""
    entry = _EXTRACTED.get(key)
    if entry is None:
        return
    entry[1] -= 1
    if entry[1] <= 0:
        del _EXTRACTED[key]
        shutil.rmtree(entry[0], ignore_errors=True)


@atexit.register
def _remove_extracted() -> None:
    for d, _ in _EXTRACTED.values():
        shutil.rmtree(d, ignore_errors=True)
    _EXTRACTED.clear()


_STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")


def _checked(fname: str, cfunc, block: str | None = None, discard: bool = False):
    """The one place the hot path's FMI calls go through: call, check the status (OK and
    Warning pass), raise :class:`FMUError` naming the function and the status; returns the
    status. ``discard``: fmi2Discard passes too (fmi2DoStep's, which may be a request to
    stop: :meth:`FMUHandle.do_step` asks ``fmi2GetBooleanStatus``).

    Under a supervisor (:data:`cosim.engine.heartbeat.ACTIVE`, ``solver.isolation:
    process``) a call of ``block``'s also says in the heartbeat that the block is inside
    ``fname`` until it returns, so a crash or a hang there is named."""
    passes = 2 if discard else 1
    hb = heartbeat.ACTIVE
    if hb is not None and block is not None:
        view, b, f = hb.view, hb.block_code(block), float(heartbeat.function_code(fname))
        SEQ, BLOCK, FUNC = heartbeat.SEQ, heartbeat.BLOCK, heartbeat.FUNC

        def watched(*args):
            view[SEQ] += 1.0
            view[BLOCK] = b
            view[FUNC] = f
            status = cfunc(*args)
            view[FUNC] = 0.0
            if status > passes:
                label = _STATUS[status] if 0 <= status < len(_STATUS) else "illegal status"
                raise FMUError(f"{fname} returned status {status} ({label})")
            return status

        return watched

    def call(*args):
        status = cfunc(*args)
        if status > passes:
            label = _STATUS[status] if 0 <= status < len(_STATUS) else "illegal status"
            raise FMUError(f"{fname} returned status {status} ({label})")
        return status

    return call


#: the FMI flag behind a request to end the run, by the code in ``FMUHandle.stop_buf[4]``
STOP_FLAGS = (
    "",
    "fmi2DoStep returned fmi2Discard with fmi2Terminated",
    "fmi3DoStep set terminateSimulation",
)

_CTYPES = {
    "Float64": ctypes.c_double,
    "Float32": ctypes.c_float,
    **{
        f"{u}Int{b}": getattr(ctypes, f"c_{u.lower()}int{b}")
        for u in ("", "U")
        for b in (8, 16, 32, 64)
    },
    "Boolean": ctypes.c_bool,
}
_CTYPES2 = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int}
_EXACT = 2**53  # integers up to this size are exact doubles


def _label(v: Any, i: int) -> str:
    """A value's name in messages: the variable, or ``A[3]`` (flat, row-major) in an array."""
    return f"{v.name}[{i}]" if getattr(v, "dimensions", None) else v.name


class _Typed:
    """The inputs or the outputs of one FMI type: their places in the block's flat value
    list, value references, a buffer of the type's C type and the raw typed setter or getter
    (status checked), with the conversion rules of :mod:`cosim.fmi.types`. ``items`` are
    ``(place, port, variable[, size])``: an FMI 3 array of ``size`` values takes the places
    from ``place`` on and is set or read in the same call (``nValues``). ``n`` is the number
    of values (of ``buf``), ``n_vr`` the number of value references (of ``vr``)."""

    def __init__(
        self, f: Any, v3: bool, typ: str, items: list, setter: bool, block: str | None = None
    ):
        sized = [(it[0], it[1], it[2], it[3] if len(it) > 3 else 1) for it in items]
        self.pos = [k + i for k, _, _, m in sized for i in range(m)]
        self.meta = [(port, v, _label(v, i)) for _, port, v, m in sized for i in range(m)]
        self.typ, self.n, self.n_vr = typ, len(self.pos), len(sized)
        suffix = fmi_suffix(typ, 3 if v3 else 2)
        fname = f"fmi{3 if v3 else 2}{'Set' if setter else 'Get'}{suffix}"
        ct = (_CTYPES if v3 else _CTYPES2)[suffix]
        vr = ((ctypes.c_uint32 if v3 else ctypes.c_uint) * self.n_vr)(
            *[v.valueReference for _, _, v, _ in sized]
        )
        buf = self.buf = (ct * self.n)()
        self.fname, self.vr = fname, vr  # the raw function's name and the references
        fn, comp = _checked(fname, f._functions[fname], block), f.component
        n, nvr = self.n, self.n_vr
        if v3:
            self.call = lambda: fn(comp, vr, nvr, buf, n)
        else:
            self.call = lambda: fn(comp, vr, nvr, buf)
        version = 3 if v3 else 2
        self.plain = typ in ("Real", "Float64")
        self.conv = [lambda x, v=v: to_fmi(v, version, x) for _, v, _ in self.meta]
        self.big = suffix in ("Int64", "UInt64")
        self.whole = False  # the only type: its places are all of them, in order

    def put(self, flat: list) -> None:
        vals = flat if self.whole else [flat[k] for k in self.pos]
        if not self.plain:
            try:
                vals = [c(x) for c, x in zip(self.conv, vals)]
            except ValueError:
                for (port, v, name), c, x in zip(self.meta, self.conv, vals):
                    try:
                        c(x)
                    except ValueError as e:
                        raise FMUError(
                            f"input port '{port}' (variable '{name}', {v.type}) got {x!r}; "
                            f"it takes {e}"
                        ) from None
        self.buf[: self.n] = vals
        self.call()

    def read(self) -> list:
        """The values of these outputs, as the diagram's floats."""
        self.call()
        vals = self.buf[: self.n]
        if self.typ == "Boolean":
            vals = [1.0 if x else 0.0 for x in vals]
        elif not self.plain:
            if self.big and any(abs(x) > _EXACT for x in vals):
                for (port, v, name), x in zip(self.meta, vals):
                    if int(float(x)) != x:
                        raise FMUError(
                            f"output port '{port}' (variable '{name}', {v.type}) is {x}, "
                            "which a float (the diagram's number) cannot hold exactly"
                        )
            vals = [float(x) for x in vals]
        return vals


def _size(v: Any, sizes: dict[str, int] | None) -> int:
    if sizes is not None:
        return sizes.get(v.name, 1)
    shape = getattr(v, "shape", None)  # fmpy's, at the structural parameters' starts
    return math.prod(shape) if shape else 1


def _typed(
    f: Any,
    v3: bool,
    ports: list,
    setter: bool,
    sizes: dict[str, int] | None = None,
    block: str | None = None,
) -> list[_Typed]:
    """One :class:`_Typed` per FMI type among ``ports`` (``(port, variables)``); ``sizes``
    gives the number of values of each array variable (default: fmpy's shape); ``block``
    names the calls in the heartbeat (:func:`_checked`)."""
    by_type: dict[str, list] = {}
    k = 0
    for port, vs in ports:
        for v in vs:
            m = _size(v, sizes)
            by_type.setdefault(v.type, []).append((k, port, v, m))
            k += m
    groups = [_Typed(f, v3, typ, items, setter, block) for typ, items in by_type.items()]
    if len(groups) == 1:
        groups[0].whole = True
    return groups


class _Derivatives:
    """The output derivative ports (:mod:`cosim.fmi.derivatives`), all read with one call
    of ``fmi2GetRealOutputDerivatives`` / ``fmi3GetOutputDerivatives`` (``n`` values of
    ``n_vr`` value references, an FMI 3 array's elements in row-major order)."""

    def __init__(self, f: Any, v3: bool, info: FMUInfo, block: str | None = None):
        outs = dict(info.outputs)
        vars_, orders = [], []
        self.sizes = []
        for _, src, order in info.derivatives:
            self.sizes.append(info.port_size(outs[src]))
            vars_ += outs[src]
            orders += [order] * len(outs[src])
        self.n, self.n_vr = sum(self.sizes), len(vars_)
        self.fname = "fmi3GetOutputDerivatives" if v3 else "fmi2GetRealOutputDerivatives"
        vt, ot = (ctypes.c_uint32, ctypes.c_int32) if v3 else (ctypes.c_uint, ctypes.c_int)
        vr = self.vr = (vt * self.n_vr)(*[v.valueReference for v in vars_])
        order_arr = self.order = (ot * self.n_vr)(*orders)
        buf = self.buf = (ctypes.c_double * self.n)()
        fn, comp, n, nvr = (
            _checked(self.fname, f._functions[self.fname], block),
            f.component,
            self.n,
            self.n_vr,
        )
        if v3:
            self.call = lambda: fn(comp, vr, nvr, order_arr, buf, n)
        else:
            self.call = lambda: fn(comp, vr, nvr, order_arr, buf)

    def read(self) -> list:
        """The derivatives at the current communication point, as doubles."""
        self.call()
        return self.buf[: self.n]


class FMUHandle:
    """A running FMU instance with its preallocated value-reference and value buffers."""

    def __init__(self, info: FMUInfo, name: str, p: Params, initial: dict[str, Any]):
        from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions
        from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE as AllocT
        from fmpy.fmi2 import fmi2CallbackFreeMemoryTYPE as FreeT
        from fmpy.fmi2 import fmi2CallbackLoggerTYPE as LoggerT
        from fmpy.fmi3 import FMU3Slave

        self.info = info
        self.name = name
        self.log: list[str] = []
        self.fmu = None
        self.instantiated = False
        self.t_last = None
        #: the supervisor's heartbeat view (the block writes its call's time there), or None
        self.beat = heartbeat.beat()
        md = info.md
        once = bool(getattr(md.coSimulation, "canBeInstantiatedOnlyOncePerProcess", False))
        self._unzip_key, unzip = _extract(info.path, private=once)
        ident = md.coSimulation.modelIdentifier
        v3 = info.fmi_version == 3
        cls = FMU3Slave if v3 else FMU2Slave
        try:
            self.fmu = cls(
                guid=md.guid if not v3 else md.instantiationToken,
                unzipDirectory=unzip,
                modelIdentifier=ident,
                instanceName=name,
            )
        except BaseException:
            self._release_folder()
            raise
        f = self.fmu
        hb = heartbeat.ACTIVE
        if hb is not None:
            hb.enter(name, "instantiation")
        if v3:

            def log3(env, status, category, message):
                self._log(status, category, message)

            f.instantiate(loggingOn=True, logMessage=log3)
        else:
            import fmpy.fmi2 as f2

            cb = fmi2CallbackFunctions()

            def log2(env, inst, status, category, message):
                self._log(status, category, message)

            cb.logger = LoggerT(log2)
            cb.allocateMemory = AllocT(f2.calloc)
            cb.freeMemory = FreeT(f2.free)
            # not fmpy's native logger proxy: it keeps one global callback, which would
            # dangle once this instance is gone (messages arrive unformatted instead)
            self._callbacks = cb
            f.instantiate(callbacks=cb, loggingOn=True)
        if hb is not None:
            hb.leave()
        self.instantiated = True
        try:
            self._config, self._starts = split_structural(info, self._start_values(p, initial))
        except FMUError:
            self.close()
            raise
        try:
            self._buffers(info, f, v3, name)
        except BaseException:
            self.close()
            raise

    def _buffers(self, info: FMUInfo, f: Any, v3: bool, name: str) -> None:
        """The value-reference and value buffers and the raw stepping call, built once."""
        # initialized at its first communication point (solver.start), see initialize()
        self.pending = True
        self.t_start: float | None = None
        # value-reference and value buffers, built once (sizes: FMI 3 arrays' values)
        sizes = {v.name: info.size(v) for _, vs in (*info.inputs, *info.outputs) for v in vs}
        self.n_in = sum(info.port_size(vs) for _, vs in info.inputs)
        self.n_out = sum(info.port_size(vs) for _, vs in info.outputs)
        self.out_slices = []
        k = 0
        for _, vs in info.outputs:
            self.out_slices.append((k, k + info.port_size(vs)))
            k += info.port_size(vs)
        comp = f.component
        fns = f._functions  # the raw ctypes functions; status checked by _checked below
        # one typed setter / getter per FMI type among the inputs / outputs
        self._in_typed = _typed(f, v3, info.inputs, True, sizes, name)
        self._out_typed = _typed(f, v3, info.outputs, False, sizes, name)
        # the output derivative ports, after the outputs, read with one call
        self._derivs = _Derivatives(f, v3, info, name) if info.derivatives else None
        for m in self._derivs.sizes if self._derivs else []:
            self.out_slices.append((k, k + m))
            k += m
        self._last_in: list | None = None
        self._cached: tuple | None = None
        # a request to end the run (read by the C engine too, FX slot 13): [0] made, [1] its
        # time (s), [2] messages the FMU logged, [3] their count when the step began, [4]
        # which flag (STOP_FLAGS)
        st = self.stop_buf = (ctypes.c_double * 5)()
        st[2] = self.n_logged
        if v3:
            flags = [ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool()]
            last_t = ctypes.c_double()
            refs = [ctypes.byref(b) for b in flags]
            do3 = _checked("fmi3DoStep", fns["fmi3DoStep"], name)

            def do_step3(t: float, h: float) -> None:
                do3(comp, t, h, True, refs[0], refs[1], refs[2], ctypes.byref(last_t))
                if flags[1].value:  # terminateSimulation: at lastSuccessfulTime if earlier
                    early = flags[2].value and last_t.value < t + h
                    st[0], st[1], st[4] = 1.0, last_t.value if early else t + h, 2.0

            self._do_step = do_step3
        else:
            do2 = _checked("fmi2DoStep", fns["fmi2DoStep"], name, discard=True)
            get_b, get_r = fns["fmi2GetBooleanStatus"], fns["fmi2GetRealStatus"]
            flag, last = ctypes.c_int(), ctypes.c_double()

            def do_step2(t: float, h: float) -> None:
                if do2(comp, t, h, 1) != 2:
                    return
                # fmi2Discard: a request to stop where fmi2Terminated says so (fmpy's rule)
                if get_b(comp, 3, ctypes.byref(flag)) > 1 or not flag.value:
                    raise FMUError("fmi2DoStep returned status 2 (Discard)")
                bad = get_r(comp, 2, ctypes.byref(last)) > 1  # fmi2LastSuccessfulTime
                st[0], st[1], st[4] = 1.0, t + h if bad else last.value, 1.0

            self._do_step = do_step2

    def initialize(self, t0: float) -> None:
        """Enter and leave Initialization Mode at the start time ``t0``, the time of the first
        call the master makes (``solver.start``), with the start values set in between; FMI 3
        structural parameters are set before, in Configuration Mode
        (``fmi3EnterConfigurationMode`` ... ``fmi3ExitConfigurationMode``)."""
        self.pending = False
        f, v3 = self.fmu, self.info.fmi_version == 3
        hb = heartbeat.ACTIVE
        if hb is not None:
            hb.enter(self.name, "initialization", t0)
        try:
            if self._config:  # FMI 3 structural parameters: in Configuration Mode, first
                f.enterConfigurationMode()
                for vr, val, typ in self._config:
                    self._set_start(vr, val, typ)
                f.exitConfigurationMode()
            # the tolerance the FMU's own solver and iterations use: toleranceDefined where
            # given (solver.tolerance, a block's tolerance, a cvode block's rtol), else not
            tol = getattr(self, "tolerance", None)
            if not v3:
                f.setupExperiment(tolerance=tol, startTime=t0)
            before, during = self._by_state(self._starts)
            for vr, val, typ in before:  # in the Instantiated state
                self._set_start(vr, val, typ)
            if v3:
                f.enterInitializationMode(tolerance=tol, startTime=t0)
            else:
                f.enterInitializationMode()
            for vr, val, typ in during:
                self._set_start(vr, val, typ)
            f.exitInitializationMode()
        except FMUError:
            raise
        except Exception as e:
            raise fmu_error(self, f"initialization at t={t0:.6g} s", e) from None
        if hb is not None:
            hb.leave()
        self.t_start = t0

    def _by_state(self, starts: list) -> tuple[list, list]:
        """``starts`` split by the state FMI lets them be set in (the rule fmpy's
        simulate_fmu follows): inputs and variables with ``initial`` exact or approx in the
        Instantiated state, before Initialization Mode (an ``approx`` value only there); the
        others (tunable variables calculated by the FMU) in Initialization Mode."""
        var = {(v.valueReference, v.type): v for v in self.info.md.modelVariables}
        before, during = [], []
        for e in starts:
            v = var.get((e[0], e[2]))
            early = v is not None and (
                v.causality == "input"
                or (v.variability != "constant" and v.initial in ("approx", "exact"))
            )
            (before if early else during).append(e)
        return before, during

    def _log(self, status, category, message) -> None:
        def s(b):
            return b.decode("utf-8", "replace") if isinstance(b, bytes) else str(b)

        labels = ["OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING"]
        lab = labels[status] if 0 <= status < len(labels) else str(status)
        self.log.append(f"[{lab}] {s(category)}: {s(message)}")
        del self.log[:-50]
        said = self.__dict__.setdefault("_said", [])  # the messages themselves, for reasons
        said.append(s(message))
        del said[:-10]
        self.n_logged += 1
        if self.stop_buf is not None:
            self.stop_buf[2] = self.n_logged

    def stop_reason(self, since: int, flag: str) -> str:
        """Why the FMU asked to stop: the messages it logged since its ``since``-th (its
        words), else ``flag`` (the FMI flag that says so)."""
        said = self.__dict__.get("_said", [])
        k = min(self.n_logged - since, len(said), 3)
        return "; ".join(said[-k:]) if k > 0 else flag

    def terminated(self) -> RunTerminated | None:
        """The request to end the run this FMU made, or None."""
        st = self.stop_buf
        if st is None or not st[0]:
            return None
        return RunTerminated(self.name, st[1], self.stop_reason(int(st[3]), STOP_FLAGS[int(st[4])]))

    def _start_values(self, p: Params, initial: dict[str, Any]) -> list[tuple[int, Any, str]]:
        """(value reference, value converted for the typed setter, FMI type) of every start
        value (checked at validation by check_start_values; refused here all the same)."""
        info = self.info
        out = []
        problems = []
        for key, value in {**(p.parameters or {}), **initial}.items():
            entries, bad = start_entries(info, str(key), value)
            problems += bad
            out += [(v.valueReference, val, v.type) for v, val in entries]
        if problems:
            raise FMUError(f"FMU block '{self.name}': " + "; ".join(problems))
        return out

    def _set_start(self, vr: int, value: Any, typ: str) -> None:
        """One start value with the setter of its type (fmpy's checked setXxx); an FMI 3
        array's value is the list of its elements (one call, nValues of them)."""
        vals = value if isinstance(value, list) else [value]
        getattr(self.fmu, "set" + fmi_suffix(typ, self.info.fmi_version))([vr], vals)

    # -- hot path -----------------------------------------------------------------------------
    _nan_in = False  # the inputs last set hold a NaN
    n_logged = 0  # messages the FMU logged so far
    stop_buf: Any = None  # the request to end the run (see _buffers)

    def set_inputs(self, u) -> None:
        # the master hands over the same tuples while a value is unchanged: list equality
        # short-cuts on identity, so an unchanged input costs one comparison, no FMI call.
        # "Unchanged" is C's ==, under which a NaN never equals itself (the compiled
        # engine's rule): inputs holding a NaN are set again at every call
        if u == self._last_in and not self._nan_in:
            return
        st = self.stop_buf
        if st is not None and st[0]:  # after a request to stop, FMI allows the getters only
            return
        flat = [v for port in u for v in port]
        for g in self._in_typed:
            g.put(flat)
        self._last_in = u[:]
        self._nan_in = any(x != x for x in flat)
        self._cached = None

    def outputs(self) -> tuple:
        if self._cached is None:
            if len(self._out_typed) == 1:
                vals = self._out_typed[0].read()
            else:
                vals = [0.0] * self.n_out
                for g in self._out_typed:
                    for k, x in zip(g.pos, g.read()):
                        vals[k] = x
            if self._derivs is not None:
                vals = [*vals, *self._derivs.read()]
            self._cached = tuple(tuple(vals[a:b]) for a, b in self.out_slices)
        return self._cached

    def do_step(self, t: float, h: float) -> None:
        """Step from ``t`` over ``h`` (s). A request to end the run (fmi2Discard with
        fmi2Terminated, fmi3DoStep's terminateSimulation) is kept and raised as
        :class:`RunTerminated` at the next step, so the point it reached is recorded first,
        or at once where the FMU did not get past ``t``."""
        st = self.stop_buf
        if st[0]:
            raise self.terminated()
        self._cached = None
        st[3] = st[2]
        self._do_step(t, h)
        if st[0] and st[1] <= t:
            raise self.terminated()

    def close(self) -> None:
        f = self.fmu
        if f is None:
            self._release_folder()
            return
        self.fmu = None
        hb = heartbeat.ACTIVE
        if hb is not None:
            hb.enter(self.name, "termination")
        # cleanup must not mask the run's own outcome: a failing terminate still frees
        with contextlib.suppress(Exception):
            if self.instantiated:
                with contextlib.suppress(Exception):
                    f.terminate()
                f.freeInstance()
            else:
                f.freeLibrary()
        if hb is not None:
            hb.leave()
        self._release_folder()

    def _release_folder(self) -> None:
        """The extracted folder is this instance's no more (removed with its last user)."""
        key, self._unzip_key = getattr(self, "_unzip_key", None), None
        if key is not None:
            _release(key)


def split_structural(info: FMUInfo, starts: list[tuple[int, Any, str]]) -> tuple[list, list]:
    """The start values ``(value reference, value, type)`` split into the FMI 3 structural
    parameters (set in Configuration Mode by :meth:`FMUHandle.initialize`) and the others."""
    if info.fmi_version != 3:
        return [], starts
    structural = {
        v.valueReference for v in info.md.modelVariables if v.causality == "structuralParameter"
    }
    return [e for e in starts if e[0] in structural], [e for e in starts if e[0] not in structural]


def fmu_error(
    handle: FMUHandle | None, what: str, e: Exception, name: str | None = None
) -> FMUError:
    """The error of a failed FMI call or phase ``what``, with the FMU's last log messages;
    ``name`` names the block where there is no handle yet (instantiation)."""
    log = ""
    if handle is not None and handle.log:
        log = "\n  FMU log:\n    " + "\n    ".join(handle.log[-10:])
    name = handle.name if handle is not None else (name or "?")
    return FMUError(f"FMU block '{name}': {what} failed: {e}{log}")
