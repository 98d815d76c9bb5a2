"""Fixtures for the plant FMU tests: FMUs built once per session into a temporary cache,
and a small driver around fmpy's FMU2Slave / FMU3Slave that records the FMU's log."""

from __future__ import annotations

import contextlib
from pathlib import Path

import pytest
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave

from fmus.build import build

STATUS = ["OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING"]


class Slave:
    """Co-simulation instance of an FMU (FMI 2 or 3) addressed by variable names."""

    def __init__(self, path: Path, unzipdir: Path, name: str = "robot"):
        self.md = read_model_description(str(path))
        self.version = 2 if self.md.fmiVersion == "2.0" else 3
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages: list[tuple[str, str, str]] = []  # (status, category, message)
        kw = dict(
            guid=self.md.guid,
            unzipDirectory=str(unzipdir),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        if self.version == 2:
            self.fmu = FMU2Slave(**kw)
            cb = fmi2CallbackFunctions()
            cb.logger = fmi2CallbackLoggerTYPE(self._log2)
            cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            self._callbacks = cb
            self.fmu.instantiate(callbacks=cb)
        else:
            self.fmu = FMU3Slave(**kw)
            self.fmu.instantiate(logMessage=self._log3)
        self.time = 0.0

    def _log2(self, env, instance, status, category, message):
        # the FMI 2 message is a printf format; this FMU passes no arguments, only "%%"
        text = message.decode().replace("%%", "%")
        self.messages.append((STATUS[status], category.decode(), text))

    def _log3(self, env, status, category, message):
        self.messages.append((STATUS[status], category.decode(), message.decode()))

    def log_text(self) -> str:
        return "\n".join(m for _, _, m in self.messages)

    # life cycle
    def initialize(self, start: dict | None = None, start_time: float = 0.0):
        if self.version == 2:
            self.fmu.setupExperiment(startTime=start_time)
            self.set(start or {})
            self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()
        else:
            self.set(start or {})
            self.fmu.enterInitializationMode(startTime=start_time)
            self.fmu.exitInitializationMode()
        self.time = start_time
        return self

    def set(self, values: dict):
        reals = {k: v for k, v in values.items() if self.vars[k].type in ("Real", "Float64")}
        ints = {k: v for k, v in values.items() if k not in reals}
        if reals:
            vrs = [self.vars[k].valueReference for k in reals]
            if self.version == 2:
                self.fmu.setReal(vrs, list(reals.values()))
            else:
                self.fmu.setFloat64(vrs, list(reals.values()))
        if ints:
            vrs = [self.vars[k].valueReference for k in ints]
            if self.version == 2:
                self.fmu.setInteger(vrs, [int(v) for v in ints.values()])
            else:
                self.fmu.setInt32(vrs, [int(v) for v in ints.values()])

    def get(self, names) -> list[float]:
        vrs = [self.vars[n].valueReference for n in names]
        if self.version == 2:
            return self.fmu.getReal(vrs)
        return self.fmu.getFloat64(vrs)

    def step(self, h: float):
        self.fmu.doStep(self.time, h)
        self.time += h

    def close(self):
        with contextlib.suppress(Exception):
            self.fmu.terminate()
        self.fmu.freeInstance()


@pytest.fixture(scope="session")
def fmu_cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fmu-cache")


_VARIANTS = {
    "fmi2-derived": dict(fmi_version=2),
    "fmi3-derived": dict(fmi_version=3),
    "fmi2-printed": dict(fmi_version=2, params={"coriolis": 1}),
    "fmi3-printed": dict(fmi_version=3, params={"coriolis": 1}),
}


@pytest.fixture(scope="session")
def built(fmu_cache):
    """variant name -> BuildResult, each FMU compiled once per session"""
    cache: dict = {}

    def get(variant: str):
        if variant not in cache:
            cache[variant] = build("robot2dof", cache_dir=fmu_cache, **_VARIANTS[variant])
        return cache[variant]

    return get


@pytest.fixture(scope="session")
def unzipped(tmp_path_factory):
    """FMU path -> extracted folder (once per FMU)"""
    dirs: dict = {}

    def get(path: Path) -> Path:
        if path not in dirs:
            d = tmp_path_factory.mktemp("unzip")
            extract(str(path), str(d))
            dirs[path] = d
        return dirs[path]

    return get


@pytest.fixture
def open_slave(unzipped):
    """open_slave(path) -> Slave; instances are freed after the test"""
    slaves: list[Slave] = []

    def make(path: Path, name: str = "robot") -> Slave:
        s = Slave(path, unzipped(path), name)
        slaves.append(s)
        return s

    yield make
    for s in slaves:
        s.close()
